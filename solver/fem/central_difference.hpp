#pragma once
// Explicit central-difference integration of the FE part with variable step
// (sec. 2.1, eq. 1–7):
//   predict     v^{n+½} = v^n + (Δt^n/2) a^n              (eq. 3)
//               u^{n+1} = u^n + Δt^n v^{n+½}              (eq. 4–5)
//   accelerate  a^{n+1} = M⁻¹ (f_ext − f_int)^{n+1}       (eq. 6, f_int by eq. 9)
//   correct     v^{n+1} = v^{n+½} + (Δt^n/2) a^{n+1}      (eq. 7)
// step() runs the three; the coupling (sec. 4) will act between accelerate and
// correct (or inside accelerate: compute_external_force, then add its forces
// to f_ext, then compute_internal_force and compute_acceleration; forces in
// f_ext count as external work). Constrained dofs take their half-step
// velocity from the boundary condition (boundary_conditions.hpp) instead of
// eq. 3.
//
// Reactions and energies at t^n need v^{n+½}, so predict() computes them for
// t^n: after step() has brought the state to t^{n+1}, state.energy and
// state.reaction describe t^n (state.energy.time says which).
//   reaction on a constrained dof  R^n = m (v^{n+½} − v^{n−½}) / Δt̄ − f_ext^n + f_int^n,
//                                  Δt̄ = (Δt^{n−1} + Δt^n)/2
//   kinetic energy                 K^n = ½ Σ m v^{n−½}·v^{n+½}
//   strain energy                  S^n = ½ u^n·f_int^n
//   external work                  W^n = W^{n−1} + ½ (u^n − u^{n−1})·(F^{n−1} + F^n),
//                                  F = f_ext + R
// With these definitions K + S − W is an exact invariant of the scheme for a
// constant step (the discrete energy identity of the leapfrog scheme), so the
// balance holds to round-off rather than to O(Δt²); with a varying step it
// holds to O(ΔΔt). At the first step v^{−½} = v^0 − (Δt^0/2) a^0 on free dofs
// and v^0 on constrained ones.
//
// All loops are OpenMP-parallel and give bitwise the same result for any
// number of threads: element forces go to a per-element buffer and are
// gathered per node in a fixed order; sums use detail::deterministic_sum.

#include "solver/fem/fem_model.hpp"

namespace fdem {

void predict(const FemModel& model, FemState& state, double dt);
void accelerate(const FemModel& model, FemState& state);
void correct(const FemModel& model, FemState& state);
void step(const FemModel& model, FemState& state, double dt);

// The pieces, for the coupling and for tests.
void compute_internal_force(const FemModel& model, FemState& state); // f_int from u
void compute_external_force(const FemModel& model, FemState& state); // f_ext at state.time
void compute_acceleration(const FemModel& model, FemState& state);   // a on free dofs

} // namespace fdem
