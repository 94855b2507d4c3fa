#include "solver/fem/element_locator.hpp"

#include "shared/util/error.hpp"
#include "solver/fem/face_projection.hpp"
#include "solver/fem/shape_functions.hpp"

#include <Eigen/Dense>
#include <boost/geometry.hpp>
#include <boost/geometry/index/rtree.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

namespace fdem {

namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;

namespace {

using BPoint = bg::model::point<double, 3, bg::cs::cartesian>;
using BBox = bg::model::box<BPoint>;
using TreeItem = std::pair<BBox, Index>;

// A point on a face or at a node of the reference element counts as inside: round-off of
// the inverse map is ~1e-15, and a neighbour gives the same interpolated value there.
constexpr double inside_tolerance = 1e-10;

Point3 node(const VolumeMesh& mesh, Index element, int a) {
  return mesh.nodes.row(mesh.elements(element, a)).transpose();
}

double element_size(const VolumeMesh& mesh, Index element) {
  Box3 box;
  for (int a = 0; a < nodes_per_element(mesh.type); ++a) box.extend(node(mesh, element, a));
  return box.size().norm();
}

// Jacobian J_ik = ∂x_i/∂ξ_k at ξ.
Mat3 jacobian(const VolumeMesh& mesh, Index element, const std::array<double, 3>& xi) {
  const auto d = shape_derivatives(mesh.type, xi);
  Mat3 j = Mat3::Zero();
  for (int a = 0; a < nodes_per_element(mesh.type); ++a) {
    const Point3 x = node(mesh, element, a);
    for (int k = 0; k < 3; ++k) j.col(k) += d[a][k] * x;
  }
  return j;
}

// Closest point of the element's surface (the point is outside it).
ElementPoint closest_on_surface(const VolumeMesh& mesh, Index element, const Point3& p) {
  ElementPoint best;
  best.element = element;
  best.distance = std::numeric_limits<double>::infinity();
  if (mesh.type == ElementType::H8) {
    for (const auto& face : h8_faces) {
      std::array<Point3, 4> corners;
      for (int c = 0; c < 4; ++c) corners[c] = node(mesh, element, face[c]);
      const FaceProjection fp = project_onto_q4(corners, p);
      if (fp.distance < best.distance) {
        best.distance = fp.distance;
        // The trilinear map restricted to a face is that face's bilinear map, so the
        // reference point is the same Q4 interpolation of the reference corners.
        best.xi = {0.0, 0.0, 0.0};
        for (int c = 0; c < 4; ++c)
          for (int k = 0; k < 3; ++k) best.xi[k] += fp.shape[c] * h8_reference_nodes[face[c]][k];
      }
    }
  } else {
    for (const auto& face : t4_faces) {
      std::array<Point3, 3> corners;
      for (int c = 0; c < 3; ++c) corners[c] = node(mesh, element, face[c]);
      const FaceProjection fp = project_onto_t3(corners, p);
      if (fp.distance < best.distance) {
        best.distance = fp.distance;
        std::array<double, 4> n{0.0, 0.0, 0.0, 0.0};
        for (int c = 0; c < 3; ++c) n[face[c]] = fp.shape[c];
        best.xi = {n[1], n[2], n[3]};
      }
    }
  }
  return best;
}

double box_distance(const BBox& b, const Point3& p) {
  double d2 = 0.0;
  const double lo[3] = {bg::get<bg::min_corner, 0>(b), bg::get<bg::min_corner, 1>(b),
                        bg::get<bg::min_corner, 2>(b)};
  const double hi[3] = {bg::get<bg::max_corner, 0>(b), bg::get<bg::max_corner, 1>(b),
                        bg::get<bg::max_corner, 2>(b)};
  for (int k = 0; k < 3; ++k) {
    const double e = std::max({lo[k] - p[k], 0.0, p[k] - hi[k]});
    d2 += e * e;
  }
  return std::sqrt(d2);
}

} // namespace

Point3 map_to_reference(const VolumeMesh& mesh, Index element, const std::array<double, 3>& xi) {
  const auto n = shape_functions(mesh.type, xi);
  Point3 x = Point3::Zero();
  for (int a = 0; a < nodes_per_element(mesh.type); ++a) x += n[a] * node(mesh, element, a);
  return x;
}

ElementPoint local_coordinates(const VolumeMesh& mesh, Index element, const Point3& p) {
  ElementPoint out;
  out.element = element;
  bool converged = false;
  if (mesh.type == ElementType::T4) {
    const Point3 x0 = node(mesh, element, 0);
    Mat3 m;
    for (int k = 0; k < 3; ++k) m.col(k) = node(mesh, element, k + 1) - x0;
    const Vec3 l = m.partialPivLu().solve(p - x0);
    out.xi = {l[0], l[1], l[2]};
    converged = true;
    out.inside = l.minCoeff() >= -inside_tolerance && l.sum() <= 1.0 + inside_tolerance;
  } else {
    // Newton on x(ξ) = p from the centre. Inside a valid element det J > 0 and the
    // iteration converges quadratically; the backtracking on |r| only guards the
    // outside, where the trilinear map may fold.
    const double h = element_size(mesh, element);
    const double stop = 1e-14 * h;
    Vec3 xi = Vec3::Zero();
    auto as_array = [](const Vec3& v) { return std::array<double, 3>{v[0], v[1], v[2]}; };
    Vec3 r = p - map_to_reference(mesh, element, as_array(xi));
    for (int it = 0; it < 50 && r.norm() > stop; ++it) {
      const Mat3 j = jacobian(mesh, element, as_array(xi));
      const Eigen::PartialPivLU<Mat3> lu(j);
      if (!(std::abs(j.determinant()) > 1e-300)) break;
      Vec3 step = lu.solve(r);
      Vec3 next = (xi + step).cwiseMax(-4.0).cwiseMin(4.0);
      Vec3 r_next = p - map_to_reference(mesh, element, as_array(next));
      for (int halving = 0; halving < 30 && r_next.norm() > r.norm(); ++halving) {
        step *= 0.5;
        next = (xi + step).cwiseMax(-4.0).cwiseMin(4.0);
        r_next = p - map_to_reference(mesh, element, as_array(next));
      }
      const bool stagnated = (next - xi).lpNorm<Eigen::Infinity>() < 1e-15;
      xi = next;
      r = r_next;
      if (stagnated) break;
    }
    converged = r.norm() <= 1e-12 * h;
    out.xi = as_array(xi);
    out.inside = converged && xi.lpNorm<Eigen::Infinity>() <= 1.0 + inside_tolerance;
  }
  if (!out.inside) out = closest_on_surface(mesh, element, p);
  return out;
}

struct ElementLocator::Tree {
  bgi::rtree<TreeItem, bgi::rstar<16>> rtree;
};

ElementLocator::ElementLocator(const VolumeMesh& mesh, std::span<const Index> elements)
    : mesh_(&mesh), tree_(std::make_unique<Tree>()) {
  std::vector<TreeItem> items;
  items.reserve(elements.size());
  for (const Index e : elements) {
    if (e < 0 || e >= mesh.num_elements())
      throw_input("field transfer: candidate element ", e, " out of range (allowed 0 to ",
                  mesh.num_elements() - 1, ")");
    Box3 box;
    for (int a = 0; a < nodes_per_element(mesh.type); ++a) box.extend(node(mesh, e, a));
    // Padded so that points on a face (up to the inverse map's tolerance) find the element.
    const double pad = 1e-9 * box.size().norm();
    items.emplace_back(BBox(BPoint(box.lo.x() - pad, box.lo.y() - pad, box.lo.z() - pad),
                            BPoint(box.hi.x() + pad, box.hi.y() + pad, box.hi.z() + pad)),
                       e);
  }
  tree_->rtree = bgi::rtree<TreeItem, bgi::rstar<16>>(items.begin(), items.end());
}

ElementLocator::~ElementLocator() = default;
ElementLocator::ElementLocator(ElementLocator&&) noexcept = default;
ElementLocator& ElementLocator::operator=(ElementLocator&&) noexcept = default;

ElementPoint ElementLocator::locate(const Point3& p) const {
  const auto& tree = tree_->rtree;
  if (tree.empty()) throw_input("field transfer: no candidate element to locate a point in");
  const BPoint bp(p.x(), p.y(), p.z());

  std::vector<TreeItem> hits;
  tree.query(bgi::intersects(bp), std::back_inserter(hits));
  std::sort(hits.begin(), hits.end(),
            [](const TreeItem& a, const TreeItem& b) { return a.second < b.second; });
  ElementPoint best;
  best.distance = std::numeric_limits<double>::infinity();
  for (const TreeItem& item : hits) {
    const ElementPoint ep = local_coordinates(*mesh_, item.second, p);
    if (ep.inside) return ep;
    if (ep.distance < best.distance) best = ep;
  }

  // Outside every candidate: the incremental nearest query returns boxes by increasing
  // distance, and a box is never farther than its element, so stop at the first box
  // farther than the best element found.
  for (auto it = tree.qbegin(bgi::nearest(bp, static_cast<unsigned>(tree.size())));
       it != tree.qend(); ++it) {
    if (box_distance(it->first, p) > best.distance) break;
    const ElementPoint ep = local_coordinates(*mesh_, it->second, p);
    if (ep.inside) return ep;
    if (ep.distance < best.distance || (ep.distance == best.distance && ep.element < best.element))
      best = ep;
  }
  return best;
}

ElementPoint locate(const VolumeMesh& mesh, std::span<const Index> elements, const Point3& p) {
  return ElementLocator(mesh, elements).locate(p);
}

Vec3 interpolate(const VolumeMesh& mesh, const MatX3d& field, Index element,
                 const std::array<double, 3>& xi) {
  const auto n = shape_functions(mesh.type, xi);
  Vec3 f = Vec3::Zero();
  for (int a = 0; a < nodes_per_element(mesh.type); ++a)
    f += n[a] * field.row(mesh.elements(element, a)).transpose();
  return f;
}

Mat3 field_gradient(const VolumeMesh& mesh, const MatX3d& field, Index element,
                    const std::array<double, 3>& xi) {
  const auto d = shape_derivatives(mesh.type, xi);
  // ∂f_i/∂ξ_k, then ∇f = (∂f/∂ξ) J⁻¹.
  Mat3 df = Mat3::Zero();
  for (int a = 0; a < nodes_per_element(mesh.type); ++a) {
    const Vec3 fa = field.row(mesh.elements(element, a)).transpose();
    for (int k = 0; k < 3; ++k) df.col(k) += d[a][k] * fa;
  }
  const Mat3 j = jacobian(mesh, element, xi);
  return df * j.inverse();
}

Mat3 reference_jacobian(const VolumeMesh& mesh, Index element, const std::array<double, 3>& xi) {
  return jacobian(mesh, element, xi);
}

} // namespace fdem
