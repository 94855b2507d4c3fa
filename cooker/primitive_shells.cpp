#include "cooker/primitive_shells.hpp"

#include "shared/util/error.hpp"

#include <cmath>
#include <map>
#include <numbers>
#include <utility>
#include <vector>

namespace fdem {

namespace {

Shell to_shell(const std::vector<Vec3>& v, const std::vector<std::array<Index, 3>>& t) {
  Shell s;
  s.vertices.resize(static_cast<Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) s.vertices.row(i) = v[i].transpose();
  s.triangles.resize(static_cast<Index>(t.size()), 3);
  for (std::size_t i = 0; i < t.size(); ++i)
    for (int k = 0; k < 3; ++k) s.triangles(i, k) = t[i][k];
  return s;
}

} // namespace

Shell make_box_shell(const Vec3& lo, const Vec3& hi, std::array<int, 3> cuts) {
  if (!((hi - lo).minCoeff() > 0.0)) throw_input("box shell: hi must exceed lo on every axis");
  for (int c : cuts)
    if (c < 1) throw_input("box shell: every cut count must be >= 1");
  std::vector<Vec3> v;
  std::vector<std::array<Index, 3>> t;
  std::map<std::array<int, 3>, Index> id; // lattice point → vertex, shared along edges
  const auto vertex = [&](int i, int j, int k) {
    const std::array<int, 3> key{i, j, k};
    const auto it = id.find(key);
    if (it != id.end()) return it->second;
    const Vec3 p(lo.x() + (hi.x() - lo.x()) * i / cuts[0], lo.y() + (hi.y() - lo.y()) * j / cuts[1],
                 lo.z() + (hi.z() - lo.z()) * k / cuts[2]);
    v.push_back(p);
    return id[key] = static_cast<Index>(v.size() - 1);
  };
  // Face with normal ±axis a: spanned by axes b, c with (b, c, a) right-handed.
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      for (int i = 0; i < cuts[b]; ++i)
        for (int j = 0; j < cuts[c]; ++j) {
          const auto at = [&](int di, int dj) {
            std::array<int, 3> q{};
            q[a] = side ? cuts[a] : 0;
            q[b] = i + di;
            q[c] = j + dj;
            return vertex(q[0], q[1], q[2]);
          };
          const Index p00 = at(0, 0), p10 = at(1, 0), p11 = at(1, 1), p01 = at(0, 1);
          if (side) {
            t.push_back({p00, p10, p11});
            t.push_back({p00, p11, p01});
          } else {
            t.push_back({p00, p11, p10});
            t.push_back({p00, p01, p11});
          }
        }
    }
  return to_shell(v, t);
}

Shell make_icosphere_shell(const Vec3& centre, double radius, int subdivisions) {
  if (!(radius > 0.0) || subdivisions < 0 || subdivisions > 8)
    throw_input("icosphere shell: radius must be > 0 and subdivisions 0 to 8");
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, g, 0},  {1, g, 0},  {-1, -g, 0}, {1, -g, 0}, {0, -1, g},  {0, 1, g},
                         {0, -1, -g}, {0, 1, -g}, {g, 0, -1},  {g, 0, 1},  {-g, 0, -1}, {-g, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<Index, 3>> t = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<Index, Index>, Index> mid;
    const auto midpoint = [&](Index a, Index b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<Index>(v.size() - 1);
    };
    std::vector<std::array<Index, 3>> next;
    next.reserve(4 * t.size());
    for (const auto& f : t) {
      const Index ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({f[1], bc, ab});
      next.push_back({f[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    t.swap(next);
  }
  for (auto& p : v) p = centre + radius * p;
  return to_shell(v, t);
}

Shell make_torus_shell(const Vec3& centre, double major, double minor, int n_major, int n_minor) {
  if (!(minor > 0.0 && major > minor) || n_major < 3 || n_minor < 3)
    throw_input("torus shell: need major > minor > 0 and at least 3 quads each way");
  std::vector<Vec3> v;
  std::vector<std::array<Index, 3>> t;
  for (int i = 0; i < n_major; ++i)
    for (int j = 0; j < n_minor; ++j) {
      const double u = 2.0 * std::numbers::pi * i / n_major,
                   w = 2.0 * std::numbers::pi * j / n_minor;
      v.push_back(centre + Vec3((major + minor * std::cos(w)) * std::cos(u),
                                (major + minor * std::cos(w)) * std::sin(u), minor * std::sin(w)));
    }
  const auto id = [&](int i, int j) { return Index((i % n_major) * n_minor + (j % n_minor)); };
  for (int i = 0; i < n_major; ++i)
    for (int j = 0; j < n_minor; ++j) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return to_shell(v, t);
}

Shell make_l_bracket_shell(double leg, double thickness, double depth) {
  if (!(thickness > 0.0 && leg > thickness && depth > 0.0))
    throw_input("L bracket shell: need leg > thickness > 0 and depth > 0");
  const double a = leg, b = thickness;
  // The profile, counter-clockwise seen from +z; the reflex corner is P3.
  const std::vector<Eigen::Vector2d> p = {{0, 0}, {a, 0}, {a, b}, {b, b}, {b, a}, {0, a}};
  std::vector<Vec3> v;
  for (double z : {0.0, depth})
    for (const auto& q : p) v.emplace_back(q.x(), q.y(), z);
  const Index n = 6;
  std::vector<std::array<Index, 3>> t;
  const std::array<std::array<Index, 3>, 4> cap = {{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}}};
  for (const auto& c : cap) {
    t.push_back({c[0], c[2], c[1]});             // bottom, facing −z
    t.push_back({c[0] + n, c[1] + n, c[2] + n}); // top, facing +z
  }
  for (Index k = 0; k < n; ++k) {
    const Index k1 = (k + 1) % n;
    t.push_back({k, k1, k1 + n});
    t.push_back({k, k1 + n, k + n});
  }
  return to_shell(v, t);
}

} // namespace fdem
