#include "cooker/resource_guard.hpp"

#include "cooker/bonding.hpp"
#include "shared/util/error.hpp"
#include "shared/util/memory_budget.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

namespace fdem::cooker {

namespace {

// Must match cook.cpp: the Verlet skin and the cell-grid limit.
constexpr double skin_factor = 0.5;
constexpr double max_cells = 2e8;

// The peak is the larger of two phases (the relaxation's state is freed before
// bonding starts), in bytes per sphere:
// - relaxation: cook's position, radius and redraw count (40 B); the state
//   (x and r, v, f, reference x, ids, cells, list offsets and counts, the
//   permutation scratch: 200 B); each Verlet neighbour an int in the list and
//   one in the per-chunk list it is built from (8 B).
constexpr double relax_fixed_bytes = 240.0;
constexpr double bytes_per_verlet_neighbour = 8.0;
// - bonding: cook's arrays with depth and flags (60 B) and the bonding cell
//   list (16 B); each candidate pair (gap, i, j: 24 B) held per chunk and once
//   gathered (48 B); each bond an (i, j) row (16 B).
constexpr double bond_fixed_bytes = 76.0;
constexpr double bytes_per_bond_candidate = 48.0;
constexpr double bytes_per_bond = 16.0;
// The bonding's first search reaches gaps of 0.1 (r_i + r_j), enough for a
// dense packing (bonding.cpp); a fixed ε reaches ε.
constexpr double first_bond_gap = 0.1;
// Allocator rounding, vector growth and fragmentation over the arrays above.
// With it the estimate is 521 B per sphere for uniform ±25 % radii at φ = 0.62
// (bonding is the peak); measured peak RSS less that of an empty run (20 MB),
// per sphere cooked, one thread, /usr/bin/time -v, 0.1 m cube: 438 B at
// r̄ = 1 mm (135,855 spheres), 416 B at r̄ = 0.7 mm (399,006 spheres).
constexpr double overhead = 1.25;
// Label, CSR offsets and the sort/fill offsets of the relaxation and overlap
// passes.
constexpr double bytes_per_cell = 40.0;
// Embree's scene and the shell geometry's per-face and per-edge data.
constexpr double bytes_per_triangle = 400.0;

// Estimates are rough: 4 significant digits.
std::string g(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

} // namespace

CookEstimate estimate_cook(const Shell& shell, const CookConfig& config) {
  CookEstimate e;
  const MatX3d& x = shell.vertices;
  const MatX3i& t = shell.triangles;
  const Index nv = x.rows();
  // Divergence theorem about the first vertex; ids out of range are left to
  // the shell check (they only make this figure meaningless).
  double six_volume = 0.0;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (Index v = 0; v < nv; ++v) {
    lo = lo.cwiseMin(x.row(v).transpose());
    hi = hi.cwiseMax(x.row(v).transpose());
  }
  if (nv > 0)
    for (Index f = 0; f < t.rows(); ++f) {
      const Index a = t(f, 0), b = t(f, 1), c = t(f, 2);
      if (std::min({a, b, c}) < 0 || std::max({a, b, c}) >= nv) continue;
      const Vec3 o = x.row(0).transpose();
      six_volume += (x.row(a).transpose() - o)
                        .dot((x.row(b).transpose() - o).cross(x.row(c).transpose() - o));
    }
  e.shell_volume = std::abs(six_volume) / 6.0;

  const RadiusDistribution& law = config.radii;
  const double r_mean = law.mean_radius(), r_max = law.r_max();
  e.spheres = config.volume_fraction * e.shell_volume / law.mean_volume();

  const double h = 2.0 * r_max + skin_factor * r_mean;
  e.grid_cells = 1.0;
  for (int k = 0; k < 3; ++k) e.grid_cells *= std::ceil(std::max(hi[k] - lo[k], 0.0) / h) + 2.0;
  if (nv == 0) e.grid_cells = 0.0;

  const SphereCost cost = sphere_cost(config);
  e.verlet_neighbours = cost.verlet_neighbours;
  e.bond_candidates = cost.bond_candidates;
  e.bytes_per_sphere = cost.bytes;
  e.bytes = e.spheres * e.bytes_per_sphere + e.grid_cells * bytes_per_cell +
            double(t.rows()) * bytes_per_triangle;
  return e;
}

SphereCost sphere_cost(const CookConfig& config) {
  SphereCost c;
  const RadiusDistribution& law = config.radii;
  const double r_mean = law.mean_radius(), r_max = law.r_max();
  const double mean_volume = law.mean_volume();
  const double phi = config.volume_fraction;
  const double h = 2.0 * r_max + skin_factor * r_mean;
  // Centres within distance d of a sphere, at number density φ / E[4/3 π r³]:
  // φ d³ / E[r³]. Verlet lists reach r_i + r_j + skin ≤ h, both directions;
  // bond candidates (i < j) reach (1 + ε)(2 r_max).
  const double mean_r3 = mean_volume / (4.0 / 3.0 * std::numbers::pi);
  const auto within = [&](double d) { return phi * d * d * d / mean_r3; };
  c.verlet_neighbours = within(h);
  const double gap = config.bond_gap_factor ? *config.bond_gap_factor : first_bond_gap;
  c.bond_candidates = 0.5 * within((1.0 + gap) * 2.0 * r_max);
  const double bonds = config.bond_gap_factor ? c.bond_candidates : 0.5 * config.coordination;
  const double relaxation = relax_fixed_bytes + bytes_per_verlet_neighbour * c.verlet_neighbours;
  const double bonding =
      bond_fixed_bytes + bytes_per_bond_candidate * c.bond_candidates + bytes_per_bond * bonds;
  c.bytes = overhead * std::max(relaxation, bonding);
  return c;
}

void check_cook_resources(const Shell& shell, const CookConfig& config) {
  const CookEstimate e = estimate_cook(shell, config);
  const double r_mean = config.radii.mean_radius();
  const std::string request = cat("shell volume ", g(e.shell_volume), " m^3, mean radius ",
                                  g(r_mean), " m, volume fraction ", config.volume_fraction);
  if (e.spheres > double(config.max_particles))
    throw_input("the request needs about ", g(e.spheres), " spheres (", request, "); the limit is ",
                config.max_particles,
                " (raise the radius, or max_particles if the machine can hold it)");
  if (e.grid_cells > max_cells)
    throw_input("the request needs a background grid of about ", g(e.grid_cells), " cells of ",
                g(2.0 * config.radii.r_max() + skin_factor * r_mean), " m over the shell's box (",
                request, "); the limit is ", max_cells, " (raise the radius)");
  check_memory(e.bytes, cat("the request (about ", g(e.spheres), " spheres)"),
               cat(request, "; about ", std::lround(e.bytes_per_sphere), " B per sphere with ",
                   std::lround(e.verlet_neighbours), " Verlet neighbours and ",
                   std::lround(e.bond_candidates), " bond candidates each, ", g(e.grid_cells),
                   " grid cells"),
               "raise the radius or cook a smaller part");
}

} // namespace fdem::cooker
