#pragma once
// Removing FE elements that are about to be replaced by discrete elements
// (sec. 3). Called between steps. Each removed element takes its lumped mass
// shares with it, with the momentum those shares carry at the half-step
// velocity (the velocity the FE → DE transfer interpolates, field_transfer.hpp), so
//   mass_before     = mass_after     + removed.mass
//   momentum_before = momentum_after + removed.momentum   (Σ m v^{n−½})
// hold to round-off and the DE side can receive exactly what left. Its forces
// leave the assembly; nodes no element touches any more drop out (zero mass,
// zero velocity, excluded from every sum and from the constraints). The
// remaining mesh then evolves exactly (bitwise) as a mesh that never had the
// removed elements.
//
// Energy: the removal changes the CD energy of the next report (kinetic energy
// ½ m v^{n−½}·v^{n+½} with the new masses and accelerations, strain energy, and
// the reactions' work). `energy` is that change, computed assuming the next
// step has the previous step's length, and is added to state.energy.removed so
// that the balance of central_difference.hpp stays exact across removals
// (O(ΔΔt) if the next step differs).

#include "solver/fem/fem_model.hpp"

#include <span>

namespace fdem {

struct RemovedShare {
  Index elements = 0;              // newly deactivated (already inactive ones are skipped)
  double mass = 0.0;               // Σ lumped shares = ρ Σ V_e
  Vec3 momentum = Vec3::Zero();    // Σ m_ea v_a^{n−½}
  double strain_energy = 0.0;      // Σ ½ u_eᵀ K_e u_e of the removed elements
  double energy = 0.0;             // what the FE energy balance books as removed (above)
  std::vector<Index> orphan_nodes; // nodes that dropped out, ascending
};

// Throws InputError for an element id out of range.
RemovedShare deactivate_elements(const FemModel& model, FemState& state,
                                 std::span<const Index> elements);

} // namespace fdem
