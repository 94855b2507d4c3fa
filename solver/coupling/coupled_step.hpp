#pragma once
// One central-difference step of the coupled FE + DE system (sec. 2.1 with sec. 4): both
// parts kick and drift with their own forces, the coupling forces at t^{n+1} are solved
// from the predicted half-step velocities (lagrange_coupling.hpp), both parts receive
// them, then both finish the step:
//
//   FE predict (v^{n+½}, u^{n+1})      DE begin_step (v^{n+½}, x^{n+1}, forces at t^{n+1})
//   FE f_ext, f_int at t^{n+1}
//   Λ^{n+1} from W with h = (Δt^n + Δt^{n+1})/2 (eq. 23); f_c = Cᵀ Λ (eq. 17) to both
//   FE accelerations and correct      DE end_step
//
// Energy: each part keeps its own budget; the coupling forces count as external work of
// each part (FE: in FemEnergy::external_work, DE: DemEnergies::work_coupling), and the
// work they do on the FE side is also tracked here so the two sides can be compared: for
// a constant interface their sum stays at round-off level, because the next half-step
// velocities satisfy C v = 0.
#include "solver/coupling/lagrange_coupling.hpp"

namespace fdem {

struct CouplingWork {
  double fe = 0.0; // work of the coupling forces on the FE part (trapezoidal in time)
  double total(const DemModel& de) const { return fe + de.energies().work_coupling; }
};

// Coupling forces at the current time, before the first step or after the interface
// changed, so that the first half-step velocities satisfy the constraint (h = Δt⁰/2 from
// v⁰). Recomputes the FE accelerations with them.
void start_coupled(const FemModel& fe, FemState& fs, DemModel& de, LagrangeCoupling& coupling,
                   double dt_first, CouplingWork& work);

// One step Δt^n = dt; dt_next is the step that will follow (eq. 23).
void coupled_step(const FemModel& fe, FemState& fs, DemModel& de, LagrangeCoupling& coupling,
                  double dt, double dt_next, CouplingWork& work);

} // namespace fdem
