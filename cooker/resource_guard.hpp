#pragma once
// The cooker's resource guard: a request that would not fit in memory
// (a huge shell with a tiny radius) is refused before anything that scales with
// the answer is allocated, with the estimate in the message.
//
// From the shell and the configuration alone (no grid, no Embree scene):
//   spheres  N ≈ φ |V| / E[4/3 π r³]   (an upper bound: the cooker fills the
//            inner parallel body, a little less than |V|)
//   cells    Π_k (⌈L_k / h⌉ + 2), h = 2 r_max + skin, over the shell's box
//   bytes    N · bytes_per_sphere + cells · bytes_per_cell + T · bytes_per_triangle
// with bytes_per_sphere from the neighbour counts the method implies (see
// resource_guard.cpp), so it grows with the radius spread.

#include "cooker/cook.hpp"

namespace fdem::cooker {

struct CookEstimate {
  double shell_volume = 0.0;      // |V|, m^3
  double spheres = 0.0;           // N
  double grid_cells = 0.0;        // background grid cells
  double bytes_per_sphere = 0.0;  // peak over the run, per sphere
  double bytes = 0.0;             // peak total
  double verlet_neighbours = 0.0; // per sphere, of the relaxation lists
  double bond_candidates = 0.0;   // pairs per sphere the bonding step examines
};

// The part of the estimate that scales with the sphere count, from the configuration
// alone: what any packing by cook() costs per sphere at its peak (the solver's run
// estimate, solver/run/memory_estimate.hpp, counts its packings with it).
struct SphereCost {
  double bytes = 0.0;             // peak over the run, per sphere
  double verlet_neighbours = 0.0; // per sphere, of the relaxation lists
  double bond_candidates = 0.0;   // pairs per sphere the bonding step examines
};
SphereCost sphere_cost(const CookConfig& config);

// Needs validate(config) to have passed. Non-finite coordinates give NaN
// figures (the shell check that follows rejects them).
CookEstimate estimate_cook(const Shell& shell, const CookConfig& config);

// Throws InputError, the estimate in the message, when N exceeds
// config.max_particles, the grid exceeds the cooker's cell limit, or the bytes
// exceed the memory budget (shared/util/memory_budget.hpp: MemAvailable, or
// FDEM_MEMORY_LIMIT).
void check_cook_resources(const Shell& shell, const CookConfig& config);

} // namespace fdem::cooker
