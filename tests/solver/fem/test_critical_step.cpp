// The critical step dt_crit = 2 / max_e ω_e (fem_model.hpp): it is a bound of
// the true limit 2/ω_max of the assembled mesh (power iteration), tight on a
// uniform brick mesh at ν = 0; the scheme is stable at it and unstable
// somewhat above the true limit. The classic L_e/c_d is reported as what it
// is: above the true limit on uniform meshes with ν > 0.

#include "solver/fem/central_difference.hpp"
#include "solver/fem/deactivation.hpp"
#include "tests/solver/fem/fem_test_meshes.hpp"
#include "tests/solver/fem/fem_test_support.hpp"

#include <gtest/gtest.h>

namespace fdem {
namespace {

// Free vibration from `mode` with step dt; returns max |u| over the run
// divided by max |u| at the start.
double growth(const FemModel& model, const MatX3d& mode, double dt, int steps) {
  FemState s = make_state(model);
  s.u = mode;
  initialize_state(model, s);
  const double u0 = s.u.cwiseAbs().maxCoeff();
  double u_max = u0;
  for (int n = 0; n < steps && u_max < 1e6 * u0; ++n) {
    step(model, s, dt);
    u_max = std::max(u_max, s.u.cwiseAbs().maxCoeff());
  }
  return u_max / u0;
}

struct Case {
  const char* name;
  ElementType type;
  double poisson;
  double distortion;
  double tight_at_least; // dt_crit / dt_true measured minus a margin
};

class CriticalStep : public ::testing::TestWithParam<Case> {};

TEST_P(CriticalStep, BoundsTheTrueLimitAndSeparatesStableFromUnstable) {
  const Case c = GetParam();
  const Vec3 lo(0, 0, 0), hi(0.03, 0.02, 0.02);
  const std::array<Index, 3> n{3, 2, 2};
  VolumeMesh mesh = make_box(lo, hi, n, c.type);
  if (c.distortion > 0) test::distort_interior(mesh, lo, hi, n, c.distortion, 17);
  const FemModel model = make_fem_model(mesh, elastic_material(100e9, c.poisson, 5000.0));
  const FemState s0 = make_state(model);
  MatX3d mode;
  const double omega = test::power_iteration_omega(model, s0, 3000, &mode);
  const double dt_true = 2.0 / omega;
  const double dt_crit = critical_time_step(model, s0);
  // A bound: never above the true limit (power iteration converges from below,
  // so its limit is, if anything, slightly too long) ...
  EXPECT_LE(dt_crit, dt_true * (1.0 + 1e-9));
  // ... and not uselessly pessimistic (measured 1.00, 0.78, 0.78, 0.74, 0.65).
  EXPECT_GT(dt_crit, c.tight_at_least * dt_true);

  // Stable at the bound (and at the true limit's 0.98) for many periods of the
  // highest mode; unstable 2 % above the true limit.
  EXPECT_LT(growth(model, mode, dt_crit, 2000), 2.0);
  EXPECT_LT(growth(model, mode, 0.98 * dt_true, 2000), 2.0);
  EXPECT_GT(growth(model, mode, 1.02 * dt_true, 2000), 1e6);
}

INSTANTIATE_TEST_SUITE_P(
    Meshes, CriticalStep,
    ::testing::Values(Case{"H8_uniform_nu0", ElementType::H8, 0.0, 0.0, 0.99},
                      Case{"H8_uniform_nu03", ElementType::H8, 0.3, 0.0, 0.75},
                      Case{"H8_distorted_nu03", ElementType::H8, 0.3, 0.25, 0.74},
                      Case{"T4_uniform_nu03", ElementType::T4, 0.3, 0.0, 0.70},
                      Case{"T4_distorted_nu045", ElementType::T4, 0.45, 0.25, 0.60}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(CriticalStepBound, TightForUniformBricksWithoutPoissonEffect) {
  // ν = 0, cubes: the highest mesh mode is the 1D one, ω = 2 c / h.
  const double h = 0.01;
  const FemModel model =
      make_fem_model(make_box(Vec3::Zero(), Vec3(4 * h, 3 * h, 3 * h), {4, 3, 3}, ElementType::H8),
                     elastic_material(100e9, 0.0, 5000.0));
  const double dt_crit = critical_time_step(model, make_state(model));
  EXPECT_NEAR(dt_crit, h / std::sqrt(100e9 / 5000.0), 1e-12 * h);
  EXPECT_NEAR(wave_speed_time_step(model), dt_crit, 1e-12 * h);
}

TEST(CriticalStepBound, ClassicWaveSpeedEstimateOvershootsForFullyIntegratedH8) {
  // Why the bound is not L_e/c_d: at ν = 0.3 the true limit of a uniform H8
  // mesh is below it (the scheme would blow up at the classic estimate).
  const FemModel model =
      make_fem_model(make_box(Vec3::Zero(), Vec3(0.03, 0.03, 0.03), {3, 3, 3}, ElementType::H8),
                     elastic_material(100e9, 0.3, 5000.0));
  const FemState s = make_state(model);
  const double dt_true = 2.0 / test::power_iteration_omega(model, s, 3000);
  EXPECT_LT(dt_true, 0.99 * wave_speed_time_step(model));
  EXPECT_LE(critical_time_step(model, s), dt_true * (1.0 + 1e-9));
}

TEST(CriticalStepBound, StaysABoundAfterDeactivation) {
  // Removing all but one element around a node leaves a near-free element,
  // whose frequency the element bound covers.
  const FemModel model =
      make_fem_model(make_box(Vec3::Zero(), Vec3(0.03, 0.03, 0.03), {3, 3, 3}, ElementType::H8),
                     elastic_material(100e9, 0.3, 5000.0));
  FemState s = make_state(model);
  std::vector<Index> doomed;
  for (Index e = 0; e < model.num_elements(); ++e)
    if (e != 13 && e % 2 == 0) doomed.push_back(e);
  deactivate_elements(model, s, doomed);
  const double dt_true = 2.0 / test::power_iteration_omega(model, s, 3000);
  EXPECT_LE(critical_time_step(model, s), dt_true * (1.0 + 1e-9));
}

} // namespace
} // namespace fdem
