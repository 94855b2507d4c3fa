#include "shared/mesh/volume_mesh.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fdem {

namespace {

// An element whose volume is below this fraction of (node bounding-box
// diagonal)³ is degenerate: at that ratio the volume is round-off of the
// coordinates, not geometry.
constexpr double kDegenerateRatio = 1e-12;

const double kGauss = 1.0 / std::sqrt(3.0);

// Jacobian determinant of the trilinear H8 map at reference point (ξ, η, ζ). The
// derivatives are those of solver/fem/shape_functions.hpp, written out here because shared/
// does not depend on solver/. A packed region's DE density comes from the sum of these
// (element_volume), so their arithmetic feeds the results.
double h8_jacobian_det(const VolumeMesh& mesh, Index e, double xi, double eta, double zeta) {
  Mat3 jac = Mat3::Zero(); // jac(i, j) = ∂x_i/∂ξ_j
  for (int a = 0; a < 8; ++a) {
    const auto& r = h8_reference_nodes[static_cast<std::size_t>(a)];
    const double fx = 1.0 + xi * r[0];
    const double fy = 1.0 + eta * r[1];
    const double fz = 1.0 + zeta * r[2];
    const Vec3 dn(0.125 * r[0] * fy * fz, 0.125 * r[1] * fx * fz, 0.125 * r[2] * fx * fy);
    const Vec3 x = mesh.nodes.row(mesh.elements(e, a)).transpose();
    jac += x * dn.transpose();
  }
  return jac.determinant();
}

double t4_volume(const VolumeMesh& mesh, Index e) {
  const Vec3 x0 = mesh.nodes.row(mesh.elements(e, 0)).transpose();
  const Vec3 a = mesh.nodes.row(mesh.elements(e, 1)).transpose() - x0;
  const Vec3 b = mesh.nodes.row(mesh.elements(e, 2)).transpose() - x0;
  const Vec3 c = mesh.nodes.row(mesh.elements(e, 3)).transpose() - x0;
  return a.dot(b.cross(c)) / 6.0;
}

template <class Fn>
void for_each_gauss_point(Fn&& fn) {
  for (double xi : {-kGauss, kGauss})
    for (double eta : {-kGauss, kGauss})
      for (double zeta : {-kGauss, kGauss}) fn(xi, eta, zeta);
}

} // namespace

const char* to_string(ElementType t) {
  switch (t) {
  case ElementType::H8:
    return "H8";
  case ElementType::T4:
    return "T4";
  }
  return "unknown";
}

double element_volume(const VolumeMesh& mesh, Index element) {
  FDEM_ASSERT(element >= 0 && element < mesh.num_elements());
  if (mesh.type == ElementType::T4) return t4_volume(mesh, element);
  double volume = 0.0; // all eight Gauss weights are 1
  for_each_gauss_point([&](double xi, double eta, double zeta) {
    volume += h8_jacobian_det(mesh, element, xi, eta, zeta);
  });
  return volume;
}

double mesh_volume(const VolumeMesh& mesh) {
  double volume = 0.0;
  for (Index e = 0; e < mesh.num_elements(); ++e) volume += element_volume(mesh, e);
  return volume;
}

Box3 mesh_bbox(const VolumeMesh& mesh) {
  Box3 box;
  for (Index i = 0; i < mesh.num_nodes(); ++i) box.extend(mesh.nodes.row(i).transpose());
  return box;
}

Point3 element_centroid(const VolumeMesh& mesh, Index element) {
  const int n = nodes_per_element(mesh.type);
  Point3 c = Point3::Zero();
  for (int a = 0; a < n; ++a) c += mesh.nodes.row(mesh.elements(element, a)).transpose();
  return c / n;
}

bool element_has_node(const VolumeMesh& mesh, Index element, Index node) {
  for (int a = 0; a < nodes_per_element(mesh.type); ++a)
    if (mesh.elements(element, a) == node) return true;
  return false;
}

bool elements_touch(const VolumeMesh& mesh, Index a, Index b) {
  for (int k = 0; k < nodes_per_element(mesh.type); ++k)
    if (element_has_node(mesh, b, mesh.elements(a, k))) return true;
  return false;
}

std::array<Index, 4> element_face(const VolumeMesh& mesh, Index element, int face) {
  FDEM_ASSERT(face >= 0 && face < faces_per_element(mesh.type));
  std::array<Index, 4> nodes{-1, -1, -1, -1};
  const auto f = static_cast<std::size_t>(face);
  for (std::size_t a = 0; a < static_cast<std::size_t>(nodes_per_face(mesh.type)); ++a)
    nodes[a] =
        mesh.elements(element, mesh.type == ElementType::H8 ? h8_faces[f][a] : t4_faces[f][a]);
  return nodes;
}

void check_mesh(const VolumeMesh& mesh, const std::string& what) {
  const int npe = nodes_per_element(mesh.type);
  const Index n = mesh.num_nodes();
  if (mesh.elements.rows() > 0 && mesh.elements.cols() != npe)
    throw_input(what, ": ", to_string(mesh.type), " elements need ", npe,
                " nodes each, the element table has ", mesh.elements.cols(), " columns");
  for (Index i = 0; i < n; ++i)
    if (!mesh.nodes.row(i).allFinite())
      throw_input(what, ": node ", i, " has a non-finite coordinate (", mesh.nodes(i, 0), ", ",
                  mesh.nodes(i, 1), ", ", mesh.nodes(i, 2), ")");

  for (Index e = 0; e < mesh.num_elements(); ++e) {
    for (int a = 0; a < npe; ++a) {
      const Index id = mesh.elements(e, a);
      if (id < 0 || id >= n)
        throw_input(what, ": element ", e, " node ", a, " is ", id, ", allowed 0 to ", n - 1);
      for (int b = 0; b < a; ++b)
        if (mesh.elements(e, b) == id)
          throw_input(what, ": element ", e, " is degenerate: node ", id,
                      " appears twice (local nodes ", b, " and ", a, ")");
    }
    Box3 box;
    for (int a = 0; a < npe; ++a) box.extend(mesh.nodes.row(mesh.elements(e, a)).transpose());
    const double scale = std::pow(box.size().norm(), 3);
    const double volume = element_volume(mesh, e);
    if (!(volume > kDegenerateRatio * scale))
      throw_input(what, ": element ", e, " has non-positive volume ", volume,
                  " (inverted or degenerate; allowed: > 0 with the node order of volume_mesh.hpp)");
    if (mesh.type == ElementType::H8) {
      double min_det = std::numeric_limits<double>::infinity();
      for_each_gauss_point([&](double xi, double eta, double zeta) {
        min_det = std::min(min_det, h8_jacobian_det(mesh, e, xi, eta, zeta));
      });
      // 8 det J is the volume the element would have with that Jacobian throughout.
      if (!(8.0 * min_det > kDegenerateRatio * scale))
        throw_input(what, ": element ", e, " is inverted at a Gauss point (Jacobian determinant ",
                    min_det, " although its volume is ", volume, ")");
    }
  }

  for (const auto& [name, ids] : mesh.node_groups)
    for (Index id : ids)
      if (id < 0 || id >= n)
        throw_input(what, ": node group \"", name, "\" names node ", id, ", allowed 0 to ", n - 1);
  for (const auto& [name, ids] : mesh.element_groups)
    for (Index id : ids)
      if (id < 0 || id >= mesh.num_elements())
        throw_input(what, ": element group \"", name, "\" names element ", id, ", allowed 0 to ",
                    mesh.num_elements() - 1);
}

} // namespace fdem
