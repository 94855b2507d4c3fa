#pragma once
// What an essential boundary condition prescribes on one dof (internal to
// fdem_fem; the rules are stated in boundary_conditions.hpp).

#include "solver/fem/boundary_conditions.hpp"

namespace fdem::detail {

// v^{n+½} over [t, t + dt] for a dof currently at displacement u.
inline double constrained_half_step_velocity(const BoundaryCondition& bc, double t, double dt,
                                             double u) {
  switch (bc.kind) {
  case BoundaryCondition::Kind::displacement:
    return (bc.function.value(t + dt) - u) / dt;
  case BoundaryCondition::Kind::velocity:
    return bc.function.value(t + 0.5 * dt);
  default:
    return 0.0;
  }
}

// v at time t (output and the start of a run).
inline double constrained_velocity(const BoundaryCondition& bc, double t) {
  switch (bc.kind) {
  case BoundaryCondition::Kind::displacement:
    return bc.function.derivative(t);
  case BoundaryCondition::Kind::velocity:
    return bc.function.value(t);
  default:
    return 0.0;
  }
}

inline bool imposes_motion(const BoundaryCondition& bc) {
  return bc.kind == BoundaryCondition::Kind::displacement ||
         bc.kind == BoundaryCondition::Kind::velocity;
}

} // namespace fdem::detail
