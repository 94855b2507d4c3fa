#pragma once
// Mesh helpers for the FE tests and benchmarks on top of the shared box
// generator (shared/mesh/generators.hpp).

#include "shared/mesh/generators.hpp"

#include <array>
#include <random>

namespace fdem::test {

// Moves every node not on the box boundary by a random vector of up to
// `fraction` of the cell size per component (0.25 keeps every H8 and T4 of a
// uniform box valid).
inline void distort_interior(VolumeMesh& m, const Vec3& lo, const Vec3& hi,
                             const std::array<Index, 3>& n, double fraction, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  const Vec3 h((hi.x() - lo.x()) / double(n[0]), (hi.y() - lo.y()) / double(n[1]),
               (hi.z() - lo.z()) / double(n[2]));
  const double tol = 1e-12 * (hi - lo).norm();
  for (Index i = 0; i < m.num_nodes(); ++i) {
    const Vec3 p = m.nodes.row(i).transpose();
    const bool boundary =
        ((p - lo).array().abs() < tol).any() || ((p - hi).array().abs() < tol).any();
    if (boundary) continue;
    for (int c = 0; c < 3; ++c) m.nodes(i, c) += fraction * h[c] * d(rng);
  }
}

} // namespace fdem::test
