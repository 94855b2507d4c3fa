#pragma once
// Independent references for the cooker's tests: point–triangle distance by
// plane projection and segment distances (not the region walk the cooker
// uses), brute force over every triangle, and the analytic solids.

#include "shared/geometry/types.hpp"
#include "shared/mesh/shell.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace fdem::test {

inline double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

inline double triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = (b - a).cross(c - a).normalized();
  const Vec3 q = p - n.dot(p - a) * n; // projection onto the plane
  // Inside iff q is on the inner side of all three edges.
  const bool in = n.dot((b - a).cross(q - a)) >= 0 && n.dot((c - b).cross(q - b)) >= 0 &&
                  n.dot((a - c).cross(q - c)) >= 0;
  if (in) return std::abs(n.dot(p - a));
  return std::min(
      {segment_distance(p, a, b), segment_distance(p, b, c), segment_distance(p, c, a)});
}

inline double shell_distance(const Shell& s, const Vec3& p) {
  double d = std::numeric_limits<double>::infinity();
  for (Index t = 0; t < s.triangles.rows(); ++t)
    d = std::min(d, triangle_distance(p, s.vertices.row(s.triangles(t, 0)).transpose(),
                                      s.vertices.row(s.triangles(t, 1)).transpose(),
                                      s.vertices.row(s.triangles(t, 2)).transpose()));
  return d;
}

// shell_distance with a bounding-sphere cull per triangle (exact all the same).
class MeshDistance {
public:
  explicit MeshDistance(const Shell& s) : s_(s) {
    for (Index t = 0; t < s.triangles.rows(); ++t) {
      const Vec3 a = s.vertices.row(s.triangles(t, 0)), b = s.vertices.row(s.triangles(t, 1)),
                 c = s.vertices.row(s.triangles(t, 2));
      const Vec3 m = (a + b + c) / 3;
      centre_.push_back(m);
      radius_.push_back(std::max({(a - m).norm(), (b - m).norm(), (c - m).norm()}));
    }
  }
  double operator()(const Vec3& p) const {
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t t = 0; t < centre_.size(); ++t) {
      if ((p - centre_[t]).norm() - radius_[t] >= d) continue;
      const Index ti = static_cast<Index>(t);
      d = std::min(d, triangle_distance(p, s_.vertices.row(s_.triangles(ti, 0)).transpose(),
                                        s_.vertices.row(s_.triangles(ti, 1)).transpose(),
                                        s_.vertices.row(s_.triangles(ti, 2)).transpose()));
    }
    return d;
  }

private:
  const Shell& s_;
  std::vector<Vec3> centre_;
  std::vector<double> radius_;
};

inline double polyhedron_volume(const Shell& s) {
  double v = 0;
  for (Index t = 0; t < s.triangles.rows(); ++t) {
    const Vec3 a = s.vertices.row(s.triangles(t, 0)), b = s.vertices.row(s.triangles(t, 1)),
               c = s.vertices.row(s.triangles(t, 2));
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

// Signed distance to the analytic torus about z (positive inside the tube).
inline double torus_depth(const Vec3& p, double major, double minor) {
  const double rho = std::hypot(p.x(), p.y());
  return minor - std::hypot(rho - major, p.z());
}

// The L bracket of make_l_bracket_shell: inside test.
inline bool in_l_bracket(const Vec3& p, double leg, double thickness, double depth) {
  if (p.z() <= 0 || p.z() >= depth || p.x() <= 0 || p.y() <= 0 || p.x() >= leg || p.y() >= leg)
    return false;
  return p.x() < thickness || p.y() < thickness;
}

} // namespace fdem::test
