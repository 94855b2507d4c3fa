#include "solver/remesh/region_packing.hpp"

#include "shared/util/error.hpp"
#include "solver/dem/dem_model.hpp"

#include <algorithm>

namespace fdem {

cooker::Surroundings fixed_spheres(const MatX3d& position, const Eigen::VectorXd& radius,
                                   std::span<const Index> ids) {
  cooker::Surroundings out;
  out.fixed_position.resize(static_cast<Index>(ids.size()), 3);
  out.fixed_radius.resize(static_cast<Index>(ids.size()));
  for (std::size_t k = 0; k < ids.size(); ++k) {
    out.fixed_position.row(static_cast<Index>(k)) = position.row(ids[k]);
    out.fixed_radius[static_cast<Index>(k)] = radius[ids[k]];
  }
  return out;
}

PackedRegion pack_region(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                         std::span<const Index> elements, const CookConfig& cook_config,
                         double fe_density, const std::string& what,
                         const std::function<bool(Index)>& open_across) {
  if (elements.empty()) throw_input(what, ": no element to fill");
  if (!(fe_density > 0.0)) throw_input(what, ": FE density ", fe_density, " (allowed > 0)");
  PackedRegion out;
  out.elements.assign(elements.begin(), elements.end());
  std::sort(out.elements.begin(), out.elements.end());
  out.boundary = extract_boundary_shell(mesh, adjacency, out.elements);
  if (!out.boundary.manifold())
    throw_input(what, ": the ", out.elements.size(),
                " elements touch only along an edge or at a corner near node ",
                out.boundary.nonmanifold_nodes.front(),
                ", so their boundary is not a closed 2-manifold (allowed: face-connected parts)");
  for (const Index e : out.elements) out.volume += element_volume(mesh, e);
  if (open_across) {
    CookConfig c = cook_config;
    const Index nt = out.boundary.shell.triangles.rows();
    c.around.open_triangle.assign(static_cast<std::size_t>(nt), 0);
    for (Index t = 0; t < nt; ++t) {
      const SubsetFace& f = out.boundary.face_of(t);
      if (f.outside_element >= 0 && open_across(f.outside_element))
        c.around.open_triangle[static_cast<std::size_t>(t)] = 1;
    }
    out.report = cook(out.boundary.shell, c);
  } else {
    out.report = cook(out.boundary.shell, cook_config);
  }
  out.packing = std::move(out.report.packing);
  out.report.packing = Packing{};
  out.density = automatic_density(fe_density * out.volume, out.packing.radius);
  return out;
}

} // namespace fdem
