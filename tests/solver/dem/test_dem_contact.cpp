// Contact between unbonded DEs: restitution of head-on impacts (linear and Hertz), Coulomb
// friction in an oblique impact, load transfer across a crack under compression, and two
// bonded fragments colliding without interpenetrating.
#include "lattices.hpp"

#include "shared/util/error.hpp"
#include "solver/dem/dem_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace fdem;

namespace {

constexpr double kRadius = 1e-3;

// Two unbonded spheres on the x axis, a gap apart, approaching at relative speed v_n
// (and sliding at v_t along y).
DemModel two_spheres(const ContactLaw& law, double v_n, double v_t) {
  MatX3d x(2, 3);
  x << 0, 0, 0, 2 * kRadius + 1e-5, 0, 0;
  DemParameters params = test::default_parameters();
  params.contact = true;
  params.contact_law = law;
  DemModel model(x, Eigen::VectorXd::Constant(2, kRadius), MatX2i(0, 2), params);
  model.set_velocity({0}, Vec3(0.5 * v_n, 0.5 * v_t, 0));
  model.set_velocity({1}, Vec3(-0.5 * v_n, -0.5 * v_t, 0));
  return model;
}

struct Impact {
  Vec3 dv0, dv1;      // velocity changes of the two spheres
  double max_overlap; // over the impact
  double rebound;     // normal separation speed after / approach speed before
};

Impact collide(DemModel& model, double dt) {
  const Vec3 v0 = model.particles().velocity.row(0).transpose();
  const Vec3 v1 = model.particles().velocity.row(1).transpose();
  const double approach = (v0 - v1).x();
  Impact out{};
  bool touched = false;
  for (int k = 0; k < 100000; ++k) {
    model.step(dt);
    const ParticleState& st = model.particles();
    const double dist = (st.position.row(1) - st.position.row(0)).norm();
    out.max_overlap = std::max(out.max_overlap, 2 * kRadius - dist);
    if (model.num_contacts() > 0) touched = true;
    if (touched && model.num_contacts() == 0) break;
  }
  EXPECT_TRUE(touched);
  const ParticleState& st = model.particles();
  out.dv0 = st.velocity.row(0).transpose() - v0;
  out.dv1 = st.velocity.row(1).transpose() - v1;
  out.rebound = (st.velocity(1, 0) - st.velocity(0, 0)) / approach;
  return out;
}

} // namespace

TEST(DemContact, RestitutionCalibrationRoundTrips) {
  for (auto normal : {ContactLaw::Normal::linear, ContactLaw::Normal::hertz}) {
    double previous = 0.0;
    for (double e : {0.9, 0.5, 0.1}) {
      const double zeta = damping_ratio_for_restitution(normal, e);
      EXPECT_GT(zeta, previous); // more damping for less rebound
      previous = zeta;
      EXPECT_NEAR(restitution_for_damping_ratio(normal, zeta), e, 1e-6);
    }
    EXPECT_EQ(damping_ratio_for_restitution(normal, 1.0), 0.0);
  }
  // Without the clamp the linear dashpot has e = exp(−ζπ/√(1−ζ²)); the clamp only acts at
  // the very end of a weakly damped impact.
  const double zeta = 0.02;
  EXPECT_NEAR(restitution_for_damping_ratio(ContactLaw::Normal::linear, zeta),
              std::exp(-zeta * std::numbers::pi / std::sqrt(1 - zeta * zeta)), 2e-3);
  EXPECT_THROW(ContactLaw::linear(1e5, 1.5), InputError);
  EXPECT_THROW(ContactLaw::linear(-1.0, 0.5), InputError);
  EXPECT_THROW(ContactLaw::hertz(0.0, 0.3, 0.5), InputError);
  EXPECT_THROW(ContactLaw::linear(1e5, 0.5, -0.1), InputError);
  EXPECT_THROW(ContactLaw::normal_from_name("spring"), InputError);
}

