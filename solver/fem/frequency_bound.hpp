#pragma once
// The critical-step bound of fem_model.hpp (internal to fdem_fem).
//
// Element eigenvalue inequality: for ANY split of each nodal mass among the
// elements around the node, M = Σ_e M̂_e with M̂_e diagonal and positive,
//   uᵀKu = Σ_e u_eᵀK_e u_e ≤ max_e λ_max(K_e, M̂_e) · uᵀMu,
// so ω_max ≤ max_e ω_e(M̂_e). The plain row-sum shares are one split; giving
// more of a node's mass to its stiffer elements (weights share_ea · ω_e²,
// one round) tightens the bound on distorted meshes by 1.1–2.2× at the cost
// of a second eigen solve per element.

#include "solver/fem/fem_model.hpp"

namespace fdem::detail {

// Recomputes state.element_frequency (and the split behind it) for every
// active element.
void compute_frequency_bound(const FemModel& model, FemState& state);

// After a deactivation: re-splits the masses of `nodes` among their remaining
// elements and recomputes the frequencies of the elements touching them.
void update_frequency_bound(const FemModel& model, FemState& state,
                            const std::vector<Index>& nodes);

} // namespace fdem::detail
