// Energy and momentum: boundary and load work equal kinetic + strain energy
// (the scheme's exact discrete identity for a constant step, O(ΔΔt) with a
// varying one; checked to 0.1 %), free vibration conserves energy, and
// with no external load the momentum of random initial velocities is conserved.

#include "solver/fem/central_difference.hpp"
#include "solver/fem/deactivation.hpp"
#include "solver/fem/fem_history.hpp"
#include "tests/solver/fem/fem_test_meshes.hpp"
#include "tests/solver/fem/fem_test_support.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

namespace fdem {
namespace {

const Vec3 block_lo(0.0, 0.0, 0.0), block_hi(0.04, 0.02, 0.03);
const std::array<Index, 3> block_n{4, 2, 3};

VolumeMesh distorted_block(ElementType type) {
  VolumeMesh mesh = make_box(block_lo, block_hi, block_n, type);
  test::distort_interior(mesh, block_lo, block_hi, block_n, 0.25, 21);
  return mesh;
}

const ElasticMaterial steel = elastic_material(210e9, 0.3, 7850.0);

// Everything at once: a clamped face, a symmetry plane, a shear velocity ramp
// on the top face, a sinusoidal displacement of a geometric selection, and a
// nodal load.
FemModel loaded_block(ElementType type) {
  const double period = 2e-5;
  return make_fem_model(
      distorted_block(type), steel,
      {BoundaryCondition::fixed("clamp", NodeSelector::named("zmin")),
       BoundaryCondition::symmetry("sym", NodeSelector::named("ymin"), 1),
       BoundaryCondition::velocity("shear", NodeSelector::named("zmax"), {true, false, false},
                                   TimeFunction::ramp(0.0, 5e-6, 0.0, 0.5)),
       BoundaryCondition::displacement(
           "push", NodeSelector::in_box(Box3{Vec3(0.04, 0.0, 0.005), Vec3(0.04, 0.02, 0.025)}),
           {true, false, false}, TimeFunction::sinusoid(2e-6, period))},
      {},
      {NodalLoad{"pull", NodeSelector::named("ymax"), Vec3(0.0, 2e3, 0.0),
                 TimeFunction::ramp(0.0, 1e-5, 0.0, 1.0)}});
}

class EnergyBalance : public ::testing::TestWithParam<ElementType> {};

TEST_P(EnergyBalance, WorkEqualsKineticPlusStrainEnergyAtConstantStep) {
  const FemModel model = loaded_block(GetParam());
  FemState s = make_state(model);
  const double dt = 0.9 * critical_time_step(model, s);
  double worst = 0.0;
  for (int n = 0; n < 600; ++n) {
    step(model, s, dt);
    if (n > 0) worst = std::max(worst, test::relative_residual(s.energy));
  }
  // Something happened: work and energy are far from zero.
  EXPECT_GT(s.energy.kinetic + s.energy.strain, 1e-6);
  EXPECT_GT(std::abs(s.energy.external_work), 1e-6);
  EXPECT_GT(s.energy.strain, 0.0);
  EXPECT_LT(worst, 1e-10);
}

TEST_P(EnergyBalance, WorkEqualsEnergyWithin0p1PercentAtVaryingStep) {
  const FemModel model = loaded_block(GetParam());
  FemState s = make_state(model);
  const double dt0 = critical_time_step(model, s);
  double worst = 0.0;
  for (int n = 0; n < 600; ++n) {
    // A slowly varying step between 0.6 and 0.9 of the critical one.
    const double dt = dt0 * (0.75 + 0.15 * std::sin(2.0 * std::numbers::pi * n / 300.0));
    step(model, s, dt);
    if (n > 0) worst = std::max(worst, test::relative_residual(s.energy));
  }
  EXPECT_GT(s.energy.kinetic + s.energy.strain, 1e-6);
  EXPECT_LT(worst, 1e-3);
}

TEST_P(EnergyBalance, BalanceHoldsAcrossElementDeactivation) {
  const FemModel model = loaded_block(GetParam());
  FemState s = make_state(model);
  const double dt = 0.9 * critical_time_step(model, s);
  for (int n = 0; n < 300; ++n) step(model, s, dt);
  // Elements at the clamped face, at the pushed face and inside.
  std::vector<Index> doomed;
  for (Index e = 0; e < model.num_elements(); e += 3) doomed.push_back(e);
  const RemovedShare removed = deactivate_elements(model, s, doomed);
  ASSERT_GT(removed.elements, 0);
  EXPECT_NE(removed.energy, 0.0);
  double worst = 0.0;
  for (int n = 0; n < 300; ++n) {
    step(model, s, dt);
    worst = std::max(worst, test::relative_residual(s.energy));
  }
  EXPECT_LT(worst, 1e-10);
}

TEST_P(EnergyBalance, FreeVibrationConservesEnergy) {
  // Clamped at one end, released from an initial velocity profile.
  const FemModel model =
      make_fem_model(distorted_block(GetParam()), steel,
                     {BoundaryCondition::fixed("clamp", NodeSelector::named("xmin"))});
  FemState s = make_state(model);
  for (Index i = 0; i < model.num_nodes(); ++i) {
    const double x = model.mesh.nodes(i, 0) / block_hi.x();
    s.v.row(i) = Eigen::RowVector3d(0.1 * x, -0.3 * x * x, 0.2 * std::sin(3.0 * x));
  }
  initialize_state(model, s);
  const double dt = 0.95 * critical_time_step(model, s);
  step(model, s, dt);
  const double e0 = s.energy.kinetic + s.energy.strain;
  double min_strain_share = 1.0, max_strain_share = 0.0, worst = 0.0;
  for (int n = 0; n < 800; ++n) {
    step(model, s, dt);
    const double e = s.energy.kinetic + s.energy.strain;
    worst = std::max(worst, std::abs(e - e0) / e0);
    min_strain_share = std::min(min_strain_share, s.energy.strain / e);
    max_strain_share = std::max(max_strain_share, s.energy.strain / e);
  }
  EXPECT_NEAR(s.energy.external_work, 0.0, 1e-12 * e0); // fixed supports do no work
  EXPECT_LT(worst, 1e-11);
  // It did vibrate: energy went back and forth between kinetic and strain.
  EXPECT_LT(min_strain_share, 0.2);
  EXPECT_GT(max_strain_share, 0.8);
}

TEST_P(EnergyBalance, MomentumIsConservedWithoutExternalLoad) {
  const FemModel model = make_fem_model(distorted_block(GetParam()), steel);
  FemState s = make_state(model);
  std::mt19937 rng(99);
  std::normal_distribution<double> d;
  for (Index i = 0; i < s.v.size(); ++i) s.v.data()[i] = d(rng);
  initialize_state(model, s);
  const double dt = 0.9 * critical_time_step(model, s);
  step(model, s, dt);
  const Vec3 p0 = momentum_half_step(s);
  double scale = 0.0;
  for (Index i = 0; i < model.num_nodes(); ++i) scale += s.mass[i] * s.v_half.row(i).norm();
  ASSERT_GT(p0.norm(), 1e-3 * scale); // random velocities carry a net momentum
  for (int n = 0; n < 500; ++n) {
    step(model, s, dt);
    ASSERT_LT((momentum_half_step(s) - p0).norm(), 1e-13 * scale) << "step " << n;
  }
  EXPECT_LT((momentum(s) - p0).norm(), 1e-13 * scale);
  EXPECT_GT(s.energy.strain, 0.0);
}

TEST_P(EnergyBalance, ReactionsBalanceAStaticallyLoadedBlock) {
  // A slowly ramped load on the free end, clamped end: once the ramp is over
  // and the oscillation is small, the reaction equals minus the load.
  const FemModel model =
      make_fem_model(distorted_block(GetParam()), steel,
                     {BoundaryCondition::fixed("clamp", NodeSelector::named("xmin"))}, {},
                     {NodalLoad{"tip", NodeSelector::named("xmax"), Vec3(1e4, 0.0, 0.0),
                                TimeFunction::ramp(0.0, 4e-4, 0.0, 1.0)}});
  FemState s = make_state(model);
  const double dt = 0.9 * critical_time_step(model, s);
  FemHistory history;
  history.record(model, s); // nothing yet
  EXPECT_EQ(history.size(), 0u);
  while (s.time < 6e-4) {
    step(model, s, dt);
    history.record(model, s);
  }
  ASSERT_EQ(history.reaction_names, std::vector<std::string>{"clamp"});
  ASSERT_EQ(history.reaction[0].size(), history.size());
  EXPECT_EQ(history.time.front(), 0.0);
  Vec3 mean = Vec3::Zero();
  int count = 0;
  for (std::size_t k = 0; k < history.size(); ++k) {
    if (k > 0) {
      ASSERT_NEAR(history.time[k] - history.time[k - 1], dt, 1e-9 * dt);
    }
    if (history.time[k] > 4e-4) {
      mean += history.reaction[0][k];
      ++count;
    }
  }
  mean /= count;
  EXPECT_LT((mean + Vec3(1e4, 0.0, 0.0)).norm(), 0.02 * 1e4);
}

INSTANTIATE_TEST_SUITE_P(H8AndT4, EnergyBalance,
                         ::testing::Values(ElementType::H8, ElementType::T4),
                         [](const auto& param_info) {
                           return std::string(param_info.param == ElementType::H8 ? "H8" : "T4");
                         });

} // namespace
} // namespace fdem
