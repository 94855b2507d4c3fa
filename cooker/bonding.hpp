#pragma once
// The bond rule: spheres i < j are bonded when their gap is at most
// ε (r_i + r_j), i.e. |x_i − x_j| ≤ (1 + ε)(r_i + r_j). With ε automatic, it is
// the smallest value that makes the mean coordination of the counted spheres
// hit the target C (6.2 by default, the cohesive-beam model's isotropy
// requirement): all spheres (2M/N = C, M = round(C·N/2)), or only those of the
// bulk, away from the wall (CoordinationScope). Either way ε then bonds every
// pair, wall spheres included.

#include "shared/geometry/types.hpp"

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace fdem {

// Whose mean coordination the automatic ε sets. `all`: the wall layer, less
// coordinated, pulls the mean down, so the bulk coordination that comes with a
// given mean depends on the part's wall fraction, i.e. on its size and shape.
// `bulk`: the spheres at depth ≥ the quality report's bulk depth, so that the
// bulk has the target coordination in every part (docs/calibration.md, size
// study, measures what that does to the elastic response).
enum class CoordinationScope { all, bulk };

const char* to_string(CoordinationScope scope);
// Throws InputError naming the allowed values.
CoordinationScope coordination_scope_from_string(std::string_view name);

struct Bonding {
  MatX2i pairs;            // (M, 2), i < j, sorted by (i, j)
  double gap_factor = 0.0; // the ε used
  Index counted = 0;       // spheres whose mean coordination ε was set by (automatic ε)
};

// The widest automatic ε: beams across wider gaps would not be the short
// cohesive links the beam model assumes.
inline constexpr double max_auto_gap_factor = 0.4;

// `counted` (size N, 1 = counted) restricts the automatic target to some
// spheres: ε is the smallest gap at which the bond ends on counted spheres
// reach round(C · N_counted); null counts all (exactly the rule 2M/N = C).
// Throws InputError if a fixed ε is negative or ≥ 1, or if the target needs
// ε > max_auto_gap_factor (a part too thin for the radius, a loose packing).
Bonding bond_neighbours(const MatX3d& position, const Eigen::VectorXd& radius,
                        double coordination_target, std::optional<double> gap_factor,
                        int threads = 0, const std::vector<std::uint8_t>* counted = nullptr);

} // namespace fdem
