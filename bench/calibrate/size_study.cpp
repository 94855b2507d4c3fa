// calibrate_size_study: E and ν of a packing recipe against the reference block's size
// (docs/calibration.md). For each size, over `seeds` packings:
//   (a) the packings: bond gap factor ε found by the recipe's rule, mean coordination over
//       all spheres and over the bulk (depth ≥ 4 mean radii), mean ± seed standard deviation;
//   (b) the static E, ν at fixed micro parameters (those given, by default the shipped
//       200 GPa / 0.3 entry's): how the block's response depends on its size;
//   (c) a full calibration at that size: the fitted r_mu and E_mu, and the wall time;
//   (d) under each row: the reachable ν, the bulk volume fraction, and by depth below the
//       wall (bins of one mean radius) the coordination of the fixed rule ε = 0.02 and the
//       volume fraction: whether the packing's structure itself depends on the block size.
// Prints a Markdown table. Usage:
//   calibrate_size_study [--sizes 1000,3000,10000,30000] [--seeds 4] [--E-mu 5.69e12]
//                        [--r-mu 0.3223] [--recipe default|bulk|...] [--eps E]
// --recipe: the packing recipe (default: coordination 6.2 over all spheres; bulk: over the
// bulk); --eps packs with that fixed bond gap factor instead of the recipe's rule (how the
// solver could pack its regions with an entry's ε).

#include "calibrate/micro_fit.hpp"
#include "cooker/bonding.hpp"
#include "shared/util/log.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

using namespace fdem;
using namespace fdem::calibration;

namespace {

struct Stat {
  double mean = 0.0, spread = 0.0;
};

Stat stat(const std::vector<double>& v) {
  Stat s;
  for (const double x : v) s.mean += x;
  s.mean /= double(v.size());
  double ss = 0.0;
  for (const double x : v) ss += (x - s.mean) * (x - s.mean);
  s.spread = v.size() > 1 ? std::sqrt(ss / double(v.size() - 1)) : 0.0;
  return s;
}

// Bulk (depth ≥ 4 r̄ below every face of the block): volume fraction, from the spheres whose
// centre lies in it (unbiased in a homogeneous medium), and mean coordination of a bond rule
// with fixed ε (the same for every size).
struct Bulk {
  double phi = 0.0, z_fixed = 0.0;
  std::vector<double> z_by_depth; // at ε, depth bins of one mean radius, the last open
  std::vector<double> phi_by_depth;
};
Bulk bulk_of(const Packing& p, const Box3& box, double eps) {
  const double depth = 4.0 * p.meta.radius_mean;
  const Vec3 lo = box.lo + Vec3::Constant(depth), hi = box.hi - Vec3::Constant(depth);
  const Bonding bonds = bond_neighbours(p.position, p.radius, 0.0, eps, 1);
  std::vector<Index> z(p.num_particles(), 0);
  for (Index k = 0; k < bonds.pairs.rows(); ++k) {
    ++z[bonds.pairs(k, 0)];
    ++z[bonds.pairs(k, 1)];
  }
  double solid = 0.0;
  Index n = 0, ends = 0;
  constexpr int bins = 10;
  std::vector<double> bin_ends(bins, 0.0), bin_n(bins, 0.0), bin_solid(bins, 0.0);
  for (Index i = 0; i < p.num_particles(); ++i) {
    const Vec3 x = p.position.row(i).transpose();
    const double d = std::min((x - box.lo).minCoeff(), (box.hi - x).minCoeff());
    const int bin = std::min(bins - 1, int(d / p.meta.radius_mean));
    bin_ends[bin] += double(z[i]);
    bin_n[bin] += 1.0;
    bin_solid[bin] += 4.0 / 3.0 * 3.14159265358979323846 * std::pow(p.radius[i], 3);
    if ((x.array() < lo.array()).any() || (x.array() > hi.array()).any()) continue;
    solid += 4.0 / 3.0 * 3.14159265358979323846 * std::pow(p.radius[i], 3);
    ++n;
    ends += z[i];
  }
  Bulk out{solid / (hi - lo).prod(), n ? double(ends) / double(n) : 0.0, {}, {}};
  const double r = p.meta.radius_mean;
  const auto inner_volume = [&](double d) {
    const Vec3 e = box.size() - Vec3::Constant(2.0 * d);
    return e.minCoeff() > 0.0 ? e.prod() : 0.0;
  };
  for (int b = 0; b < bins; ++b) {
    out.z_by_depth.push_back(bin_n[b] > 0 ? bin_ends[b] / bin_n[b] : 0.0);
    const double shell = inner_volume(b * r) - (b + 1 < bins ? inner_volume((b + 1) * r) : 0.0);
    out.phi_by_depth.push_back(shell > 0 ? bin_solid[b] / shell : 0.0);
  }
  return out;
}

} // namespace

