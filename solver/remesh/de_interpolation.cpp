#include "solver/remesh/de_interpolation.hpp"

#include "shared/util/error.hpp"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Spatial_sort_traits_adapter_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/property_map.h>
#include <CGAL/spatial_sort.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <utility>

namespace fdem {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<Index, Kernel>;
using Tds = CGAL::Triangulation_data_structure_3<VertexBase>;
using Delaunay = CGAL::Delaunay_triangulation_3<Kernel, Tds>;
using CgalPoint = Delaunay::Point;
using Cell = Delaunay::Cell_handle;

// A tetrahedron with |6V| below this fraction of (longest edge)³ is treated as flat: its
// barycentric coordinates would carry errors of order ε/kFlat. A regular one has 1/√2.
constexpr double kFlat = 1e-12;
// How far below zero a barycentric coordinate may be and the point still count as inside
// a neighbour of a flat cell (rounding of coordinates that are exactly 0 on a shared face).
constexpr double kContain = 1e-12;

Vec3 to_vec(const CgalPoint& p) {
  return Vec3(p.x(), p.y(), p.z());
}

double det(const Vec3& a, const Vec3& b, const Vec3& c) {
  return a.dot(b.cross(c));
}

// T4 shape functions of p in the finite cell c, or false when c is flat. Vertices are
// shifted so that p is the origin: the four sub-volumes then are plain triple products of
// vectors of the cell's size, which keeps rounding relative to the cell, not to |p|.
bool barycentric(const Cell& c, const Vec3& p, std::array<double, 4>& lambda) {
  std::array<Vec3, 4> v;
  for (int i = 0; i < 4; ++i) v[i] = to_vec(c->vertex(i)->point()) - p;
  double longest = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) longest = std::max(longest, (v[i] - v[j]).norm());
  const double six_volume = det(v[1] - v[0], v[2] - v[0], v[3] - v[0]);
  if (!(std::abs(six_volume) > kFlat * longest * longest * longest)) return false;
  // Sub-volume i: vertex i replaced by p = 0, same vertex order, so Σ = six_volume.
  lambda[0] = det(v[1], v[2], v[3]);
  lambda[1] = -det(v[0], v[2], v[3]);
  lambda[2] = det(v[0], v[1], v[3]);
  lambda[3] = -det(v[0], v[1], v[2]);
  const double sum = lambda[0] + lambda[1] + lambda[2] + lambda[3];
  for (double& l : lambda) l /= sum;
  return true;
}

void check_finite(const MatX3d& points, const char* what) {
  for (Eigen::Index r = 0; r < points.rows(); ++r)
    if (!points.row(r).allFinite())
      throw_input("DE interpolation: ", what, " point ", r, " is not finite (", points(r, 0), ", ",
                  points(r, 1), ", ", points(r, 2), ")");
}

} // namespace

struct DeInterpolator::Triangulation {
  Delaunay delaunay;
};

DeInterpolator::DeInterpolator(const MatX3d& old_reference)
    : tri_(std::make_unique<Triangulation>()), num_old_(old_reference.rows()) {
  if (num_old_ == 0)
    throw_input("DE interpolation: no old DE centre to interpolate from (allowed: N_old >= 1)");
  check_finite(old_reference, "old DE centre");
  std::vector<std::pair<CgalPoint, Index>> points;
  points.reserve(static_cast<std::size_t>(num_old_));
  for (Index i = 0; i < num_old_; ++i)
    points.emplace_back(CgalPoint(old_reference(i, 0), old_reference(i, 1), old_reference(i, 2)),
                        i);
  // The range insert spatially sorts (fixed-seed shuffle + Hilbert order): deterministic.
  tri_->delaunay.insert(points.begin(), points.end());
}

DeInterpolator::~DeInterpolator() = default;
DeInterpolator::DeInterpolator(DeInterpolator&&) noexcept = default;
DeInterpolator& DeInterpolator::operator=(DeInterpolator&&) noexcept = default;

int DeInterpolator::dimension() const {
  return tri_->delaunay.dimension();
}

