// Beam failure: the axial-strain law (eq. 47/49) and the beam-stress law, breaking exactly
// past their thresholds, broken beams carrying nothing, and the energy they held counted
// as dissipated so that a block pulled to fracture still balances its energy.
#include "lattices.hpp"

#include "shared/util/error.hpp"
#include "solver/dem/dem_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace fdem;

TEST(DemFailure, CriteriaAreSelectableByName) {
  EXPECT_EQ(FailureCriterion::from_name("axial_strain", 0.01).kind(),
            FailureCriterion::Kind::axial_strain);
  EXPECT_EQ(FailureCriterion::from_name("beam_stress", 1e8).kind(),
            FailureCriterion::Kind::beam_stress);
  EXPECT_EQ(FailureCriterion::from_name("none", 0.0).kind(), FailureCriterion::Kind::none);
  EXPECT_THROW(FailureCriterion::from_name("von_mises", 1.0), InputError);
  EXPECT_THROW(FailureCriterion::from_name("axial_strain", 0.0), InputError);
  EXPECT_THROW(FailureCriterion::from_name("beam_stress", -5.0), InputError);
  // The threshold is strict, as in eq. 47: (l − l0)/l0 > ε.
  const FailureCriterion c = FailureCriterion::axial_strain(0.01);
  BeamLoad load;
  load.axial_strain = 0.01;
  EXPECT_FALSE(c.breaks(load));
  load.axial_strain = std::nextafter(0.01, 1.0);
  EXPECT_TRUE(c.breaks(load));
  // σ = N/S + max|M| r/I.
  load = BeamLoad{0.0, 2.0, 3.0, 5.0, 7.0, 0.5, 0.25, 0.1};
  EXPECT_DOUBLE_EQ(max_tensile_stress(load), 2.0 / 0.5 + 5.0 * 0.1 / 0.25);
}

