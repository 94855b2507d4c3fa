#include "cooker/shell_geometry.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace fdem::cooker {

TrianglePoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b,
                                        const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {a, ap.squaredNorm(), Feature::vertex0};
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return {b, bp.squaredNorm(), Feature::vertex1};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const Vec3 q = a + (d1 / (d1 - d3)) * ab;
    return {q, (p - q).squaredNorm(), Feature::edge01};
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return {c, cp.squaredNorm(), Feature::vertex2};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const Vec3 q = a + (d2 / (d2 - d6)) * ac;
    return {q, (p - q).squaredNorm(), Feature::edge20};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const Vec3 q = b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    return {q, (p - q).squaredNorm(), Feature::edge12};
  }
  const double denom = 1.0 / (va + vb + vc);
  const Vec3 q = a + ab * (vb * denom) + ac * (vc * denom);
  return {q, (p - q).squaredNorm(), Feature::face};
}

ShellGeometry::ShellGeometry(const Shell& shell, std::string_view what, bool* reoriented)
    : vertices_(shell.vertices), triangles_(shell.triangles) {
  const Index nv = vertices_.rows(), nt = triangles_.rows();
  if (nv < 4 || nt < 4)
    throw_input(what, ": a closed shell needs at least 4 vertices and 4 triangles, got ", nv,
                " and ", nt);
  for (Index v = 0; v < nv; ++v) {
    if (!vertices_.row(v).allFinite()) throw_input(what, ": vertex ", v, " is not finite");
    bbox_.extend(vertex(v));
  }
  for (Index t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      if (triangles_(t, k) < 0 || triangles_(t, k) >= nv)
        throw_input(what, ": triangle ", t, " refers to vertex ", triangles_(t, k),
                    ", allowed 0 to ", nv - 1);

  // Signed volume about the box centre, so that far-off coordinates do not
  // cancel digits.
  const Vec3 centre = 0.5 * (bbox_.lo + bbox_.hi);
  const double diag = bbox_.size().norm();
  double six_volume = 0.0;
  for (Index t = 0; t < nt; ++t) {
    const Vec3 a = corner(t, 0) - centre, b = corner(t, 1) - centre, c = corner(t, 2) - centre;
    const double twice_area = (b - a).cross(c - a).norm();
    if (!(twice_area > 1e-14 * diag * diag))
      throw_input(what, ": triangle ", t, " (vertices ", triangles_(t, 0), ", ", triangles_(t, 1),
                  ", ", triangles_(t, 2), ") has zero area");
    area_ += 0.5 * twice_area;
    six_volume += a.dot(b.cross(c));
  }

  // Closedness and orientation: each undirected edge exactly twice, once in
  // each direction.
  std::vector<std::tuple<Index, Index, Index, int>> half_edges; // (lo, hi, t, k)
  half_edges.reserve(3 * nt);
  for (Index t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const Index a = triangles_(t, k), b = triangles_(t, (k + 1) % 3);
      half_edges.emplace_back(std::min(a, b), std::max(a, b), t, k);
    }
  std::sort(half_edges.begin(), half_edges.end());
  edge_id_.assign(nt, {-1, -1, -1});
  std::vector<std::array<std::pair<Index, int>, 2>> edge_sides;
  for (std::size_t i = 0; i < half_edges.size();) {
    std::size_t j = i;
    while (j < half_edges.size() && std::get<0>(half_edges[j]) == std::get<0>(half_edges[i]) &&
           std::get<1>(half_edges[j]) == std::get<1>(half_edges[i]))
      ++j;
    const auto [lo, hi, t0, k0] = half_edges[i];
    if (j - i != 2)
      throw_input(what, ": edge (", lo, ", ", hi, ") is shared by ", j - i,
                  " triangles (first: ", t0, "); a closed manifold shell needs exactly 2");
    const auto [lo1, hi1, t1, k1] = half_edges[i + 1];
    if (triangles_(t0, k0) == triangles_(t1, k1))
      throw_input(what, ": triangles ", t0, " and ", t1, " run edge (", lo, ", ", hi,
                  ") in the same direction; the shell is not consistently oriented");
    const auto id = static_cast<Index>(edge_sides.size());
    edge_id_[t0][k0] = id;
    edge_id_[t1][k1] = id;
    edge_sides.push_back({std::pair{t0, k0}, std::pair{t1, k1}});
    i = j;
  }

  volume_ = six_volume / 6.0;
  if (!(std::abs(volume_) > 1e-12 * diag * diag * diag))
    throw_input(what, ": the shell encloses zero volume (", volume_, " m^3)");
  if (volume_ < 0.0) {
    triangles_.col(1).swap(triangles_.col(2));
    // Swapping corners 1 and 2 maps local edges 0→2 (reversed), 1→1, 2→0.
    for (auto& e : edge_id_) std::swap(e[0], e[2]);
    volume_ = -volume_;
    if (reoriented) *reoriented = true;
  } else if (reoriented) {
    *reoriented = false;
  }

  face_normal_.resize(nt);
  for (Index t = 0; t < nt; ++t)
    face_normal_[t] = (corner(t, 1) - corner(t, 0)).cross(corner(t, 2) - corner(t, 0)).normalized();

  // Edge pseudonormal: the two face normals' sum (equal angles of π).
  std::vector<Vec3> edge_sum(edge_sides.size(), Vec3::Zero());
  for (Index t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) edge_sum[edge_id_[t][k]] += face_normal_[t];
  edge_normal_.resize(nt);
  for (Index t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) edge_normal_[t][k] = edge_sum[edge_id_[t][k]].normalized();

  vertex_normal_.assign(nv, Vec3::Zero());
  vertex_valence_.assign(nv, 0);
  for (Index t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3 e1 = (corner(t, (k + 1) % 3) - corner(t, k)).normalized();
      const Vec3 e2 = (corner(t, (k + 2) % 3) - corner(t, k)).normalized();
      const double angle = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
      vertex_normal_[triangles_(t, k)] += angle * face_normal_[t];
      ++vertex_valence_[triangles_(t, k)];
    }
  for (auto& n : vertex_normal_)
    if (n.squaredNorm() > 0.0) n.normalize();
}

const Vec3& ShellGeometry::pseudonormal(Index t, Feature f) const {
  switch (f) {
  case Feature::face:
    return face_normal_[t];
  case Feature::vertex0:
    return vertex_normal_[triangles_(t, 0)];
  case Feature::vertex1:
    return vertex_normal_[triangles_(t, 1)];
  case Feature::vertex2:
    return vertex_normal_[triangles_(t, 2)];
  case Feature::edge01:
    return edge_normal_[t][0];
  case Feature::edge12:
    return edge_normal_[t][1];
  case Feature::edge20:
    return edge_normal_[t][2];
  }
  return face_normal_[t];
}

std::uint64_t ShellGeometry::feature_key(Index t, Feature f) const {
  // Two low bits say the kind, the rest the face, edge or vertex id.
  const auto tag = [](Index id, std::uint64_t kind) {
    return (static_cast<std::uint64_t>(id) << 2) | kind;
  };
  switch (f) {
  case Feature::face:
    return tag(t, 0);
  case Feature::vertex0:
    return tag(triangles_(t, 0), 2);
  case Feature::vertex1:
    return tag(triangles_(t, 1), 2);
  case Feature::vertex2:
    return tag(triangles_(t, 2), 2);
  case Feature::edge01:
    return tag(edge_id_[t][0], 1);
  case Feature::edge12:
    return tag(edge_id_[t][1], 1);
  case Feature::edge20:
    return tag(edge_id_[t][2], 1);
  }
  return tag(t, 0);
}

int ShellGeometry::feature_multiplicity(Index t, Feature f) const {
  switch (f) {
  case Feature::face:
    return 1;
  case Feature::vertex0:
    return vertex_valence_[triangles_(t, 0)];
  case Feature::vertex1:
    return vertex_valence_[triangles_(t, 1)];
  case Feature::vertex2:
    return vertex_valence_[triangles_(t, 2)];
  default:
    return 2;
  }
}

} // namespace fdem::cooker
