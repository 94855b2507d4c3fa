#pragma once
// Overlap-energy relaxation of a sphere packing inside a shell.
//
// Energy: U = ½ Σ_pairs δ_ij² + ½ Σ_(sphere, wall contact) δ_iw², with
// δ_ij = r_i + r_j − |x_i − x_j| and δ_iw = r_i − s_iw, s_iw the signed
// distance (positive inside) from x_i to a local minimum of the distance to the
// shell (a face, edge or vertex contact, each counted once; see
// ShellGeometry::feature_multiplicity). Minimised by FIRE (Bitzek et al., PRL
// 97, 170201, 2006; the variant of Guénolé et al., Comput. Mater. Sci. 175,
// 109584, 2020, with unit masses) on full Verlet lists, until every pair
// overlap is ≤ tol · min(r_i, r_j) and every wall overlap ≤ tol · r_i.
//
// Determinism: each sphere sums its own forces in a fixed neighbour order and
// the global sums FIRE needs are formed per fixed block of spheres, then added
// in block order: the result is bitwise the same for any thread count.

#include "cooker/cell_grid.hpp"
#include "cooker/shell_geometry.hpp"

#include <cstdint>
#include <functional>
#include <vector>

namespace fdem::cooker {

// What a packing is made against besides the shell's walls: spheres that stay where they
// are (the DEs of a region being extended, behind some of the shell's faces), and the shell
// triangles they lie behind. An open triangle holds a moving sphere's centre inside (by
// open_clearance · r) but not its surface, so the spheres nest into the fixed ones as inside
// a packing instead of lining up on a wall. Fixed spheres have no wall contacts, and
// overlaps among them are not the packing's.
struct Surroundings {
  MatX3d fixed_position;                   // (F, 3)
  Eigen::VectorXd fixed_radius;            // (F)
  std::vector<std::uint8_t> open_triangle; // per shell triangle, or empty: none open
  static constexpr double open_clearance = 0.05;

  bool open(Index t) const {
    return !open_triangle.empty() && open_triangle[static_cast<std::size_t>(t)] != 0;
  }
};

struct RelaxSettings {
  double overlap_tolerance = 0.01; // relative to the (smaller) radius
  int max_sweeps = 20000;
  double skin = 0.0;     // Verlet skin, m; lists are rebuilt after a move of skin/2
  double max_step = 0.0; // largest move of one sphere in one sweep, m
  int threads = 0;       // ≤ 0: OpenMP default
  // Called every few sweeps with (sweep, largest relative overlap so far).
  std::function<void(int, double)> progress;
};

struct RelaxStats {
  int sweeps = 0;
  int rebuilds = 0;
  double max_overlap = 0.0;      // pairs, relative to min(r_i, r_j)
  double max_wall_overlap = 0.0; // relative to r_i; negative gaps are not overlaps
  bool converged = false;
  double seconds_lists = 0.0; // wall-clock time spent rebuilding lists
};

// position: (N,3), moved in place; radius: (N). The grid must have h ≥
// 2 r_max + skin and band ≥ r_max + skin (so its near-triangle lists hold every
// triangle a sphere can touch before the next list rebuild).
// Fixed spheres may lie outside the grid (their cells are clamped onto its edge).
RelaxStats relax_packing(MatX3d& position, const Eigen::VectorXd& radius, const CellGrid& grid,
                         const ShellGeometry& geometry, const RelaxSettings& settings,
                         const Surroundings& around = {});

// Largest relative overlaps of a packing, by the same rules (for reports and
// tests): pairs within the grid's neighbourhood and wall contacts from the
// grid's near-triangle lists.
struct OverlapStats {
  double max_pair = 0.0, mean_pair = 0.0; // over overlapping pairs
  Index overlapping_pairs = 0;
  double max_wall = 0.0;
};
// per_sphere (optional, resized to N): the largest relative overlap each sphere takes part
// in (a pair counts for both spheres).
OverlapStats measure_overlaps(const MatX3d& position, const Eigen::VectorXd& radius,
                              const CellGrid& grid, const ShellGeometry& geometry,
                              std::vector<double>* per_sphere = nullptr,
                              const Surroundings& around = {});

} // namespace fdem::cooker
