#pragma once
// Sphere–shell contacts: the penalty of relaxation.hpp and the wall checks of
// the quality report share this rule.
//
// Among the candidate triangles, each distinct face, edge or vertex that is the
// closest point of every triangle holding it is a local minimum of the distance
// to the surface: one contact. Its side comes from the feature's pseudonormal,
// so a centre that crossed the wall is pushed back, not out.

#include "cooker/shell_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace fdem::cooker {

struct WallContact {
  Vec3 point;     // on the surface
  double depth;   // signed distance from the centre to `point`, > 0 inside
  Vec3 inward;    // unit direction the wall pushes the centre along
  Index triangle; // one triangle holding the contact's feature
};

// Calls on_contact(const WallContact&) for each local-minimum contact of the
// centre x among `candidates` (triangle ids) whose depth is < reach.
template <class OnContact>
void for_each_wall_contact(const ShellGeometry& g, const Vec3& x, const Index* candidates,
                           Index count, double reach, OnContact&& on_contact) {
  struct Hit {
    std::uint64_t key;
    int seen;
    int needed;
    Index triangle;
    TrianglePoint tp;
  };
  constexpr int small = 24;
  Hit local[small];
  std::vector<Hit> heap;
  Hit* hits = local;
  if (count > small) {
    heap.resize(count);
    hits = heap.data();
  }
  int n = 0;
  for (Index k = 0; k < count; ++k) {
    const Index t = candidates[k];
    const TrianglePoint tp = g.closest_on_triangle(t, x);
    const std::uint64_t key = g.feature_key(t, tp.feature);
    int m = 0;
    while (m < n && hits[m].key != key) ++m;
    if (m == n)
      hits[n++] = Hit{key, 1, g.feature_multiplicity(t, tp.feature), t, tp};
    else
      ++hits[m].seen;
  }
  // A feature that puts the centre outside is a crossed wall only if it is the nearest
  // one: across a slot narrower than the reach, the far flank is a local minimum seen from
  // its outer side, and counting it dragged spheres into the slot (the relaxation then
  // could not converge near notches).
  double nearest2 = std::numeric_limits<double>::infinity();
  for (int m = 0; m < n; ++m)
    if (hits[m].seen == hits[m].needed) nearest2 = std::min(nearest2, hits[m].tp.distance2);
  for (int m = 0; m < n; ++m) {
    const Hit& h = hits[m];
    if (h.seen != h.needed) continue;
    const Vec3& normal = g.pseudonormal(h.triangle, h.tp.feature);
    const Vec3 away = x - h.tp.point;
    const double dist = std::sqrt(h.tp.distance2);
    const bool in = away.dot(normal) < 0.0;
    const double depth = in ? dist : -dist;
    if (depth >= reach || (!in && h.tp.distance2 > nearest2)) continue;
    Vec3 inward = -normal; // a centre right on the surface
    if (dist > 0.0) inward = (in ? 1.0 : -1.0) / dist * away;
    on_contact(WallContact{h.tp.point, depth, inward, h.triangle});
  }
}

} // namespace fdem::cooker
