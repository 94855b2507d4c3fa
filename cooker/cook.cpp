#include "cooker/cook.hpp"

#include "cooker/cell_grid.hpp"
#include "cooker/cell_list.hpp"
#include "cooker/random.hpp"
#include "cooker/relaxation.hpp"
#include "cooker/resource_guard.hpp"
#include "cooker/shell_inside.hpp"
#include "cooker/threads.hpp"
#include "shared/util/error.hpp"
#include "shared/util/version.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <optional>
#include <sstream>

namespace fdem {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Lengths of the method, in mean radii.
constexpr double skin_factor = 0.5;     // Verlet skin
constexpr double max_step_factor = 0.1; // largest move per sweep
constexpr Index max_cells = 200'000'000;
constexpr int seeding_attempts = 200;

void report(const CookConfig& c, std::string_view phase, double fraction) {
  if (c.progress) c.progress(phase, std::clamp(fraction, 0.0, 1.0));
}

} // namespace

void validate(const CookConfig& c) {
  c.radii.validate();
  if (!(std::isfinite(c.volume_fraction) && c.volume_fraction >= 0.05 && c.volume_fraction <= 0.64))
    throw_input("volume fraction ", c.volume_fraction,
                " is out of range; allowed: 0.05 to 0.64 (random close packing)");
  if (!c.bond_gap_factor &&
      !(std::isfinite(c.coordination) && c.coordination >= 0.0 && c.coordination <= 12.0))
    throw_input("coordination ", c.coordination, " is out of range; allowed: 0 to 12");
  if (c.bond_gap_factor &&
      !(std::isfinite(*c.bond_gap_factor) && *c.bond_gap_factor >= 0.0 && *c.bond_gap_factor < 1.0))
    throw_input("bond gap factor ", *c.bond_gap_factor,
                " is out of range; allowed: 0 <= epsilon < 1");
  if (!(std::isfinite(c.overlap_tolerance) && c.overlap_tolerance >= 1e-4 &&
        c.overlap_tolerance <= 0.1))
    throw_input("overlap tolerance ", c.overlap_tolerance,
                " is out of range; allowed: 1e-4 to 0.1");
  if (c.max_sweeps < 1) throw_input("max sweeps ", c.max_sweeps, " must be >= 1");
  if (c.max_particles < 1) throw_input("max particles ", c.max_particles, " must be >= 1");
  if (!(std::isfinite(c.wall_layer_factor) && c.wall_layer_factor >= 0.0 &&
        c.wall_layer_factor <= 2.0))
    throw_input("wall layer factor ", c.wall_layer_factor, " is out of range; allowed: 0 to 2");
}

std::string config_text(const CookConfig& c) {
  std::ostringstream os;
  os.precision(17);
  os << "radius_distribution: " << to_string(c.radii.kind) << '\n'
     << "radius_mean: " << c.radii.mean << '\n'
     << "radius_spread: " << c.radii.spread << '\n';
  if (c.radii.kind != RadiusKind::uniform)
    os << "radius_truncation: " << c.radii.truncation << '\n';
  os << "seed: " << c.seed << '\n' << "volume_fraction: " << c.volume_fraction << '\n';
  if (c.bond_gap_factor)
    os << "bond_gap_factor: " << *c.bond_gap_factor << '\n';
  else
    os << "coordination: " << c.coordination << '\n'
       << "coordination_scope: " << to_string(c.coordination_scope) << '\n';
  os << "overlap_tolerance: " << c.overlap_tolerance << '\n'
     << "max_sweeps: " << c.max_sweeps << '\n'
     << "quality_samples: " << c.quality_samples << '\n'
     << "wall_layer_factor: " << c.wall_layer_factor << '\n';
  if (c.around.fixed_radius.size() > 0 || !c.around.open_triangle.empty())
    os << "fixed_spheres: " << c.around.fixed_radius.size() << '\n'
       << "open_triangles: "
       << std::count(c.around.open_triangle.begin(), c.around.open_triangle.end(), 1) << '\n';
  if (c.start_radius.size() > 0) os << "start_spheres: " << c.start_radius.size() << '\n';
  os << "cooker_version: " << version() << '\n';
  return os.str();
}