// Head-on impacts: rebound at the set restitution (± 2 %), overlap below the undamped
// elastic bound, momentum to round-off, and the lost kinetic energy found as dissipation.
TEST(DemContact, HeadOnImpactGivesTheSetRestitution) {
  const double v = 1.0;
  const double m = 7800.0 * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);
  const double m_eff = 0.5 * m, r_eff = 0.5 * kRadius;
  struct Case {
    ContactLaw law;
    double duration, bound;
  };
  const double k = 2e6;
  const double e_star = 2e11 / (2 * (1 - 0.09));
  const double k_h = 4.0 / 3.0 * e_star * std::sqrt(r_eff);
  for (const Case& c : {Case{ContactLaw::linear(k, 0.5), std::numbers::pi * std::sqrt(m_eff / k),
                             v * std::sqrt(m_eff / k)},
                        Case{ContactLaw::linear(k, 0.9), std::numbers::pi * std::sqrt(m_eff / k),
                             v * std::sqrt(m_eff / k)},
                        Case{ContactLaw::hertz(2e11, 0.3, 0.7),
                             3.2 * std::pow(m_eff * m_eff / (k_h * k_h * v), 0.2),
                             std::pow(1.25 * m_eff * v * v / k_h, 0.4)}}) {
    DemModel model = two_spheres(c.law, v, 0.0);
    const double ke0 = 0.5 * m * v * v * 0.5; // two spheres at v/2
    const Impact hit = collide(model, c.duration / 400);
    EXPECT_NEAR(hit.rebound, c.law.restitution, 0.02 * c.law.restitution) << c.law.describe();
    EXPECT_LT(hit.max_overlap, c.bound);
    EXPECT_GT(hit.max_overlap, 0.3 * c.bound);
    EXPECT_LT((m * (hit.dv0 + hit.dv1)).norm(), 1e-14 * m * v);
    const DemEnergies& e = model.energies();
    EXPECT_NEAR(e.kinetic() + e.dissipated_contact, ke0, 1e-3 * ke0);
    EXPECT_NEAR(e.dissipated_contact, ke0 * (1 - c.law.restitution * c.law.restitution),
                0.03 * ke0);
  }
}

// Oblique impact with Coulomb friction, sliding throughout: the tangential impulse is μ
// times the normal one (both summed in the current contact frame), the spin it gives
// conserves angular momentum, and friction only dissipates.
TEST(DemContact, SlidingImpactObeysCoulomb) {
  const double mu = 0.2, v_n = 1.0, v_t = 5.0;
  const double m = 7800.0 * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);
  const double k = 2e6;
  DemModel model = two_spheres(ContactLaw::linear(k, 0.6, mu), v_n, v_t);
  const Vec3 l0 = model.angular_momentum();
  const double ke0 = model.particles().mass.sum() * 0.125 * (v_n * v_n + v_t * v_t);
  const double dt = std::numbers::pi * std::sqrt(0.5 * m / k) / 400;
  double normal_impulse = 0.0, tangential_impulse = 0.0;
  bool touched = false;
  for (int step = 0; step < 100000; ++step) {
    model.step(dt);
    if (model.num_contacts() == 0) {
      if (touched) break;
      continue;
    }
    touched = true;
    const ParticleState& st = model.particles();
    const Vec3 n = (st.position.row(1) - st.position.row(0)).transpose().normalized();
    const Vec3 f = st.force.row(0).transpose(); // contact force on sphere 0
    normal_impulse += std::abs(f.dot(n)) * dt;
    tangential_impulse += (f - f.dot(n) * n).norm() * dt;
  }
  ASSERT_TRUE(touched);
  EXPECT_NEAR(tangential_impulse, mu * normal_impulse, 1e-6 * mu * normal_impulse);
  EXPECT_GT(model.particles().angular_velocity.row(0).norm(), 0.0);
  EXPECT_LT((model.angular_momentum() - l0).norm(), 1e-12 * l0.norm());
  const DemEnergies& e = model.energies();
  EXPECT_GT(e.dissipated_contact, 0.0);
  EXPECT_NEAR(e.kinetic() + e.dissipated_contact, ke0, 1e-3 * ke0);
}

