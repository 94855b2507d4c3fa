// Explicit dynamics of bonded DEs against physics: the axial wave speed of a chain,
// conservation of energy and momenta by a free vibrating block, the critical time step,
// objectivity of a whole cluster, and thread-count independence.
#include "lattices.hpp"

#include "shared/util/error.hpp"
#include "solver/dem/dem_model.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>

using namespace fdem;

namespace {

// Random translational and angular velocities with strains ~1e-4 (v ~ 1e-4 × wave speed).
void shake(DemModel& model, unsigned seed, double speed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  const double r = model.particles().radius.mean();
  for (Index p = 0; p < model.num_particles(); ++p) {
    model.set_velocity({p}, speed * Vec3(g(rng), g(rng), g(rng)));
    model.set_angular_velocity({p}, speed / r * Vec3(g(rng), g(rng), g(rng)));
  }
}

} // namespace

// A fixed–fixed chain started in its lowest axial mode oscillates at the exact discrete
// frequency ω = 2√(k/m) sin(π/(2(n+1))), which in the long-wave limit is c κ with
// c = √(E S l / m) (k = E S / l).
TEST(DemDynamics, AxialWaveSpeedInAChain) {
  const Index interior = 40;
  const auto c = test::chain(interior + 1, 1e-3);
  DemModel model(c.position, c.radius, c.pairs, test::default_parameters());
  model.add_boundary_condition(KinematicBC::fixed("ends", {0, interior + 1}));
  const double v0 = 0.01;
  model.set_velocity_field(select_all(model.num_particles()), [&](const Vec3& x) {
    const double l = 2e-3 * static_cast<double>(interior + 1);
    return Vec3(v0 * std::sin(std::numbers::pi * x.x() / l), 0, 0);
  });
  const BeamSection& s = model.beams().section.front();
  const double k = s.young * s.area / s.length, m = model.particles().mass[0];
  const double omega =
      2 * std::sqrt(k / m) * std::sin(std::numbers::pi / (2.0 * static_cast<double>(interior + 1)));
  const double dt = 0.5 * model.critical_time_step();
  // v_mid(t) = v0 cos(ωt): time its zero crossings over three periods.
  const Index mid = (interior + 1) / 2;
  std::vector<double> crossings;
  double prev = model.particles().velocity(mid, 0);
  while (crossings.size() < 6) {
    model.step(dt);
    const double v = model.particles().velocity(mid, 0);
    if ((v < 0) != (prev < 0)) crossings.push_back(model.time() - dt * v / (v - prev));
    prev = v;
  }
  const double period = (crossings.back() - crossings.front()) / 2.5;
  const double measured = 2 * std::numbers::pi / period;
  // Central difference: sin(ω̃Δt/2) = ωΔt/2.
  const double expected = 2.0 / dt * std::asin(0.5 * omega * dt);
  EXPECT_NEAR(measured, expected, 1e-4 * expected);
  const double kappa = std::numbers::pi / (2e-3 * static_cast<double>(interior + 1));
  const double c_theory = std::sqrt(s.young * s.area * s.length / m);
  // Lattice dispersion at this wavelength: 1 − sin(x)/x ≈ x²/6 = 2.4e-4.
  EXPECT_NEAR(measured / kappa, c_theory, 5e-4 * c_theory);
}