namespace {

void check_surroundings(const CookConfig& config, const cooker::ShellGeometry& geometry) {
  const cooker::Surroundings& around = config.around;
  if (!around.open_triangle.empty() &&
      static_cast<Index>(around.open_triangle.size()) != geometry.num_triangles())
    throw_input("open triangles: ", around.open_triangle.size(), " flags for a shell of ",
                geometry.num_triangles(), " triangles (allowed: one per triangle, or none)");
  if (around.fixed_position.rows() != around.fixed_radius.size() ||
      (around.fixed_radius.size() > 0 && !(around.fixed_radius.array() > 0.0).all()))
    throw_input("fixed spheres: ", around.fixed_position.rows(), " centres and ",
                around.fixed_radius.size(), " radii (allowed: as many, all radii > 0)");
  if (config.start_position.rows() != config.start_radius.size() ||
      (config.start_radius.size() > 0 && !(config.start_radius.array() > 0.0).all()) ||
      !config.start_position.allFinite())
    throw_input("start spheres: ", config.start_position.rows(), " centres and ",
                config.start_radius.size(), " radii (allowed: as many, finite, all radii > 0)");
}

// The grid's cell edge, after the resource guards that come before any allocation that
// scales with the answer.
double checked_cell_size(const CookConfig& config, const cooker::ShellGeometry& geometry) {
  const RadiusDistribution& law = config.radii;
  const double r_mean = law.mean_radius();
  // A radius so small (or large) that a sphere's volume under- or overflows gives NaN
  // counts further on; no shell's units make such a radius meaningful.
  if (!std::isnormal(law.mean_volume()) || !std::isnormal(r_mean))
    throw_input("radius mean ", law.mean, ": a sphere's volume is not representable (",
                law.mean_volume(),
                "); allowed: a mean radius between 1e-100 and 1e100 in the "
                "shell's units");
  const double estimate = config.volume_fraction * geometry.volume() / law.mean_volume();
  if (estimate > double(config.max_particles))
    throw_input("the request needs about ", std::llround(estimate), " spheres (shell volume ",
                geometry.volume(), " m^3, mean radius ", r_mean, " m); the limit is ",
                config.max_particles, " (raise max_particles or the radius)");
  const double h = 2.0 * law.r_max() + skin_factor * r_mean;
  const Vec3 size = geometry.bbox().size();
  double cells = 1.0;
  for (int k = 0; k < 3; ++k) cells *= std::ceil(size[k] / h) + 2.0;
  if (cells > double(max_cells))
    throw_input("the shell's box spans about ", std::llround(cells), " cells of ", h,
                " m; the limit is ", max_cells, " (raise the radius)");
  if (2.0 * law.r_min() > size.minCoeff())
    throw_input("the shell (box ", size.transpose(), " m) is too small for one sphere of radius ",
                law.r_min(), " m");
  return h;
}

// (1) The cells of the shell's box, labelled, and those not outside.
struct Cells {
  cooker::CellGrid grid;
  std::vector<Index> open; // not outside
  Index inside = 0;
  double reach = 0.0; // every boundary-cell point is this close to the shell
};

Cells make_cells(const cooker::ShellQuery& query, double h, double band, int threads) {
  Cells out;
  out.grid = cooker::build_cell_grid(query, h, band, threads);
  out.reach = out.grid.band + std::sqrt(3.0) * out.grid.h;
  for (Index c = 0; c < out.grid.num_cells(); ++c) {
    if (out.grid.label[c] == cooker::CellLabel::outside) continue;
    out.open.push_back(c);
    out.inside += out.grid.label[c] == cooker::CellLabel::inside;
  }
  return out;
}

// (2) How many spheres: the volume at depth ≥ κ r̄, from 8 stratified points per boundary
// cell, filled at the target bulk fraction.
Index sphere_count(const CookConfig& config, const cooker::ShellGeometry& geometry,
                   const cooker::ShellQuery& query, const Cells& cells, int threads) {
  const cooker::CellGrid& grid = cells.grid;
  const double r_mean = config.radii.mean_radius();
  const double cell_volume = grid.h * grid.h * grid.h;
  double effective_volume = double(cells.inside) * cell_volume;
  const double layer = config.wall_layer_factor * r_mean;
  std::vector<double> part(cells.open.size(), 0.0);
#pragma omp parallel for schedule(dynamic, 64)                                                     \
    num_threads(cooker::threads_for(Index(cells.open.size()), threads, 2000))
  for (std::size_t k = 0; k < cells.open.size(); ++k) {
    const Index c = cells.open[k];
    if (grid.label[c] != cooker::CellLabel::boundary) continue;
    cooker::Rng rng(config.seed, cooker::stream(cooker::Stream::cell_volume, c));
    int deep = 0;
    for (int s = 0; s < 8; ++s) {
      const Vec3 jitter((s & 1) + rng.uniform(), ((s >> 1) & 1) + rng.uniform(),
                        ((s >> 2) & 1) + rng.uniform());
      const Vec3 p = grid.centre(c) + grid.h * (0.5 * jitter - Vec3::Constant(0.5));
      const auto cl = query.closest(p, cells.reach);
      if (cl.found && cl.inside && cl.distance >= layer) ++deep;
    }
    part[k] = cell_volume * deep / 8.0;
  }
  for (double v : part) effective_volume += v;
  // Behind an open triangle lie the fixed spheres' own wall layer, which the new spheres
  // fill, or (cut from a packing) spheres whose centres are as dense up to it as inside:
  // either way no layer of their own is taken off there.
  for (Index t = 0; t < geometry.num_triangles(); ++t)
    if (config.around.open(t))
      effective_volume += layer * 0.5 *
                          (geometry.corner(t, 1) - geometry.corner(t, 0))
                              .cross(geometry.corner(t, 2) - geometry.corner(t, 0))
                              .norm();
  const auto n = static_cast<Index>(
      std::llround(config.volume_fraction * effective_volume / config.radii.mean_volume()));
  if (n < 1)
    throw_input("the shell (volume ", geometry.volume(),
                " m^3) is too small for one sphere of mean radius ", r_mean,
                " m at volume fraction ", config.volume_fraction);
  return n;
}

struct Seeded {
  MatX3d position;
  Eigen::VectorXd radius;
  Index redraws = 0;
};

// Seeding: the start spheres first; then sphere i draws its radius and position from its
// own stream, so the result is independent of threads, where it leaves the start spheres
// room. A radius that finds no room after many tries (thin walls) is redrawn, and the
// redraws are reported; where start spheres fill the shell a seed may find none and is
// left out.
Seeded seed_spheres(const CookConfig& config, const cooker::ShellQuery& query, const Cells& cells,
                    Index n, int threads) {
  const RadiusDistribution& law = config.radii;
  const cooker::CellGrid& grid = cells.grid;
  const Index n_start = config.start_position.rows();
  n = n_start + std::max<Index>(0, n - n_start);
  Seeded out;
  MatX3d& position = out.position;
  Eigen::VectorXd& radius = out.radius;
  position.resize(n, 3);
  radius.resize(n);
  position.topRows(n_start) = config.start_position;
  radius.head(n_start) = config.start_radius;
  std::optional<cooker::CellList> started;
  if (n_start > 0) started.emplace(config.start_position, 2.0 * law.r_max());
  const auto leaves_room = [&](const Vec3& p, double ri) {
    if (!started) return true;
    bool room = true;
    started->for_each_near(p, [&](Index j) {
      if (room && (p - config.start_position.row(j).transpose()).norm() <
                      0.9 * (ri + config.start_radius[j]))
        room = false;
    });
    return room;
  };
  std::vector<Index> redraws(n, 0);
  std::vector<std::uint8_t> placed_seed(n, 1);
#pragma omp parallel for schedule(dynamic, 256) num_threads(cooker::threads_for(n, threads, 5000))
  for (Index i = n_start; i < n; ++i) {
    cooker::Rng rng(config.seed, cooker::stream(cooker::Stream::seeding, i - n_start));
    for (;;) {
      const double ri = law.sample(rng);
      bool placed = false;
      for (int attempt = 0; attempt < seeding_attempts && !placed; ++attempt) {
        const Index c = cells.open[rng.below(cells.open.size())];
        const Vec3 p =
            grid.centre(c) +
            grid.h * Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
        if (grid.label[c] == cooker::CellLabel::boundary) {
          const auto cl = query.closest(p, cells.reach);
          const double clearance =
              config.around.open(cl.triangle) ? cooker::Surroundings::open_clearance * ri : ri;
          if (!cl.found || !cl.inside || cl.distance < clearance) continue;
        }
        if (!leaves_room(p, ri)) continue;
        position.row(i) = p.transpose();
        radius[i] = ri;
        placed = true;
      }
      if (placed) break;
      if (++redraws[i] > 20) {
        placed_seed[i] = 0;
        break;
      }
    }
  }
  if (n_start > 0 && std::find(placed_seed.begin(), placed_seed.end(), 0) != placed_seed.end()) {
    Index k = 0;
    for (Index i = 0; i < n; ++i)
      if (placed_seed[i]) {
        position.row(k) = position.row(i);
        radius[k] = radius[i];
        redraws[k++] = std::min<Index>(redraws[i], 20);
      }
    position.conservativeResize(k, 3);
    radius.conservativeResize(k);
    redraws.resize(static_cast<std::size_t>(k));
  }
  out.redraws = std::accumulate(redraws.begin(), redraws.end(), Index{0});
  if (std::any_of(redraws.begin(), redraws.end(), [](Index k) { return k > 20; }))
    throw_input("the shell is too thin for spheres of ", to_string(law),
                ": no room found for a sphere after ", 20 * seeding_attempts,
                " tries (lower the radius)");
  return out;
}

// (3) Relaxation until every overlap is within the tolerance. Spheres jammed where the part
// is thinner than they are (a sliver between a slot and an element face, a sharp re-entrant
// corner) keep it from converging however long it runs (the largest overlap stays at
// 10–20 % of r): the worst few are removed and the others relaxed again, within a budget of
// 1 % of the spheres (at least 8). RuntimeError if it still does not converge.
cooker::RelaxStats relax_spheres(const CookConfig& config, const cooker::ShellGeometry& geometry,
                                 const cooker::CellGrid& grid, MatX3d& position,
                                 Eigen::VectorXd& radius, int threads,
                                 std::vector<std::string>& warnings) {
  const double r_mean = config.radii.mean_radius();
  cooker::RelaxSettings rs;
  rs.overlap_tolerance = config.overlap_tolerance;
  rs.max_sweeps = config.max_sweeps;
  rs.skin = skin_factor * r_mean;
  rs.max_step = max_step_factor * r_mean;
  rs.threads = threads;
  double first_overlap = -1.0;
  rs.progress = [&](int, double ov) {
    if (first_overlap < 0) first_overlap = std::max(ov, 2.0 * config.overlap_tolerance);
    report(config, "relaxation",
           std::log(first_overlap / std::max(ov, config.overlap_tolerance)) /
               std::log(first_overlap / config.overlap_tolerance));
  };
  cooker::RelaxStats relax =
      cooker::relax_packing(position, radius, grid, geometry, rs, config.around);
  Index n = position.rows();
  const Index removable = std::max<Index>(8, n / 100);
  Index removed = 0;
  for (int round = 0; !relax.converged && round < 8; ++round) {
    std::vector<double> per;
    cooker::measure_overlaps(position, radius, grid, geometry, &per, config.around);
    const double worst = *std::max_element(per.begin(), per.end());
    const double cut = std::max(config.overlap_tolerance, 0.5 * worst);
    std::vector<Index> keep;
    for (Index i = 0; i < n; ++i)
      if (per[static_cast<std::size_t>(i)] <= cut) keep.push_back(i);
    const Index drop = n - static_cast<Index>(keep.size());
    if (drop == 0 || removed + drop > removable || keep.empty()) break;
    MatX3d p2(static_cast<Index>(keep.size()), 3);
    Eigen::VectorXd r2(static_cast<Index>(keep.size()));
    for (std::size_t k = 0; k < keep.size(); ++k) {
      p2.row(static_cast<Index>(k)) = position.row(keep[k]);
      r2[static_cast<Index>(k)] = radius[keep[k]];
    }
    position.swap(p2);
    radius.swap(r2);
    n = position.rows();
    removed += drop;
    const int sweeps_before = relax.sweeps;
    relax = cooker::relax_packing(position, radius, grid, geometry, rs, config.around);
    relax.sweeps += sweeps_before;
  }
  if (removed > 0)
    warnings.push_back("removed " + std::to_string(removed) +
                       " spheres jammed where the part is thinner than they are, so the "
                       "relaxation could converge");
  return relax;
}

// Cell order, for locality in every later use of the file.
void sort_by_cell(const cooker::CellGrid& grid, MatX3d& position, Eigen::VectorXd& radius) {
  const Index n = position.rows();
  std::vector<Index> cell(n), order(n);
  for (Index i = 0; i < n; ++i) cell[i] = grid.cell_of(position.row(i).transpose());
  std::iota(order.begin(), order.end(), Index{0});
  std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return cell[a] < cell[b]; });
  MatX3d p2(n, 3);
  Eigen::VectorXd r2(n);
  for (Index k = 0; k < n; ++k) {
    p2.row(k) = position.row(order[k]);
    r2[k] = radius[order[k]];
  }
  position.swap(p2);
  radius.swap(r2);
}

