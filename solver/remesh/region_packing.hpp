#pragma once
// Filling a set of finite elements with discrete elements (sec. 3): the
// boundary of the element set is extracted as a closed shell (shared/mesh/boundary_shell),
// the cooker packs it in the reference configuration, and the DEs get the density that
// gives them the mass of the FE volume they replace (the paper's "automatic" density).
// Used for the DE regions a case declares at the start and for every substitution.
#include "cooker/cook.hpp"
#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/volume_mesh.hpp"

#include <functional>
#include <span>
#include <string>
#include <vector>

namespace fdem {

struct PackedRegion {
  std::vector<Index> elements; // ascending
  BoundaryShell boundary;
  Packing packing;
  double volume = 0.0;  // Σ element volumes (reference)
  double density = 0.0; // DE density: ρ_FE · volume / Σ 4/3 π r³
  CookResult report;    // quality and timings of the cooker (its packing moved out)
};

// InputError (naming `what` and a node id) if the elements' boundary is not a 2-manifold
// (elements touching only along an edge or at a corner): grow or split the set first.
// Errors of the cooker (a region too thin for the particle size, ...) pass through.
// open_across (optional): the boundary faces towards an element it holds are open to
// cook.around's fixed spheres (an extend event's junction with the region it extends).
// The spheres `ids` of (position, radius) as the fixed spheres of a packing.
cooker::Surroundings fixed_spheres(const MatX3d& position, const Eigen::VectorXd& radius,
                                   std::span<const Index> ids);

PackedRegion pack_region(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                         std::span<const Index> elements, const CookConfig& cook, double fe_density,
                         const std::string& what,
                         const std::function<bool(Index)>& open_across = {});

} // namespace fdem