std::vector<DeInterpolator::Weights> DeInterpolator::weights(const MatX3d& query) const {
  check_finite(query, "query");
  const Delaunay& dt = tri_->delaunay;
  const auto n = static_cast<std::size_t>(query.rows());
  num_outside_last_ = 0;
  if (n == 0) return {};
  std::vector<CgalPoint> points;
  points.reserve(n);
  for (std::size_t q = 0; q < n; ++q) {
    const auto r = static_cast<Eigen::Index>(q);
    points.emplace_back(query(r, 0), query(r, 1), query(r, 2));
  }
  // Visiting the queries in spatial order lets each walk start next to the previous one;
  // the order depends only on the queries, so the result does too.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  using PointMap = CGAL::Pointer_property_map<CgalPoint>::const_type;
  CGAL::spatial_sort(order.begin(), order.end(),
                     CGAL::Spatial_sort_traits_adapter_3<Kernel, PointMap>(
                         CGAL::make_property_map(std::as_const(points))));

  std::vector<Weights> out(n);
  Index outside = 0;
  Cell hint;
  for (const std::size_t q : order) {
    const CgalPoint& cp = points[q];
    const Vec3 p = to_vec(cp);
    Weights& w = out[q];
    bool found = false;
    if (dt.dimension() == 3) {
      Delaunay::Locate_type type;
      int li = 0;
      int lj = 0;
      const Cell c = dt.locate(cp, type, li, lj, hint);
      hint = c;
      if (type == Delaunay::VERTEX) {
        // Exactly an old centre: its value, not one re-summed from rounded coordinates.
        for (int i = 0; i < 4; ++i) {
          w.index[i] = c->vertex(i)->info();
          w.weight[i] = i == li ? 1.0 : 0.0;
        }
        found = true;
      } else if (type == Delaunay::CELL || type == Delaunay::FACET || type == Delaunay::EDGE) {
        std::array<double, 4> lambda{};
        Cell use = c;
        found = barycentric(c, p, lambda);
        // A flat cell of cospherical centres (a lattice, say) has p on its plane, so p is
        // also on a face of a neighbour that is a proper tetrahedron.
        for (int f = 0; f < 4 && !found; ++f) {
          const Cell nb = c->neighbor(f);
          if (dt.is_infinite(nb) || !barycentric(nb, p, lambda)) continue;
          if (*std::min_element(lambda.begin(), lambda.end()) >= -kContain) {
            use = nb;
            found = true;
          }
        }
        if (found)
          for (int i = 0; i < 4; ++i) {
            w.index[i] = use->vertex(i)->info();
            w.weight[i] = lambda[i];
          }
      }
    }
    w.inside = found;
    if (!found) {
      const Index nearest = dt.nearest_vertex(cp, hint)->info();
      w.index = {nearest, nearest, nearest, nearest};
      w.weight = {1.0, 0.0, 0.0, 0.0};
      ++outside;
    }
  }
  num_outside_last_ = outside;
  return out;
}

Eigen::MatrixXd interpolate(const std::vector<DeInterpolator::Weights>& weights,
                            const Eigen::MatrixXd& old_values) {
  Eigen::MatrixXd out =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(weights.size()), old_values.cols());
  for (std::size_t q = 0; q < weights.size(); ++q) {
    const auto& w = weights[q];
    for (int a = 0; a < 4; ++a) {
      if (w.index[a] < 0 || w.index[a] >= old_values.rows())
        throw_input("DE interpolation: stencil ", q, " names old DE ", w.index[a], " but only ",
                    old_values.rows(), " old values were given");
      out.row(static_cast<Eigen::Index>(q)) += w.weight[a] * old_values.row(w.index[a]);
    }
  }
  return out;
}

std::vector<Quat> interpolate_rotations(const std::vector<DeInterpolator::Weights>& weights,
                                        const std::vector<Quat>& old_orientation) {
  Eigen::MatrixXd theta(static_cast<Eigen::Index>(old_orientation.size()), 3);
  for (std::size_t i = 0; i < old_orientation.size(); ++i)
    theta.row(static_cast<Eigen::Index>(i)) = rotation_vector_from_quat(old_orientation[i]);
  const Eigen::MatrixXd blended = interpolate(weights, theta);
  std::vector<Quat> out;
  out.reserve(weights.size());
  for (Eigen::Index q = 0; q < blended.rows(); ++q)
    out.push_back(quat_from_rotation_vector(blended.row(q).transpose()));
  return out;
}

} // namespace fdem