// Depth below the wall (exact to bulk depth) and the ray-vote inside check.
void depths(const MatX3d& position, const cooker::ShellQuery& query, const Cells& cells,
            double bulk_depth, int threads, std::vector<double>& depth,
            std::vector<std::uint8_t>& outside) {
  const Index n = position.rows();
  depth.assign(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  outside.assign(static_cast<std::size_t>(n), 0);
#pragma omp parallel for schedule(dynamic, 256) num_threads(cooker::threads_for(n, threads, 5000))
  for (Index i = 0; i < n; ++i) {
    const Vec3 p = position.row(i).transpose();
    const Index c = cells.grid.cell_of(p);
    const auto cl = query.closest(p, std::max(bulk_depth, cells.reach));
    if (cl.found) depth[i] = cl.inside ? cl.distance : -cl.distance;
    if (cells.grid.label[c] != cooker::CellLabel::inside) outside[i] = query.inside(p) ? 0 : 1;
  }
}

// (4) Bonds, by the bulk spheres' coordination when the scope is bulk.
Bonding bond_spheres(const CookConfig& config, const MatX3d& position,
                     const Eigen::VectorXd& radius, const std::vector<double>& depth,
                     double bulk_depth, int threads) {
  const Index n = position.rows();
  std::vector<std::uint8_t> in_bulk;
  if (!config.bond_gap_factor && config.coordination_scope == CoordinationScope::bulk) {
    in_bulk.resize(static_cast<std::size_t>(n));
    Index bulk = 0;
    for (Index i = 0; i < n; ++i) {
      in_bulk[i] = depth[i] >= bulk_depth ? 1 : 0;
      bulk += in_bulk[i];
    }
    if (bulk < min_bulk_spheres)
      throw_input("coordination scope bulk: only ", bulk, " of ", n,
                  " spheres lie at depth >= ", bulk_depth_factor, " mean radii (", bulk_depth,
                  " m) below the wall; at least ", min_bulk_spheres,
                  " are needed to set the bond gap factor (use a larger part or smaller radii, "
                  "coordination scope all, or a fixed bond gap factor)");
  }
  return bond_neighbours(position, radius, config.coordination, config.bond_gap_factor, threads,
                         in_bulk.empty() ? nullptr : &in_bulk);
}

} // namespace