// An undamped bonded block with random translational and angular velocities: momenta are
// conserved to round-off; energy has no drift over 10⁴ steps at half the critical step
// (< 0.1 %). Its instantaneous error is the central difference's O((ωΔt)²) gap between
// K + E and the scheme's conserved modified energy, set in the first steps (random
// velocities excite the highest modes): it must shrink 4× when Δt halves.
TEST(DemDynamics, FreeBlockConservesEnergyAndMomenta) {
  const auto l = test::cubic(4, 4, 4, 2e-3, 0.1, 0.5, 21);
  DemParameters params = test::default_parameters();
  params.contact = true; // present but idle: no unbonded pair touches
  auto make = [&] {
    DemModel model(l.position, l.radius, l.pairs, params);
    shake(model, 5, 0.5);
    return model;
  };
  DemModel model = make();
  const double dt = 0.5 * model.critical_time_step();
  model.step(dt);
  const double e0 = model.energies().kinetic() + model.energies().elastic();
  const Vec3 p0 = model.linear_momentum();
  const Vec3 centre = model.particles().position.colwise().mean().transpose();
  const Vec3 l0 = model.angular_momentum(centre);
  double p_scale = 0.0, l_scale = 0.0;
  for (Index p = 0; p < model.num_particles(); ++p) {
    const ParticleState& st = model.particles();
    p_scale += st.mass[p] * st.velocity.row(p).norm();
    l_scale +=
        st.mass[p] * (st.position.row(p).transpose() - centre).norm() * st.velocity.row(p).norm() +
        st.inertia[p] * st.angular_velocity.row(p).norm();
  }
  const int steps = 10000, window = 1000, early = 2000;
  double mean_first = 0.0, mean_last = 0.0, worst_early = 0.0;
  for (int k = 1; k <= steps; ++k) {
    model.step(dt);
    const double r = model.energy_balance_residual();
    if (k <= window) mean_first += r / window;
    if (k > steps - window) mean_last += r / window;
    if (k <= early) worst_early = std::max(worst_early, std::abs(r));
  }
  EXPECT_GT(model.energies().elastic(), 0.1 * e0); // it really vibrates
  EXPECT_EQ(model.num_contacts(), 0);
  EXPECT_LT(std::abs(mean_last - mean_first), 1e-3 * e0);
  EXPECT_LT(worst_early, 0.1 * e0);
  EXPECT_LT((model.linear_momentum() - p0).norm(), 1e-13 * p_scale);
  EXPECT_LT((model.angular_momentum(centre) - l0).norm(), 1e-12 * l_scale);

  // Second order: the same physical time at Δt/2.
  DemModel fine = make();
  double worst_fine = 0.0;
  for (int k = 0; k <= 2 * early; ++k) {
    fine.step(0.5 * dt);
    worst_fine = std::max(worst_fine, std::abs(fine.energy_balance_residual()));
  }
  EXPECT_GT(worst_early / worst_fine, 3.0);
  EXPECT_LT(worst_early / worst_fine, 5.0);
}

// The estimate is a guaranteed-stable step (block Gershgorin bound), and not so
// conservative that twice it is still stable.
TEST(DemDynamics, CriticalStepIsStableAndTwiceItIsNot) {
  const auto l = test::cubic(4, 4, 3, 2e-3, 0.1, 0.5, 3);
  const DemParameters params = test::default_parameters();
  {
    DemModel model(l.position, l.radius, l.pairs, params);
    shake(model, 1, 0.5);
    const double dt = model.critical_time_step();
    model.step(dt);
    const double e0 = model.energies().kinetic() + model.energies().elastic();
    for (int k = 0; k < 2000; ++k) model.step(dt);
    // Bounded: the energy error of the central difference stays O(1) but does not grow.
    EXPECT_LT(std::abs(model.energy_balance_residual()), 0.5 * e0);
  }
  {
    DemModel model(l.position, l.radius, l.pairs, params);
    shake(model, 1, 0.5);
    const double dt = 2.0 * model.critical_time_step();
    EXPECT_THROW(
        {
          for (int k = 0; k < 2000; ++k) model.step(dt);
        },
        RuntimeError);
  }
}

// After DEs join a network (an event), the step examined around them alone, with the step
// of the network before, gives the step of the whole: the rows of the DEs that gained no
// pair are the rows they had.
TEST(DemDynamics, CriticalStepAroundNewDesCompletesTheStepBefore) {
  for (const double scale : {0.6, 1.0, 1.4}) {
    auto l = test::cubic(5, 5, 4, 2e-3, 0.1, 0.5, 11);
    const Index first_new = 5 * 5 * 2; // the upper two layers are new
    for (Index p = first_new; p < l.radius.size(); ++p) l.radius[p] *= scale;
    // Beams among the old DEs first, as the event's DE set lists them.
    const auto [old_pairs, all_pairs] = test::old_beams_first(l.pairs, first_new);
    DemParameters params = test::default_parameters();
    params.contact = true;
    const DemModel before(l.position.topRows(first_new), l.radius.head(first_new), old_pairs,
                          params);
    const DemModel after(l.position, l.radius, all_pairs, params);
    const double whole = after.critical_time_step();
    const double around = after.critical_time_step(first_new);
    EXPECT_NEAR(std::min(before.critical_time_step(), around), whole, 1e-12 * whole) << scale;
    EXPECT_GE(around, whole * (1.0 - 1e-12));
    EXPECT_EQ(after.critical_time_step(after.num_particles()),
              std::numeric_limits<double>::infinity());
  }
}

