#include "solver/coupling/coupling_interface.hpp"

#include "shared/util/error.hpp"
#include "solver/fem/element_locator.hpp"
#include "solver/fem/face_projection.hpp"
#include "solver/fem/shape_functions.hpp"

#include <Eigen/Dense>

#include <boost/geometry.hpp>
#include <boost/geometry/index/rtree.hpp>
#include <limits>

namespace fdem {

namespace {

namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;
using BPoint = bg::model::point<double, 3, bg::cs::cartesian>;
using BBox = bg::model::box<BPoint>;
using Item = std::pair<BBox, std::size_t>;

FaceProjection project(const VolumeMesh& mesh, const std::array<Index, 4>& nodes, int npf,
                       const Point3& p) {
  if (npf == 4) {
    std::array<Point3, 4> c;
    for (int a = 0; a < 4; ++a) c[a] = mesh.nodes.row(nodes[a]).transpose();
    return project_onto_q4(c, p);
  }
  std::array<Point3, 3> c;
  for (int a = 0; a < 3; ++a) c[a] = mesh.nodes.row(nodes[a]).transpose();
  return project_onto_t3(c, p);
}

void check_interface_input(const VolumeMesh& mesh, std::span<const std::uint8_t> element_active,
                           const MatX3d& de_reference, const Eigen::VectorXd& de_radius,
                           std::span<const std::uint8_t> on_boundary,
                           std::span<const Index> de_element) {
  const Index n = de_reference.rows();
  if (de_radius.size() != n || static_cast<Index>(on_boundary.size()) != n)
    throw_input("coupling interface: ", n, " DE centres but ", de_radius.size(), " radii and ",
                on_boundary.size(), " boundary flags");
  if (static_cast<Index>(element_active.size()) != mesh.num_elements())
    throw_input("coupling interface: ", element_active.size(), " activity flags for ",
                mesh.num_elements(), " elements");
  if (!de_element.empty() && static_cast<Index>(de_element.size()) != n)
    throw_input("coupling interface: ", n, " DE centres but ", de_element.size(),
                " holding elements");
  for (const Index e : de_element)
    if (e >= mesh.num_elements())
      throw_input("coupling interface: a DE is held by element ", e, " (allowed -1 to ",
                  mesh.num_elements() - 1, ")");
}

// The boundary faces of the DE region, with an R-tree of their bounding boxes.
struct RegionFaces {
  struct Face {
    std::array<Index, 4> nodes;
    bool coupling; // shared with an active FE element
    SubsetFace where;
    Index hits = 0;
  };
  std::vector<Face> faces;
  bgi::rtree<Item, bgi::rstar<16>> tree;
  Index coupling_faces = 0;

  RegionFaces(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
              std::span<const Index> de_elements, std::span<const std::uint8_t> element_active) {
    const std::vector<SubsetFace> subset = subset_boundary_faces(mesh, adjacency, de_elements);
    const int npf = nodes_per_face(mesh.type);
    faces.reserve(subset.size());
    std::vector<Item> items;
    items.reserve(subset.size());
    for (const SubsetFace& f : subset) {
      const bool coupling =
          f.outside_element >= 0 && element_active[static_cast<std::size_t>(f.outside_element)];
      faces.push_back({element_face(mesh, f.element, f.local_face), coupling, f, 0});
      coupling_faces += coupling ? 1 : 0;
      Point3 lo = Point3::Constant(std::numeric_limits<double>::infinity());
      Point3 hi = -lo;
      for (int a = 0; a < npf; ++a) {
        const Point3 x = mesh.nodes.row(faces.back().nodes[a]).transpose();
        lo = lo.cwiseMin(x);
        hi = hi.cwiseMax(x);
      }
      items.emplace_back(BBox(BPoint(lo.x(), lo.y(), lo.z()), BPoint(hi.x(), hi.y(), hi.z())),
                         faces.size() - 1);
    }
    tree = bgi::rtree<Item, bgi::rstar<16>>(items.begin(), items.end());
  }