CookResult cook(const Shell& shell, const CookConfig& config) {
  const auto t_start = Clock::now();
  validate(config);
  cooker::check_cook_resources(shell, config); // before anything that scales with N
  // Each phase sizes its own team (threads.hpp), within the cores idle now.
  const int threads = config.threads > 0 ? config.threads : -cooker::idle_cores();
  CookResult result;

  bool reoriented = false;
  const cooker::ShellGeometry geometry(shell, "shell", &reoriented);
  if (reoriented)
    result.warnings.emplace_back("the shell was inside-out (negative volume); turned outward");
  check_surroundings(config, geometry);
  const RadiusDistribution& law = config.radii;
  const double r_mean = law.mean_radius();
  const double h = checked_cell_size(config, geometry);

  auto t0 = Clock::now();
  report(config, "grid", 0.0);
  const cooker::ShellQuery query(geometry);
  const Cells cells = make_cells(query, h, law.r_max() + skin_factor * r_mean, threads);
  report(config, "grid", 1.0);
  result.seconds.grid = since(t0);

  t0 = Clock::now();
  Seeded seeded = seed_spheres(config, query, cells,
                               sphere_count(config, geometry, query, cells, threads), threads);
  MatX3d& position = seeded.position;
  Eigen::VectorXd& radius = seeded.radius;
  report(config, "seeding", 1.0);
  result.seconds.seeding = since(t0);

  t0 = Clock::now();
  const cooker::RelaxStats relax =
      relax_spheres(config, geometry, cells.grid, position, radius, threads, result.warnings);
  result.relaxation = relax;
  if (!relax.converged)
    throw_runtime("relaxation did not converge in ", relax.sweeps, " sweeps: largest overlap ",
                  100.0 * std::max(relax.max_overlap, relax.max_wall_overlap), "% of r, allowed ",
                  100.0 * config.overlap_tolerance,
                  "% (lower the volume fraction or raise max_sweeps)");
  report(config, "relaxation", 1.0);
  sort_by_cell(cells.grid, position, radius);
  const Index n = position.rows();
  const double bulk_depth = bulk_depth_factor * r_mean;
  std::vector<double> depth;
  std::vector<std::uint8_t> outside;
  depths(position, query, cells, bulk_depth, threads, depth, outside);
  result.seconds.relaxation = since(t0);

  t0 = Clock::now();
  report(config, "bonding", 0.0);
  Bonding bonds = bond_spheres(config, position, radius, depth, bulk_depth, threads);
  report(config, "bonding", 1.0);
  result.seconds.bonding = since(t0);

  // Spheres touching the shell, by the bond rule against the sphere's mirror
  // image in the wall: gap 2(d − r) ≤ ε · 2r.
  std::vector<std::uint8_t> on_boundary(n, 0);
  const double touch = std::max(bonds.gap_factor, config.overlap_tolerance);
  for (Index i = 0; i < n; ++i) on_boundary[i] = depth[i] - radius[i] <= touch * radius[i] ? 1 : 0;

  // (5) Quality.
  t0 = Clock::now();
  report(config, "quality", 0.0);
  cooker::QualityInput qi;
  qi.position = &position;
  qi.radius = &radius;
  qi.pairs = &bonds.pairs;
  qi.depth = &depth;
  qi.outside = &outside;
  qi.on_boundary = &on_boundary;
  qi.radii = &law;
  qi.gap_factor = bonds.gap_factor;
  qi.coordination_scope = config.bond_gap_factor ? "fixed" : to_string(config.coordination_scope);
  qi.overlap_tolerance = config.overlap_tolerance;
  qi.bulk_depth = bulk_depth;
  qi.samples = config.quality_samples >= 0 ? config.quality_samples
                                           : std::clamp<Index>(4 * n, 50'000, 400'000);
  qi.seed = config.seed;
  qi.threads = threads;
  result.quality = cooker::measure_quality(qi, query, cells.grid);
  result.quality.sweeps = relax.sweeps;
  result.quality.radius_redraws = seeded.redraws;
  report(config, "quality", 1.0);
  result.seconds.quality = since(t0);
  if (result.quality.outside > 0)
    throw_runtime(result.quality.outside,
                  " sphere centres ended outside the shell (a bug; please report)");

  Packing& pk = result.packing;
  pk.position = std::move(position);
  pk.radius = std::move(radius);
  pk.on_boundary = std::move(on_boundary);
  pk.pairs = std::move(bonds.pairs);
  pk.shell.vertices = geometry.vertices();
  pk.shell.triangles = geometry.triangles();
  pk.meta.seed = config.seed;
  pk.meta.radius_mean = law.mean;
  pk.meta.radius_spread = law.spread;
  pk.meta.volume_fraction = result.quality.volume_fraction_overall;
  pk.meta.coordination_mean = result.quality.coordination_mean;
  pk.meta.version = version();
  pk.meta.config = config_text(config);
  pk.meta.quality = result.quality.attributes();
  result.seconds.total = since(t_start);
  return result;
}

} // namespace fdem
