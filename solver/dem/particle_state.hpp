#pragma once
// Structure-of-arrays state of N discrete elements (spheres). One array per field, rows are
// particles; vectors are world-frame (N,3) row-major matrices (shared/geometry/types.hpp).
//
// Spheres have the isotropic inertia tensor I·1 with I = 2/5 m r², so Euler's equations
// reduce to I dω/dt = T (the gyroscopic term ω × Iω vanishes) and an orientation advances by
// the exact exponential q ← exp(Δt ω)·q for a constant angular velocity over the step.

#include "shared/geometry/types.hpp"

#include <Eigen/Core>

#include <vector>

namespace fdem {

struct ParticleState {
  MatX3d position;               // x (m), current centres
  MatX3d reference;              // x0 (m), centres at bonding; displacement u = x − x0
  std::vector<Quat> orientation; // q, body → world, unit
  MatX3d velocity;               // v (m/s)
  MatX3d angular_velocity;       // ω (rad/s), world frame
  MatX3d force;                  // beams + contacts + loads at the current time (N)
  MatX3d torque;                 // (N m)
  Eigen::VectorXd radius;        // r (m)
  Eigen::VectorXd mass;          // m = ρ 4/3 π r³ (kg)
  Eigen::VectorXd inertia;       // I = 2/5 m r² (kg m²)

  Index size() const { return position.rows(); }
};

} // namespace fdem
