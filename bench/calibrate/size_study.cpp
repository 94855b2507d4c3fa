// calibrate_size_study: E and ν of the default recipe against the reference block's size
// (issue 6, docs/calibration.md). For each size, over `seeds` packings:
//   (a) the static E, ν at fixed micro parameters (those given, by default the shipped
//       200 GPa / 0.3 entry's), mean ± seed standard deviation: how the block's response
//       depends on its size;
//   (b) a full calibration at that size: the fitted r_mu and E_mu, and the wall time.
// Prints a Markdown table. Usage:
//   calibrate_size_study [--sizes 1000,3000,10000,30000] [--seeds 4] [--E-mu 5.69e12]
//                        [--r-mu 0.3223]

#include "calibrate/micro_fit.hpp"
#include "shared/util/log.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

using namespace fdem;
using namespace fdem::calibration;

int main(int argc, char** argv) {
  std::vector<Index> sizes{1000, 3000, 10000, 30000};
  int seeds = 4;
  double E_mu = 5.6866e12, r_mu = 0.32227;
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
    } else {
      std::fprintf(stderr, "unknown option %s\n", argv[a]);
      return 2;
    }
  }
  log::set_level(log::Level::warn);
  std::printf("| spheres | block (mean radii) | E at fixed micro (GPa) | nu at fixed micro | "
              "fitted r_mu | fitted E_mu (Pa) | fit time (s) |\n"
              "|---|---|---|---|---|---|---|\n");
  for (const Index n : sizes) {
    BlockOptions block;
    block.particles = n;
    TensionTestOptions test;
    test.solver = LinearSolver::conjugate_gradient;
    std::vector<std::uint64_t> seed_list;
    for (int s = 1; s <= seeds; ++s) seed_list.push_back(std::uint64_t(s));
    const auto t0 = std::chrono::steady_clock::now();
    ReferenceEnsemble e =
        ReferenceEnsemble::pack(recipe_by_name("default"), block, test, 0.3, seed_list);
    const NuRangeScan scan = scan_nu_range(e, ScanOptions{});
    const FitResult fit = fit_micro_parameters(e, scan, 200e9, 0.3, FitOptions{});
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    e.set_cg_tolerance(1e-6);
    const ReferenceEnsemble::Response fixed = e.measure(E_mu, r_mu);
    const Vec3 size = e.mean_block_size_in_radii();
    std::printf("| %ld | %.1f x %.1f x %.1f | %.1f +- %.1f | %.4f +- %.4f | %.4f | %.3e | %.1f |\n",
                long(e.mean_particles()), size.x(), size.y(), size.z(), fixed.young_mean / 1e9,
                fixed.young_spread / 1e9, fixed.poisson_mean, fixed.poisson_spread, fit.r_mu,
                fit.E_mu, seconds);
    std::fflush(stdout);
  }
  return 0;
}
