#pragma once
// Helpers shared by the FE tests.

#include "solver/fem/central_difference.hpp"

#include <cmath>
#include <random>

namespace fdem::test {

// Highest natural frequency of the assembled, unconstrained active mesh, by
// power iteration on M⁻¹K; `mode` receives the converged vector. A lower
// estimate of ω_max that converges from below.
inline double power_iteration_omega(const FemModel& model, const FemState& like, int iterations,
                                    MatX3d* mode = nullptr) {
  FemState s = like;
  std::mt19937 rng(12345);
  std::normal_distribution<double> d;
  for (Index i = 0; i < s.u.rows(); ++i)
    for (int c = 0; c < 3; ++c)
      s.u(i, c) = s.node_active[static_cast<std::size_t>(i)] ? d(rng) : 0.0;
  double lambda = 0.0;
  for (int it = 0; it < iterations; ++it) {
    s.u /= s.u.norm();
    compute_internal_force(model, s);
    double num = 0.0, den = 0.0;
    for (Index i = 0; i < s.u.rows(); ++i) {
      if (!s.node_active[static_cast<std::size_t>(i)]) continue;
      num += s.u.row(i).dot(s.f_int.row(i));
      den += s.mass[i] * s.u.row(i).squaredNorm();
    }
    lambda = num / den;
    for (Index i = 0; i < s.u.rows(); ++i)
      s.u.row(i) = s.node_active[static_cast<std::size_t>(i)]
                       ? Eigen::RowVector3d(s.f_int.row(i) / s.mass[i])
                       : Eigen::RowVector3d::Zero();
  }
  if (mode) *mode = s.u / s.u.norm();
  return std::sqrt(lambda);
}

inline double relative_residual(const FemEnergy& e) {
  const double scale =
      std::max({std::abs(e.initial) + std::abs(e.external_work) + std::abs(e.removed),
                std::abs(e.kinetic) + std::abs(e.strain), 1e-300});
  return std::abs(e.balance_residual()) / scale;
}

} // namespace fdem::test