// Pair law: never attracts, and its dissipative part never generates energy.
TEST(DemContact, PairLawRepelsOnlyAndDissipates) {
  const ContactModel model(ContactLaw::linear(1e6, 0.3, 0.4));
  ContactPairInput in;
  in.x_i = Vec3::Zero();
  in.r_i = in.r_j = kRadius;
  in.m_i = in.m_j = 1e-4;
  in.inertia_i = in.inertia_j = 0.4e-4 * kRadius * kRadius;
  in.touch_distance = 2 * kRadius;
  in.dt = 1e-8;
  std::mt19937 rng(2);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 200; ++trial) {
    in.x_j = Vec3(2 * kRadius * (1 - 0.01 * std::abs(g(rng))), 1e-5 * g(rng), 1e-5 * g(rng));
    in.v_i = Vec3(g(rng), g(rng), g(rng));
    in.v_j = Vec3(g(rng), g(rng), g(rng));
    in.w_i = 1e3 * Vec3(g(rng), g(rng), g(rng));
    in.w_j = 1e3 * Vec3(g(rng), g(rng), g(rng));
    const ContactPairResult r = model.pair(in);
    ASSERT_TRUE(r.touching);
    const Vec3 n = (in.x_j - in.x_i).normalized();
    EXPECT_GE(r.normal_force, 0.0);
    EXPECT_LE(r.force_i.dot(n), 1e-12 * r.force_i.norm()); // pushes i away from j
    const Vec3 tangential = r.force_i - r.force_i.dot(n) * n;
    EXPECT_LE(tangential.norm(), 0.4 * r.normal_force * (1 + 1e-12));
    const double dissipative_power = r.dissipative_force_i.dot(in.v_i - in.v_j) +
                                     r.torque_i.dot(in.w_i) + r.torque_j.dot(in.w_j);
    EXPECT_LE(dissipative_power, 1e-12 * r.normal_force);
  }
}

// Without a single beam (a small DE region bonded with a fixed gap factor) the automatic
// contact stiffness is that of a beam between two touching spheres of the mean radius:
// the value the average over beams of such spheres gives.
TEST(DemContact, AutomaticStiffnessWithoutBeamsIsThatOfAMeanBeam) {
  const auto c = test::chain(2, kRadius); // equal spheres in contact, bonded
  DemParameters params = test::default_parameters();
  params.contact = true;
  const DemModel bonded(c.position, c.radius, c.pairs, params);
  const DemModel loose(c.position, c.radius, MatX2i(0, 2), params);
  EXPECT_EQ(loose.num_beams(), 0);
  EXPECT_NEAR(loose.contact_model().law().stiffness, bonded.contact_model().law().stiffness,
              1e-12 * bonded.contact_model().law().stiffness);
}

// A crack under compression: the contact carries the load across it. Chain 0–1–2 with the
// beam 1–2 broken; pushing 2 towards the clamped 0 by Δ compresses beam 0–1 by u and the
// contact by δ = Δ − u, with k_c δ = k_a u at rest.
TEST(DemContact, CompressionIsCarriedAcrossACrack) {
  const auto c = test::chain(2, kRadius);
  DemParameters params = test::default_parameters();
  params.contact = true;
  params.local_damping = 0.7;
  DemModel model(c.position, c.radius, c.pairs, params);
  model.break_beam(1);
  model.add_boundary_condition(KinematicBC::fixed("clamp", {0}));
  const double dt = 0.5 * model.critical_time_step();
  const double delta_total = 1e-3 * 2 * kRadius;
  model.add_boundary_condition(
      KinematicBC("push", {2})
          .displacement(0, TimeFunction::ramp(0.0, 4000 * dt, 0.0, -delta_total)));
  for (int k = 0; k < 12000; ++k) model.step(dt);
  const ParticleState& st = model.particles();
  const double overlap = 2 * kRadius - (st.position(2, 0) - st.position(1, 0));
  const double compression = 2 * kRadius - (st.position(1, 0) - st.position(0, 0));
  const double k_a = model.beams().stiffness[0].axial, k_c = model.contact_model().law().stiffness;
  EXPECT_NEAR(overlap + compression, delta_total, 1e-9 * delta_total);
  EXPECT_NEAR(overlap, delta_total * k_a / (k_a + k_c), 1e-3 * delta_total);
  EXPECT_NEAR(model.reaction(0).x(), k_a * compression, 1e-3 * k_a * compression);
  EXPECT_EQ(model.num_contacts(), 1);
}

