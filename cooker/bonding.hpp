#pragma once
// The bond rule (issue 3): spheres i < j are bonded when their gap is at most
// ε (r_i + r_j), i.e. |x_i − x_j| ≤ (1 + ε)(r_i + r_j). With ε automatic, it is
// the smallest value that bonds round(C·N/2) pairs, so that the mean
// coordination 2M/N hits the target C (6.2 by default, the cohesive-beam
// model's isotropy requirement).

#include "shared/geometry/types.hpp"

#include <optional>

namespace fdem {

struct Bonding {
  MatX2i pairs;            // (M, 2), i < j, sorted by (i, j)
  double gap_factor = 0.0; // the ε used
};

// The widest automatic ε: beams across wider gaps would not be the short
// cohesive links the beam model assumes.
inline constexpr double max_auto_gap_factor = 0.4;

// Throws InputError if a fixed ε is negative or ≥ 1, or if the target needs
// ε > max_auto_gap_factor (a part too thin for the radius, a loose packing).
Bonding bond_neighbours(const MatX3d& position, const Eigen::VectorXd& radius,
                        double coordination_target, std::optional<double> gap_factor,
                        int threads = 0);

} // namespace fdem