// A single beam pulled at constant speed breaks at the first step whose strain exceeds
// ε_f (eq. 47), and the energy it held at that instant becomes dissipated energy.
TEST(DemFailure, PulledBeamBreaksPastTheThresholdStrain) {
  const auto c = test::chain(1, 1e-3);
  DemParameters params = test::default_parameters();
  const double eps_f = 0.01;
  params.failure = FailureCriterion::axial_strain(eps_f);
  DemModel model(c.position, c.radius, c.pairs, params);
  model.add_boundary_condition(KinematicBC::fixed("left", {0}));
  const double speed = 0.02;
  model.add_boundary_condition(
      KinematicBC("right", {1}).velocity(0, TimeFunction::constant(speed)));
  const BeamStiffness k = model.beams().stiffness.front();
  const double dt = 0.5 * model.critical_time_step();
  auto strain = [&] {
    const ParticleState& st = model.particles();
    return ((st.position.row(1) - st.position.row(0)).norm() - k.length) / k.length;
  };
  double before = strain();
  while (model.num_broken_beams() == 0) {
    before = strain();
    model.step(dt);
    if (model.num_broken_beams() == 0) {
      // Intact: the clamp holds the beam force exactly (the particle does not move).
      EXPECT_NEAR(model.reaction(0).x(), -k.axial * strain() * k.length,
                  1e-9 * k.axial * k.length * eps_f);
    }
    ASSERT_LT(model.step_count(), 100000);
  }
  const double at_break = strain();
  EXPECT_LE(before, eps_f);
  EXPECT_GT(at_break, eps_f);
  EXPECT_LT(at_break - eps_f, speed * dt / k.length * 1.000001); // within one step
  // Dissipated: the energy held, plus the half step of work Δt/2 f·v the beam force (which
  // resists the pull: f·v = −N V) no longer does because it drops to zero within the step.
  const double held = 0.5 * k.axial * std::pow(at_break * k.length, 2);
  const double half_step = -0.5 * dt * speed * k.axial * at_break * k.length;
  EXPECT_NEAR(model.energies().dissipated_breakage, held + half_step, 1e-12 * held);
  EXPECT_LT(std::abs(half_step), 1e-3 * held);
  EXPECT_EQ(model.energies().beam_elastic, 0.0);
  // Both ends prescribed: no dynamics, the work of the reactions is exactly what the
  // beam took in and then released.
  EXPECT_NEAR(model.energy_balance_residual(), 0.0, 1e-9 * held);
  // Broken beams carry nothing: stretching further loads nothing.
  for (int s = 0; s < 10; ++s) model.step(dt);
  EXPECT_EQ(model.particles().force.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(model.reaction(0).norm(), 0.0);
}

// The beam-stress law on a beam bent by a slowly growing tip force: it breaks when
// N/S + max|M| r_b/I first exceeds σ_max, and at that point the clamp moment is F l.
TEST(DemFailure, BentBeamBreaksAtTheMaxTensileStress) {
  const auto c = test::chain(1, 1e-3);
  DemParameters params = test::default_parameters();
  params.local_damping = 0.8; // quasi-static
  DemModel probe(c.position, c.radius, c.pairs, params);
  const BeamSection s = probe.beams().section.front();
  const double f_max = 4.0;
  const double sigma_max = 0.5 * f_max * s.length * s.radius / s.inertia;
  params.failure = FailureCriterion::beam_stress(sigma_max);
  DemModel model(c.position, c.radius, c.pairs, params);
  model.add_boundary_condition(KinematicBC::fixed("clamp", {0}));
  const double dt = 0.5 * model.critical_time_step();
  const double ramp = 20000 * dt;
  model.add_load(
      LoadBC{"tip", {1}, Vec3(0, f_max, 0), Vec3::Zero(), TimeFunction::ramp(0.0, ramp, 0.0, 1.0)});
  auto stress = [&](const BeamResponse& r) {
    BeamLoad load{r.elongation / s.length,  r.axial_force, r.moment_i.norm(), r.moment_j.norm(),
                  std::abs(r.twist_moment), s.area,        s.inertia,         s.radius};
    return max_tensile_stress(load);
  };
  double before = 0.0;
  while (model.num_broken_beams() == 0) {
    before = stress(model.beam_response(0));
    model.step(dt);
    ASSERT_LT(model.time(), ramp);
  }
  const ParticleState& st = model.particles();
  const BeamResponse at_break = fdem::beam_response(
      model.beams().stiffness[0], model.beams().ends[0], st.position.row(0).transpose(),
      st.orientation[0], st.position.row(1).transpose(), st.orientation[1]);
  EXPECT_LE(before, sigma_max);
  EXPECT_GT(stress(at_break), sigma_max);
  EXPECT_NEAR(stress(at_break), sigma_max, 1e-3 * sigma_max);
  // Static bending of the cantilever: the moment at the clamp is F l at that load.
  const double f_now = f_max * model.time() / ramp;
  EXPECT_NEAR(at_break.moment_i.norm(), f_now * s.length, 1e-2 * f_now * s.length);
  // Dissipated: the held energy plus Δt/2 f·v, negative while the load still bends the
  // beam further, and small in this quasi-static loading.
  EXPECT_LT(model.energies().dissipated_breakage, at_break.energy);
  EXPECT_GT(model.energies().dissipated_breakage, (1.0 - 1e-3) * at_break.energy);
}

// A block pulled apart at both ends until beams break: K + E + D − W stays balanced.
TEST(DemFailure, BlockPulledToFractureBalancesItsEnergy) {
  const auto l = test::cubic(8, 3, 3, 2e-3, 0.1, 0.5, 4);
  DemParameters params = test::default_parameters();
  params.failure = FailureCriterion::axial_strain(1e-3);
  params.contact = true;
  params.contact_law.restitution = 0.5;
  DemModel model(l.position, l.radius, l.pairs, params);
  const MatX3d& x0 = model.particles().reference;
  const double xmin = x0.col(0).minCoeff(), xmax = x0.col(0).maxCoeff();
  const double speed = 0.1;
  model.add_boundary_condition(
      KinematicBC("left", select_beyond_plane(x0, Vec3(xmin + 1e-3, 0, 0), -Vec3::UnitX()))
          .velocity(0, TimeFunction::constant(-speed)));
  model.add_boundary_condition(
      KinematicBC("right", select_beyond_plane(x0, Vec3(xmax - 1e-3, 0, 0), Vec3::UnitX()))
          .velocity(0, TimeFunction::constant(speed)));
  const double dt = 0.5 * model.critical_time_step();
  const double length = xmax - xmin;
  // Pull to three times the failure strain.
  const Index steps = static_cast<Index>(3e-3 * length / (2 * speed * dt));
  double worst = 0.0;
  for (Index k = 0; k < steps; ++k) {
    model.step(dt);
    worst = std::max(worst, std::abs(model.energy_balance_residual()));
  }
  const DemEnergies& e = model.energies();
  EXPECT_GT(model.num_broken_beams(), 10);
  EXPECT_GT(e.dissipated_breakage, 0.1 * e.work_boundary);
  EXPECT_GT(e.work_boundary, 0.0);
  EXPECT_LT(worst, 5e-3 * e.work_boundary);
}