// A bonded cluster moved rigidly by large rotations about skew axes is unloaded.
TEST(DemDynamics, RigidlyMovedClusterCarriesNoLoad) {
  const auto l = test::cubic(3, 3, 3, 2e-3, 0.1, 0.7, 8);
  for (double angle :
       {0.5 * std::numbers::pi, std::numbers::pi, 170.0 / 180.0 * std::numbers::pi}) {
    DemModel model(l.position, l.radius, l.pairs, test::default_parameters());
    const Quat rot = quat_from_rotation_vector(angle * Vec3(1, -2, 0.5).normalized());
    MatX3d x(l.position.rows(), 3);
    for (Index p = 0; p < x.rows(); ++p)
      x.row(p) = (rot * l.position.row(p).transpose() + Vec3(1.0, 2.0, -3.0)).transpose();
    model.set_configuration(x, std::vector<Quat>(x.rows(), rot));
    model.compute_forces();
    const BeamSection& s = model.beams().section.front();
    const double f_scale = s.young * s.area; // force at unit strain
    EXPECT_LT(model.particles().force.cwiseAbs().maxCoeff(), 1e-12 * f_scale);
    EXPECT_LT(model.particles().torque.cwiseAbs().maxCoeff(), 1e-12 * f_scale * s.length);
    EXPECT_LT(model.energies().beam_elastic, 1e-24 * f_scale * s.length);
  }
}

// Breakage, contact, friction and damping, on enough DEs and beams for several blocks per
// thread: 1 and 2 threads give bitwise the same state and energies.
TEST(DemDynamics, OneAndTwoThreadsAreBitwiseIdentical) {
  const auto l = test::cubic(13, 13, 13, 2e-3, 0.1, 0.3, 17);
  DemParameters params = test::default_parameters();
  params.failure = FailureCriterion::axial_strain(2e-4);
  params.local_damping = 0.05;
  params.contact = true;
  params.contact_law.restitution = 0.5; // linear, stiffness from the beams
  params.contact_law.friction = 0.3;
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    DemModel model(l.position, l.radius, l.pairs, params);
    const Vec3 lo = l.position.colwise().minCoeff().transpose();
    const Vec3 hi = l.position.colwise().maxCoeff().transpose();
    model.add_boundary_condition(
        KinematicBC("left", select_near_plane(model.particles().reference, lo, Vec3::UnitX(), 1e-3))
            .velocity(0, TimeFunction::constant(-2.0)));
    model.add_boundary_condition(KinematicBC("right", select_near_plane(model.particles().reference,
                                                                        hi, Vec3::UnitX(), 1e-3))
                                     .velocity(0, TimeFunction::constant(2.0)));
    shake(model, 9, 0.5);
    const double dt = 0.5 * model.critical_time_step();
    for (int k = 0; k < 60; ++k) model.step(dt);
    return model;
  };
  const int saved = omp_get_max_threads();
  const DemModel one = run(1);
  const DemModel two = run(2);
  omp_set_num_threads(saved);
  ASSERT_GT(one.num_broken_beams(), 0);
  ASSERT_GT(one.num_contact_candidates(), 0);
  auto same = [](const MatX3d& a, const MatX3d& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
  };
  const ParticleState &a = one.particles(), &b = two.particles();
  EXPECT_TRUE(same(a.position, b.position));
  EXPECT_TRUE(same(a.velocity, b.velocity));
  EXPECT_TRUE(same(a.angular_velocity, b.angular_velocity));
  EXPECT_TRUE(same(a.force, b.force));
  EXPECT_TRUE(same(a.torque, b.torque));
  EXPECT_EQ(
      std::memcmp(a.orientation.data(), b.orientation.data(), sizeof(Quat) * a.orientation.size()),
      0);
  EXPECT_EQ(one.beams().broken, two.beams().broken);
  EXPECT_EQ(std::memcmp(&one.energies(), &two.energies(), sizeof(DemEnergies)), 0);
}
