#pragma once
// The cooker's quality report: what makes a packing fit for the
// cohesive-beam model, measured on the packing itself. Printed by the program
// and stored as attributes of the packing file (PackingMeta::quality).
//
// Volume fractions are measured by Monte-Carlo points drawn uniformly in the
// shell (seeded, so reproducible): the fraction of points covered by a sphere,
// binned by the points' depth below the wall. "Bulk" is depth ≥ bulk_depth.

#include "cooker/cell_grid.hpp"
#include "cooker/radius_distribution.hpp"

#include <map>
#include <string>
#include <vector>

namespace fdem {

struct QualityReport {
  Index particles = 0, bonds = 0;
  double shell_volume = 0.0;
  double volume_fraction_overall = 0.0;    // Σ 4/3 π r³ / shell volume
  double volume_fraction_bulk = 0.0;       // Monte-Carlo, depth ≥ bulk_depth
  double volume_fraction_bulk_error = 0.0; // its standard error
  double bulk_depth = 0.0;                 // m
  Index samples = 0;                       // Monte-Carlo points inside the shell
  Index bulk_samples = 0;                  // of which in the bulk (0: no bulk at this size)
  // Density profile: bin k covers depths [k, k+1) · profile_bin_width.
  double profile_bin_width = 0.0;
  std::vector<double> profile_phi;
  // Coordination (bonds per sphere); rattlers are spheres without a bond.
  double coordination_mean = 0.0;        // over all spheres: 2M/N
  double coordination_mean_bonded = 0.0; // over spheres with ≥ 1 bond
  Index rattlers = 0;
  std::vector<Index> coordination_histogram; // [z] = spheres with z bonds
  Index bulk_particles = 0;                  // centres at depth ≥ bulk_depth
  double coordination_mean_bulk = 0.0;       // over those (0 if there are none)
  double gap_factor = 0.0;                   // the bond rule's ε
  // How ε was set: "all" or "bulk" (automatic, the coordination scope), or
  // "fixed". Attribute coordination_scope_bulk: 1 for "bulk", else 0.
  std::string coordination_scope = "all";
  // Fabric tensor F = ⟨n ⊗ n⟩ over bond directions; ‖F − I/3‖ (Frobenius).
  double fabric_deviator = 0.0;
  double fabric_deviator_bulk = 0.0; // bonds with both spheres in the bulk
  // Overlaps relative to min(r_i, r_j) (pairs) or r_i (wall).
  double overlap_max = 0.0, overlap_mean = 0.0;
  double wall_overlap_max = 0.0;
  // Radii against the requested law: 10 equal bins over its support.
  std::vector<double> radius_bin_edges;
  std::vector<Index> radius_histogram;
  std::vector<double> radius_expected;
  double radius_ks = 0.0; // Kolmogorov–Smirnov distance to the law's CDF
  Index on_boundary = 0;
  Index outside = 0;         // centres outside the shell (ray vote); must be 0
  Index wall_violations = 0; // centre-to-wall distance < r (1 − tolerance)
  // Set by cook(): relaxation sweeps and radius redraws in too-thin places.
  Index sweeps = 0;
  Index radius_redraws = 0;

  // Flat (name → value) for the packing file's attributes; coordination_mean
  // is left out as the file stores it under its reserved name.
  std::map<std::string, double> attributes() const;
  // Human-readable, several lines.
  std::string to_text() const;
};

namespace cooker {

struct QualityInput {
  const MatX3d* position = nullptr;
  const Eigen::VectorXd* radius = nullptr;
  const MatX2i* pairs = nullptr;
  const std::vector<double>* depth = nullptr; // per sphere, +∞ beyond the bulk depth
  const std::vector<std::uint8_t>* outside = nullptr;
  const std::vector<std::uint8_t>* on_boundary = nullptr;
  const RadiusDistribution* radii = nullptr;
  double gap_factor = 0.0;
  std::string coordination_scope = "all";
  double overlap_tolerance = 0.01;
  double bulk_depth = 0.0;
  Index samples = 0;
  std::uint64_t seed = 0;
  int threads = 0;
};

QualityReport measure_quality(const QualityInput& in, const ShellQuery& query,
                              const CellGrid& grid);

} // namespace cooker
} // namespace fdem