// Two bonded blocks thrown at each other: no contact ever holds more than the whole kinetic
// energy, so no overlap exceeds √(2K/k); momentum is conserved to round-off.
TEST(DemContact, CollidingFragmentsDoNotInterpenetrate) {
  const double a = 2e-3;
  auto block = test::cubic(3, 3, 3, a, 0.05, 0.5, 12);
  const Index n = block.position.rows(), nb = block.pairs.rows();
  test::Lattice both;
  both.position.resize(2 * n, 3);
  both.position << block.position,
      (block.position.rowwise() + Eigen::RowVector3d(3 * a + 1e-4, 0.3 * a, 0));
  both.radius.resize(2 * n);
  both.radius << block.radius, block.radius;
  both.pairs.resize(2 * nb, 2);
  both.pairs << block.pairs, (block.pairs.array() + n).matrix();
  DemParameters params = test::default_parameters();
  params.contact = true;
  params.contact_law.restitution = 0.8;
  DemModel model(both.position, both.radius, both.pairs, params);
  std::vector<Index> first(n), second(n);
  for (Index p = 0; p < n; ++p) first[p] = p, second[p] = n + p;
  const double v = 2.0;
  model.set_velocity(first, Vec3(v, 0, 0));
  model.set_velocity(second, Vec3(-v, 0, 0));
  const double ke = model.particles().mass.sum() * 0.5 * v * v;
  const double k_c = model.contact_model().law().stiffness;
  const double bound = std::sqrt(2 * ke / k_c);
  const Vec3 p0 = model.linear_momentum();
  const double dt = 0.5 * model.critical_time_step();
  double worst = 0.0;
  bool touched = false;
  for (int k = 0; k < 3000; ++k) {
    model.step(dt);
    touched = touched || model.num_contacts() > 0;
    const ParticleState& st = model.particles();
    for (Index p = 0; p < n; ++p)
      for (Index q = n; q < 2 * n; ++q)
        worst = std::max(worst, st.radius[p] + st.radius[q] -
                                    (st.position.row(q) - st.position.row(p)).norm());
  }
  EXPECT_TRUE(touched);
  EXPECT_GT(worst, 0.0);
  EXPECT_LT(worst, bound);
  EXPECT_LT((model.linear_momentum() - p0).norm(), 1e-13 * model.particles().mass.sum() * v);
  // After the impact the blocks move apart.
  const ParticleState& st = model.particles();
  double v_first = 0.0, v_second = 0.0;
  for (Index p = 0; p < n; ++p)
    v_first += st.velocity(p, 0) / n, v_second += st.velocity(n + p, 0) / n;
  EXPECT_LT(v_first, 0.0);
  EXPECT_GT(v_second, 0.0);
}

// The step estimate counts unbonded pairs within contact range: for one undamped linear
// contact between equal spheres it is exactly 2/ω with ω² = k/m* = 2k/m; the dashpot lowers
// it by √(1+ζ²) − ζ.
TEST(DemContact, CriticalStepCountsContacts) {
  const double k = 2e6;
  const double m = 7800.0 * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);
  const DemModel elastic = two_spheres(ContactLaw::linear(k, 1.0), 1.0, 0.0);
  EXPECT_NEAR(elastic.critical_time_step(), 2.0 / std::sqrt(2 * k / m),
              1e-12 * elastic.critical_time_step());
  const DemModel damped = two_spheres(ContactLaw::linear(k, 0.3), 1.0, 0.0);
  const double zeta = damped.contact_model().damping_ratio();
  EXPECT_NEAR(damped.critical_time_step(),
              2.0 / std::sqrt(2 * k / m) * (std::sqrt(1 + zeta * zeta) - zeta),
              1e-12 * damped.critical_time_step());
}

// With the δ^{1/4} dashpot a Hertz impact rebounds with the same e at any speed.
TEST(DemContact, HertzRestitutionDoesNotDependOnSpeed) {
  const double m = 7800.0 * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);
  const double m_eff = 0.5 * m, r_eff = 0.5 * kRadius;
  const double k_h = 4.0 / 3.0 * 2e11 / (2 * (1 - 0.09)) * std::sqrt(r_eff);
  for (double v : {0.05, 3.0}) {
    DemModel model = two_spheres(ContactLaw::hertz(2e11, 0.3, 0.4), v, 0.0);
    const double duration = 3.2 * std::pow(m_eff * m_eff / (k_h * k_h * v), 0.2);
    EXPECT_NEAR(collide(model, duration / 400).rebound, 0.4, 0.02 * 0.4) << v;
  }
}