int main(int argc, char** argv) {
  std::vector<Index> sizes{1000, 3000, 10000, 30000};
  int seeds = 4;
  double E_mu = 5.6866e12, r_mu = 0.32227;
  CalibrationRecipe recipe = recipe_by_name("default");
  std::optional<double> fixed_eps;
  for (int a = 1; a + 1 < argc; a += 2) {
    if (!std::strcmp(argv[a], "--sizes")) {
      sizes.clear();
      std::stringstream ss(argv[a + 1]);
      for (std::string item; std::getline(ss, item, ',');) sizes.push_back(std::atol(item.c_str()));
    } else if (!std::strcmp(argv[a], "--seeds")) {
      seeds = std::atoi(argv[a + 1]);
    } else if (!std::strcmp(argv[a], "--E-mu")) {
      E_mu = std::atof(argv[a + 1]);
    } else if (!std::strcmp(argv[a], "--r-mu")) {
      r_mu = std::atof(argv[a + 1]);
    } else if (!std::strcmp(argv[a], "--recipe")) {
      recipe = recipe_by_name(argv[a + 1]);
    } else if (!std::strcmp(argv[a], "--eps")) {
      fixed_eps = std::atof(argv[a + 1]);
    } else {
      std::fprintf(stderr, "unknown option %s\n", argv[a]);
      return 2;
    }
  }
  log::set_level(log::Level::warn);
  if (fixed_eps)
    std::printf("fixed eps %.5f", *fixed_eps);
  else
    std::printf("recipe %s (coordination scope %s)", recipe.name.c_str(),
                recipe.coordination_scope.c_str());
  std::printf(", fixed micro E_mu = %.4e Pa, r_mu = %.5f\n\n", E_mu, r_mu);
  std::printf("| spheres | block (mean radii) | bulk spheres | eps | Z all | Z bulk | "
              "E at fixed micro (GPa) | nu at fixed micro | fitted r_mu | fitted E_mu (Pa) | "
              "fit time (s) |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Index n : sizes) {
    BlockOptions block;
    block.particles = n;
    block.bond_gap_factor = fixed_eps;
    TensionTestOptions test;
    test.solver = LinearSolver::conjugate_gradient;
    std::vector<std::uint64_t> seed_list;
    for (int s = 1; s <= seeds; ++s) seed_list.push_back(std::uint64_t(s));
    const auto t0 = std::chrono::steady_clock::now();
    ReferenceEnsemble e = ReferenceEnsemble::pack(recipe, block, test, 0.3, seed_list);
    const NuRangeScan scan = scan_nu_range(e, ScanOptions{});
    const FitResult fit = fit_micro_parameters(e, scan, 200e9, 0.3, FitOptions{});
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    e.set_cg_tolerance(1e-6);
    const ReferenceEnsemble::Response fixed = e.measure(E_mu, r_mu);
    const Vec3 size = e.mean_block_size_in_radii();
    std::vector<double> eps, z_all, z_bulk, n_bulk, phi, z_fixed;
    std::vector<double> z_depth(10, 0.0), phi_depth(10, 0.0);
    for (std::size_t k = 0; k < e.size(); ++k) {
      const auto& q = e.member(k).packing.meta.quality;
      eps.push_back(q.at("gap_factor"));
      z_all.push_back(e.member(k).packing.meta.coordination_mean);
      z_bulk.push_back(q.at("coordination_mean_bulk"));
      n_bulk.push_back(q.at("bulk_particles"));
      const Bulk b = bulk_of(e.member(k).packing, e.member(k).box, 0.02);
      phi.push_back(b.phi);
      z_fixed.push_back(b.z_fixed);
      for (int d = 0; d < 10; ++d) {
        z_depth[d] += b.z_by_depth[d] / double(e.size());
        phi_depth[d] += b.phi_by_depth[d] / double(e.size());
      }
    }
    const Stat se = stat(eps), sa = stat(z_all), sb = stat(z_bulk), sn = stat(n_bulk);
    std::printf("| %ld | %.1f x %.1f x %.1f | %.0f | %.4f +- %.4f | %.3f | %.3f +- %.3f | "
                "%.1f +- %.1f | %.4f +- %.4f | %.4f | %.3e | %.1f |\n",
                long(e.mean_particles()), size.x(), size.y(), size.z(), sn.mean, se.mean, se.spread,
                sa.mean, sb.mean, sb.spread, fixed.young_mean / 1e9, fixed.young_spread / 1e9,
                fixed.poisson_mean, fixed.poisson_spread, fit.r_mu, fit.E_mu, seconds);
    const Stat sp = stat(phi), sz = stat(z_fixed);
    std::printf("  (reachable nu [%.4f, %.4f] over r_mu [%.2f, %.2f]; bulk volume fraction "
                "%.4f +- %.4f, bulk Z at eps = 0.02: %.3f +- %.3f)\n",
                scan.nu_min(), scan.nu_max(), scan.r_mu.front(), scan.r_mu.back(), sp.mean,
                sp.spread, sz.mean, sz.spread);
    std::printf("  Z at eps = 0.02 by depth (bins of r_mean, last >= 9):");
    for (const double z : z_depth) std::printf(" %.2f", z);
    std::printf("\n  volume fraction by depth (sphere centres):");
    for (const double f : phi_depth) std::printf(" %.3f", f);
    std::printf("\n");
    std::fflush(stdout);
  }
  return 0;
}