  // The nearest face within `reach` of x that touches `holder` (any when −1), or
  // faces.size(); its projection in `best_projection`.
  std::size_t nearest(const VolumeMesh& mesh, const Point3& x, double reach, Index holder,
                      std::vector<Item>& hits, FaceProjection& best_projection) const {
    const int npf = nodes_per_face(mesh.type);
    hits.clear();
    tree.query(bgi::intersects(BBox(BPoint(x.x() - reach, x.y() - reach, x.z() - reach),
                                    BPoint(x.x() + reach, x.y() + reach, x.z() + reach))),
               std::back_inserter(hits));
    double best = std::numeric_limits<double>::infinity();
    std::size_t best_face = 0;
    // Ties (a DE facing an edge between two faces) go to the lower face index, so the
    // result does not depend on the R-tree's internal order.
    std::sort(hits.begin(), hits.end(),
              [](const Item& a, const Item& b) { return a.second < b.second; });
    auto touches_holder = [&](const Face& f) {
      if (holder < 0) return true;
      for (int a = 0; a < npf; ++a)
        if (element_has_node(mesh, holder, f.nodes[static_cast<std::size_t>(a)])) return true;
      return false;
    };
    for (const Item& h : hits) {
      const Face& f = faces[h.second];
      if (!touches_holder(f)) continue;
      const FaceProjection pr = project(mesh, f.nodes, npf, x);
      if (pr.distance < best) {
        best = pr.distance;
        best_face = h.second;
        best_projection = pr;
      }
    }
    return best <= reach ? best_face : faces.size();
  }
};

CouplingPoint coupling_point(Index p, const RegionFaces::Face& f, int npf,
                             const FaceProjection& pr) {
  CouplingPoint cp;
  cp.particle = p;
  cp.de_element = f.where.element;
  cp.local_face = f.where.local_face;
  cp.fe_element = f.where.outside_element;
  cp.num_nodes = npf;
  for (int a = 0; a < npf; ++a) {
    cp.nodes[static_cast<std::size_t>(a)] = f.nodes[static_cast<std::size_t>(a)];
    cp.shape[static_cast<std::size_t>(a)] = pr.shape[static_cast<std::size_t>(a)];
  }
  cp.point = pr.point;
  cp.face_point = pr.point;
  cp.distance = pr.distance;
  return cp;
}

} // namespace

CouplingInterface find_coupling_interface(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                                          std::span<const Index> de_elements,
                                          std::span<const std::uint8_t> element_active,
                                          const MatX3d& de_reference,
                                          const Eigen::VectorXd& de_radius,
                                          std::span<const std::uint8_t> on_boundary,
                                          bool check_unmatched, std::span<const Index> de_element) {
  check_interface_input(mesh, element_active, de_reference, de_radius, on_boundary, de_element);
  const Index n = de_reference.rows();
  const int npf = nodes_per_face(mesh.type);
  RegionFaces region(mesh, adjacency, de_elements, element_active);
  CouplingInterface out;
  out.coupling_faces = region.coupling_faces;
  // Each flagged DE's nearest face on its own (in parallel), then counted in DE order.
  std::vector<Index> flagged;
  for (Index p = 0; p < n; ++p)
    if (on_boundary[static_cast<std::size_t>(p)]) flagged.push_back(p);
  const Index nf = static_cast<Index>(flagged.size());
  std::vector<std::size_t> nearest(static_cast<std::size_t>(nf));
  std::vector<FaceProjection> projection(static_cast<std::size_t>(nf));
#pragma omp parallel if (nf >= 512)
  {
    std::vector<Item> hits;
#pragma omp for schedule(static)
    for (Index q = 0; q < nf; ++q) {
      const Index p = flagged[static_cast<std::size_t>(q)];
      const Index holder = de_element.empty() ? -1 : de_element[static_cast<std::size_t>(p)];
      nearest[static_cast<std::size_t>(q)] =
          region.nearest(mesh, de_reference.row(p).transpose(), 2.0 * de_radius[p], holder, hits,
                         projection[static_cast<std::size_t>(q)]);
    }
  }
  for (Index q = 0; q < nf; ++q) {
    const Index p = flagged[static_cast<std::size_t>(q)];
    ++out.boundary_particles;
    const std::size_t k = nearest[static_cast<std::size_t>(q)];
    const FaceProjection& pr = projection[static_cast<std::size_t>(q)];
    if (k == region.faces.size()) {
      ++out.unmatched_particles;
      continue;
    }
    RegionFaces::Face& f = region.faces[k];
    if (!f.coupling) continue;
    ++f.hits;
    out.points.push_back(coupling_point(p, f, npf, pr));
  }
  for (const RegionFaces::Face& f : region.faces)
    if (f.coupling && f.hits == 0) ++out.coupling_faces_without_point;

  if (out.coupling_faces > 0 && out.points.empty())
    throw_input("coupling interface: the DE region has ", out.coupling_faces,
                " faces shared with FE elements but none of its ", out.boundary_particles,
                " boundary DEs faces one (allowed: at least one coupled DE)");
  if (check_unmatched && out.unmatched_particles * 10 > out.boundary_particles &&
      out.boundary_particles > 0)
    throw_input("coupling interface: ", out.unmatched_particles, " of ", out.boundary_particles,
                " boundary DEs lie more than 2 radii from every face of their region (allowed "
                "10 %): the packing does not fill the replaced elements");
  return out;
}

void extrapolate_to_centres(const VolumeMesh& mesh, CouplingInterface& iface,
                            const MatX3d& de_reference, double fraction) {
  if (!(fraction >= 0.0 && fraction <= 1.0))
    throw_input("coupling extrapolation: fraction ", fraction, " of the arm (allowed 0 to 1)");
  const int npe = nodes_per_element(mesh.type);
  for (CouplingPoint& cp : iface.points) {
    if (cp.fe_element < 0 || cp.fe_element >= mesh.num_elements())
      throw_input("coupling extrapolation: DE ", cp.particle, " faces element ", cp.fe_element,
                  " (allowed 0 to ", mesh.num_elements() - 1, ")");
    if (cp.particle < 0 || cp.particle >= de_reference.rows())
      throw_input("coupling extrapolation: DE ", cp.particle, " of ", de_reference.rows());
    const ElementPoint at = local_coordinates(mesh, cp.fe_element, cp.face_point);
    const auto n = shape_functions(mesh.type, at.xi);
    const auto dn = shape_derivatives(mesh.type, at.xi);
    const Point3 x = de_reference.row(cp.particle).transpose();
    // ∇N_a·d = ∂N_a/∂ξ · J⁻¹ d.
    const Point3 target = cp.face_point + fraction * (x - cp.face_point);
    const Vec3 dxi =
        reference_jacobian(mesh, cp.fe_element, at.xi).inverse() * (target - cp.face_point);
    cp.num_nodes = npe;
    for (int a = 0; a < 8; ++a) {
      const auto s = static_cast<std::size_t>(a);
      cp.nodes[s] = a < npe ? mesh.elements(cp.fe_element, a) : -1;
      cp.shape[s] =
          a < npe ? n[s] + dn[s][0] * dxi[0] + dn[s][1] * dxi[1] + dn[s][2] * dxi[2] : 0.0;
    }
    cp.point = target;
  }
}

double coupling_point_fraction(CouplingPointRule rule) {
  switch (rule) {
  case CouplingPointRule::face:
    return 0.0;
  case CouplingPointRule::midpoint:
    return 0.5;
  case CouplingPointRule::centre:
    return 1.0;
  }
  return 0.5;
}

CouplingPointRule coupling_point_rule(const std::string& name) {
  if (name == "face") return CouplingPointRule::face;
  if (name == "midpoint") return CouplingPointRule::midpoint;
  if (name == "centre") return CouplingPointRule::centre;
  throw_input("coupling point '", name, "': allowed face, midpoint, centre");
}

} // namespace fdem
