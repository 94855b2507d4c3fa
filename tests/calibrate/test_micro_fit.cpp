// The NLopt fit recovers the micro parameters that generated a target, the reachable range
// refuses what the recipe cannot give, and the SLA failure fit is exact where it can be
// checked by hand.

#include "calibrate/failure_fit.hpp"
#include "calibrate/micro_fit.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "tests/calibrate/lattices.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace fdem::calibration {
namespace {

ReferenceEnsemble lattice_ensemble(int members, bool jitter, int n = 4, int m = 8) {
  std::vector<Packing> packings;
  std::vector<Box3> boxes;
  for (int k = 0; k < members; ++k) {
    const test::Lattice l = jitter ? test::jittered_lattice(n, m, 1e-3, 0.15, unsigned(k + 1))
                                   : test::cubic_lattice(n, m, 1e-3, false);
    Packing p;
    p.position = l.position;
    p.radius = l.radius;
    p.pairs = l.pairs;
    p.meta.seed = std::uint64_t(k + 1);
    packings.push_back(std::move(p));
    boxes.push_back(l.box);
  }
  TensionTestOptions opt;
  opt.solver = LinearSolver::cholesky;
  return ReferenceEnsemble::from_packings(std::move(packings), std::move(boxes), opt, 0.3);
}

TEST(MicroFit, RecoversTheParametersThatGeneratedTheTarget) {
  log::Capture quiet(log::Level::warn);
  ReferenceEnsemble e = lattice_ensemble(2, true);
  const double E_mu = 3e12, r_mu = 0.4;
  const ReferenceEnsemble::Response target = e.measure(E_mu, r_mu);
  ScanOptions scan_options;
  scan_options.points = 5;
  const NuRangeScan scan = scan_nu_range(e, scan_options);
  ASSERT_LT(scan.nu_min(), target.poisson_mean);
  ASSERT_GT(scan.nu_max(), target.poisson_mean);
  FitOptions fit_options;
  fit_options.nu_tolerance = 1e-8;
  const FitResult fit =
      fit_micro_parameters(e, scan, target.young_mean, target.poisson_mean, fit_options);
  // |dν/dr_μ| ~ 0.3 here, so 1e-8 in ν is ~3e-8 in r_μ; E_μ follows as r_μ^2..4.
  EXPECT_NEAR(fit.r_mu, r_mu, 1e-6 * r_mu);
  EXPECT_NEAR(fit.E_mu, E_mu, 1e-5 * E_mu);
  // E_μ from the exact scaling: the mean E hits the target to round-off.
  EXPECT_NEAR(fit.achieved.young_mean, target.young_mean, 1e-10 * target.young_mean);
  EXPECT_NEAR(fit.achieved.poisson_mean, target.poisson_mean, 1e-8);
  EXPECT_GT(fit.achieved.poisson_spread, 0.0); // two different networks
  EXPECT_LE(fit.evaluations, 15);              // measured 9 (from a start 5e-3 off in nu)
}

TEST(MicroFit, TargetOutOfReachIsAnInputErrorWithTheRange) {
  log::Capture quiet(log::Level::warn);
  ReferenceEnsemble e = lattice_ensemble(1, true);
  ScanOptions scan_options;
  scan_options.points = 3;
  const NuRangeScan scan = scan_nu_range(e, scan_options);
  for (const double nu : {scan.nu_max() + 0.01, scan.nu_min() - 0.01}) {
    try {
      fit_micro_parameters(e, scan, 1e11, nu, FitOptions{});
      ADD_FAILURE() << "nu = " << nu << " was accepted";
    } catch (const InputError& err) {
      EXPECT_NE(std::string(err.what()).find("reachable nu range is ["), std::string::npos)
          << err.what();
    }
  }
}

// Simple cubic lattice: only the z chains carry the tension, all at the imposed strain, so
// the first beam breaks when ε = ε_f and the block holds σ = E ε_f there; breaking it only
// sheds load onto the others, which then break at lower stress. So the SLA peak is the first
// break and ε_f = σ_t / E exactly, E = E_μ π r_μ²/4.
TEST(FailureFit, SimpleCubicLatticeBreaksAtItsBeamStrain) {
  log::Capture quiet(log::Level::warn);
  ReferenceEnsemble e = lattice_ensemble(1, false);
  const double E_mu = 2e12, r_mu = 0.3, strength = 5e8;
  StrengthOptions opt;
  opt.max_breaks = 200;
  const StrengthResult s = fit_failure_strain(e, E_mu, r_mu, strength, opt);
  const double young = E_mu * std::numbers::pi * r_mu * r_mu / 4.0;
  EXPECT_NEAR(s.failure_strain, strength / young, 1e-8 * strength / young);
  EXPECT_NEAR(s.strength_mean, strength, 1e-9 * strength);
  ASSERT_EQ(s.seeds.size(), 1u);
  EXPECT_EQ(s.seeds[0].breaks_to_peak, 0);
  EXPECT_TRUE(s.seeds[0].reached_post_peak);
}

// On a disordered network the peak comes after some breaks (load redistributes before the
// block fails) and is above the first break.
TEST(FailureFit, DisorderedNetworkPeaksAfterTheFirstBreak) {
  log::Capture quiet(log::Level::warn);
  ReferenceEnsemble e = lattice_ensemble(1, true, 3, 8);
  StrengthOptions opt;
  opt.max_breaks = 400;
  const StrengthResult s = fit_failure_strain(e, 3e12, 0.35, 1e8, opt);
  ASSERT_EQ(s.seeds.size(), 1u);
  EXPECT_GE(s.seeds[0].peak_ratio, s.seeds[0].first_ratio);
  EXPECT_TRUE(s.seeds[0].reached_post_peak);
  EXPECT_NEAR(s.failure_strain * s.seeds[0].peak_ratio, 1e8, 1e-6);
}

} // namespace
} // namespace fdem::calibration
