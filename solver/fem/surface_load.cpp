#include "solver/fem/surface_load.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <cmath>

namespace fdem {

LoadedFace loaded_face(const VolumeMesh& mesh, Index element, int local_face,
                       SurfaceLoad::Kind kind, const Vec3& t) {
  LoadedFace f;
  f.element = element;
  f.local_face = local_face;
  f.nodes = element_face(mesh, element, local_face);
  f.num_nodes = nodes_per_face(mesh.type);
  std::array<Vec3, 4> x;
  for (int a = 0; a < f.num_nodes; ++a) {
    x[static_cast<std::size_t>(a)] =
        mesh.nodes.row(f.nodes[static_cast<std::size_t>(a)]).transpose();
    f.centroid += x[static_cast<std::size_t>(a)] / f.num_nodes;
  }
  const bool pressure = kind == SurfaceLoad::Kind::pressure;
  Vec3 area_vector = Vec3::Zero();
  if (f.num_nodes == 3) {
    const Vec3 a = 0.5 * (x[1] - x[0]).cross(x[2] - x[0]);
    area_vector = a;
    const Vec3 share = (pressure ? Vec3(-a) : Vec3(a.norm() * t)) / 3.0;
    for (int n = 0; n < 3; ++n) f.force[static_cast<std::size_t>(n)] = share;
  } else {
    // Nodes in outward order sit at (ξ, η) = (−1,−1), (1,−1), (1,1), (−1,1).
    constexpr std::array<double, 4> xi{-1, 1, 1, -1}, eta{-1, -1, 1, 1};
    const double g = 1.0 / std::sqrt(3.0);
    for (const double gx : {-g, g})
      for (const double gy : {-g, g}) {
        Vec3 dx = Vec3::Zero(), dy = Vec3::Zero();
        std::array<double, 4> n{};
        for (std::size_t a = 0; a < 4; ++a) {
          n[a] = 0.25 * (1 + xi[a] * gx) * (1 + eta[a] * gy);
          dx += 0.25 * xi[a] * (1 + eta[a] * gy) * x[a];
          dy += 0.25 * eta[a] * (1 + xi[a] * gx) * x[a];
        }
        const Vec3 da = dx.cross(dy); // weight 1 per Gauss point
        area_vector += da;
        for (std::size_t a = 0; a < 4; ++a)
          f.force[a] += n[a] * (pressure ? Vec3(-da) : Vec3(da.norm() * t));
      }
  }
  f.area = area_vector.norm();
  f.normal = f.area > 0.0 ? Vec3(area_vector / f.area) : Vec3::Zero();
  for (int a = 0; a < f.num_nodes; ++a) f.resultant += f.force[static_cast<std::size_t>(a)];
  return f;
}

void resolve_surface_load(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                          const NodeSelector& selector, SurfaceLoad& load) {
  const std::string context = "load '" + load.name + "'";
  if (load.kind == SurfaceLoad::Kind::traction && !(load.traction.norm() > 0.0))
    throw_input(context, ": traction is zero (give `traction: [tx, ty, tz]` in Pa)");
  if (!load.traction.allFinite()) throw_input(context, ": traction must be finite");
  const std::vector<Index> nodes = select_nodes(mesh, selector, context);
  std::vector<std::uint8_t> taken(static_cast<std::size_t>(mesh.num_nodes()), 0);
  for (const Index i : nodes) taken[static_cast<std::size_t>(i)] = 1;
  load.faces.clear();
  const int nf = faces_per_element(mesh.type);
  for (Index e = 0; e < mesh.num_elements(); ++e)
    for (int lf = 0; lf < nf; ++lf) {
      if (adjacency.across(e, lf) >= 0) continue;
      const std::array<Index, 4> fn = element_face(mesh, e, lf);
      bool all = true;
      for (int a = 0; a < nodes_per_face(mesh.type); ++a)
        all = all && taken[static_cast<std::size_t>(fn[static_cast<std::size_t>(a)])];
      if (all) load.faces.push_back(loaded_face(mesh, e, lf, load.kind, load.traction));
    }
  if (load.faces.empty())
    throw_input(context, ": selects ", nodes.size(), " nodes (", selector.describe(),
                ") but no free face of the mesh (a face is loaded when all its nodes are "
                "selected and no other element shares it)");
}

} // namespace fdem
