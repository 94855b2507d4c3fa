#pragma once
// Embree 3 queries against a shell: point-in-shell by rays, triangles
// near a point and the closest surface point, by bounded rtcPointQuery. Embree
// stays behind this header (pimpl). The BVH is built in single precision about
// the shell's box centre; every answer is finished in double precision on the
// ShellGeometry, so Embree only culls.
//
// Thread-safe after construction: queries may run from many threads.

#include "cooker/shell_geometry.hpp"

#include <memory>
#include <vector>

namespace fdem::cooker {

class ShellQuery {
public:
  // Keeps a reference to `geometry`, which must outlive the query.
  explicit ShellQuery(const ShellGeometry& geometry);
  ~ShellQuery();
  ShellQuery(const ShellQuery&) = delete;
  ShellQuery& operator=(const ShellQuery&) = delete;

  const ShellGeometry& geometry() const { return geometry_; }

  // Inside test: three rays in directions drawn from a hash of p; each votes by
  // the sign of its first hit's outward normal against the ray (leaving the
  // solid ⇒ p inside; no hit ⇒ outside); the majority wins. Robust scene, so
  // rays through edges still hit.
  bool inside(const Vec3& p) const;

  // Ids (ascending) of every triangle whose distance to p is ≤ radius.
  void triangles_within(const Vec3& p, double radius, std::vector<Index>& out) const;

  struct Closest {
    bool found = false;    // a surface point lies within the search radius
    double distance = 0.0; // to the closest surface point
    bool inside = false;   // from the pseudonormal at that point
    Vec3 point = Vec3::Zero();
    Index triangle = -1;
  };
  // Closest surface point to p among those within max_distance.
  Closest closest(const Vec3& p, double max_distance) const;

private:
  const ShellGeometry& geometry_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace fdem::cooker
