#pragma once
// The cooker's library entry point: fills a closed shell
// with random-radius spheres, dense and isotropic with small overlaps, and bonds
// neighbours into beams. The program (cooker/main.cpp) and the solver's on-the-
// fly remeshing both call cook(); nothing here prints or writes files.
//
// Steps: (1) cells of 2 r_max + skin labelled once inside/outside/boundary
// (cell_grid.hpp); (2) N centres seeded uniformly where a sphere fits, N from
// the target bulk volume fraction and the volume of the shell's inner parallel
// body at depth κ r̄ (CookConfig::wall_layer_factor); (3) FIRE
// relaxation of the overlap energy with a wall penalty (relaxation.hpp) until
// every overlap is ≤ tolerance · r; (4) bonds by the gap rule with ε set so the
// mean coordination of all spheres, or of the bulk ones, hits its target
// (bonding.hpp, CookConfig::coordination_scope); (5) the quality report.
//
// Same shell + same configuration ⇒ bitwise the same packing, whatever the
// number of threads.

#include "cooker/bonding.hpp"
#include "cooker/quality_report.hpp"
#include "cooker/radius_distribution.hpp"
#include "cooker/relaxation.hpp"
#include "shared/io/packing.hpp"
#include "shared/mesh/shell.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fdem {

// The bulk: spheres whose centre is at least this many mean radii below the
// wall (the quality report's bulk and the bulk coordination scope).
inline constexpr double bulk_depth_factor = 4.0;
// Coordination scope bulk: fewer bulk spheres than this cannot set ε (their
// coordinations scatter by 1.7 bonds, measured, so the mean of fewer than 100
// would be a sample of more than ±0.17 bonds). A reference box of aspect 2
// reaches it at about 700 spheres.
inline constexpr Index min_bulk_spheres = 100;

struct CookConfig {
  RadiusDistribution radii;
  std::uint64_t seed = 1;
  double volume_fraction = 0.62; // target bulk volume fraction, 0.05 to 0.64
  double coordination = 6.2;     // target mean coordination (automatic ε)
  // Over which spheres `coordination` is the mean (automatic ε only). bulk:
  // InputError if fewer than min_bulk_spheres lie in the bulk (a fixed
  // bond_gap_factor is the way to pack such small parts alike).
  CoordinationScope coordination_scope = CoordinationScope::all;
  std::optional<double> bond_gap_factor; // ε fixed by the user instead
  double overlap_tolerance = 0.01;       // largest overlap / r, 1e-4 to 0.1
  int max_sweeps = 20000;                // relaxation sweeps before giving up
  Index max_particles = 50'000'000;      // resource guard
  Index quality_samples = -1;            // Monte-Carlo points; -1: 4 N within [5e4, 4e5]; 0: none
  // κ of step (2): a dense random packing against a wall fills the shell as if
  // it were offset inward by κ r̄ and filled at bulk density (measured,
  // bench/cooker).
  double wall_layer_factor = 0.42;
  // Spheres to pack against (cooker::Surroundings, relaxation.hpp): fixed ones, and the
  // shell triangles they lie behind, one flag per triangle of the shell (or none). Used by
  // the solver's extend events, so the new part interlocks with the old DEs at the junction
  // as the inside of a packing does. The volume behind open triangles takes no wall layer.
  cooker::Surroundings around;
  // Movable spheres the packing starts from: the part of a neighbour's packing that lies
  // in the shell, so that the two meet as inside one packing (the solver's on-demand
  // template). They count towards the number of spheres, come first in the seeding, and
  // seeds go only where they leave room (none closer than 0.9 (r_i + r_j) to one).
  MatX3d start_position;        // (S, 3)
  Eigen::VectorXd start_radius; // (S)
  int threads = 0; // > 0: exactly that many; ≤ 0: automatic, 1 for small loops and up to the
                   // cores idle at the start for large ones. Never changes the result.
  // Called now and then with a phase name ("grid", "seeding", "relaxation",
  // "bonding", "quality") and the fraction of it done, in [0, 1].
  std::function<void(std::string_view, double)> progress;
};

struct CookTimings {
  double grid = 0, seeding = 0, relaxation = 0, bonding = 0, quality = 0, total = 0; // s
};

struct CookResult {
  Packing packing;
  QualityReport quality;
  std::vector<std::string> warnings; // e.g. an inside-out shell turned outward
  CookTimings seconds;
  cooker::RelaxStats relaxation;
};

// Throws InputError for a configuration out of range, a shell that is not a
// closed, consistently oriented surface with volume, a part too small or too
// thin for the requested spheres (or, with coordination scope bulk and an
// automatic ε, with fewer than min_bulk_spheres in its bulk; the message gives
// the count), or a request whose size would be absurd
// (the message gives the estimate); RuntimeError if the relaxation does not
// reach the overlap tolerance within max_sweeps.
CookResult cook(const Shell& shell, const CookConfig& config);

// Every option that changes the packing, as "key: value" lines (stored in the
// packing file as its configuration).
std::string config_text(const CookConfig& config);

// Checks ranges without cooking (InputError naming the option).
void validate(const CookConfig& config);

} // namespace fdem
