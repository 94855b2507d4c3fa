#pragma once
// FE → DE field transfer at a substitution (paper sec. 5.1, eq. 26–27).
//
// Each new DE sits at its reference position X_d (the packing is made in the mesh's
// reference frame). It takes the fields of the element that contains X_d:
//   u_d = Σ_a N_a(ξ_d) u_a                      eq. 26
//   v_d = Σ_a N_a(ξ_d) v_a^n                    the FE full-step velocity: our DEM stores
//                                               full-step velocities between steps (eq. 27
//                                               builds the half-step one from U^n − U^{n−1})
//   θ_d = ½ ∇×u = axial(∇u)(ξ_d),  q_d = exp(θ_d)
//   ω_d = ½ ∇×v = axial(∇v)(ξ_d)
// The infinitesimal rotation keeps the ½ that the paper's eq. 31 and 35–37 drop (there a
// rigid rotation would come out doubled). ∇u = Σ_a u_a ⊗ (J⁻ᵀ ∂N_a/∂ξ) at ξ_d.
//
// Point location and the interpolation of nodal fields: solver/fem/element_locator.hpp.
#include "shared/geometry/types.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "solver/coupling/coupling_interface.hpp"
#include "solver/fem/element_locator.hpp"
#include "solver/fem/fem_model.hpp"

#include <span>
#include <vector>

namespace fdem {

struct TransferredFields {
  MatX3d displacement;           // (N, 3) u, eq. 26
  MatX3d velocity;               // (N, 3) v^n
  std::vector<Quat> orientation; // exp(θ), θ = ½ ∇×u
  MatX3d angular_velocity;       // (N, 3) ω = ½ ∇×v
  std::vector<Index> element;    // containing (or nearest) element per point
  Index outside = 0;             // points outside every candidate element
  double max_outside_distance = 0.0;
};

// Fields at `points` (N, 3, reference positions) from the state's u and v, using only
// `elements` (the replaced set). InputError for wrong field sizes, an element id out of
// range, or points with no candidate element.
TransferredFields transfer_from_fe(const FemModel& model, const FemState& state,
                                   std::span<const Index> elements, const MatX3d& points);

} // namespace fdem
