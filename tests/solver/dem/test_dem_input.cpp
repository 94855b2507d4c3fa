// Building a DEM model from a packing, particle selection, boundary conditions, and bad
// input: every mistake is one InputError naming what and where.
#include "lattices.hpp"

#include "shared/io/packing.hpp"
#include "shared/util/error.hpp"
#include "solver/dem/dem_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

using namespace fdem;

namespace {

// Runs f, expects an InputError whose message contains `needle`.
template <class F>
void expect_input_error(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no InputError (expected one mentioning '" << needle << "')";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

} // namespace

TEST(DemModelInput, BuildsFromAPacking) {
  const auto l = test::cubic(3, 3, 2, 2e-3, 0.1, 0.5, 1);
  Packing packing;
  packing.position = l.position;
  packing.radius = l.radius;
  packing.pairs = l.pairs;
  packing.on_boundary = l.on_boundary;
  DemParameters params = test::default_parameters();
  const DemModel model(packing, params);
  EXPECT_EQ(model.num_particles(), 18);
  EXPECT_EQ(model.num_beams(), l.pairs.rows());
  const ParticleState& st = model.particles();
  for (Index p = 0; p < model.num_particles(); ++p) {
    const double r = l.radius[p];
    EXPECT_DOUBLE_EQ(st.mass[p], 7800.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r);
    EXPECT_DOUBLE_EQ(st.inertia[p], 0.4 * st.mass[p] * r * r);
  }
  // r_b = r_μ (r_i + r_j)/2 and l_μ = the bonding distance.
  const Index i = l.pairs(0, 0), j = l.pairs(0, 1);
  EXPECT_DOUBLE_EQ(model.beams().section[0].radius, 0.5 * 0.5 * (l.radius[i] + l.radius[j]));
  EXPECT_DOUBLE_EQ(model.beams().section[0].length, (l.position.row(j) - l.position.row(i)).norm());
  EXPECT_EQ(select_flagged(model.on_boundary()).size(), 18u); // every DE of a 3×3×2 block
  // Automatic density: the spheres get the mass asked for.
  const double rho = automatic_density(1.0, l.radius);
  params.density = rho;
  EXPECT_NEAR(DemModel(packing, params).particles().mass.sum(), 1.0, 1e-12);
}

TEST(DemModelInput, BadInputThrowsOneClearInputError) {
  const auto l = test::chain(3, 1e-3);
  const DemParameters ok = test::default_parameters();
  auto build = [&](MatX3d x, Eigen::VectorXd r, MatX2i pairs, DemParameters p) {
    return [=] { DemModel(x, r, pairs, p); };
  };
  MatX2i pairs = l.pairs;
  pairs(1, 1) = 7;
  expect_input_error(build(l.position, l.radius, pairs, ok), "bond 1 = (1, 7)");
  pairs = l.pairs;
  pairs.row(2) << 3, 2;
  expect_input_error(build(l.position, l.radius, pairs, ok), "i < j");
  pairs = l.pairs;
  pairs.row(2) = pairs.row(0);
  expect_input_error(build(l.position, l.radius, pairs, ok), "bonded once");
  MatX3d x = l.position;
  x.row(1) = x.row(0);
  expect_input_error(build(x, l.radius, l.pairs, ok), "coincide");
  x(2, 1) = std::nan("");
  expect_input_error(build(x, l.radius, l.pairs, ok), "particle 2");
  Eigen::VectorXd r = l.radius;
  r[3] = 0.0;
  expect_input_error(build(l.position, r, l.pairs, ok), "particle 3 has radius 0");
  expect_input_error(build(l.position, Eigen::VectorXd::Ones(2), l.pairs, ok), "radii");
  DemParameters bad = ok;
  bad.density = -1.0;
  expect_input_error(build(l.position, l.radius, l.pairs, bad), "density");
  bad = ok;
  bad.beam.poisson = 0.5;
  expect_input_error(build(l.position, l.radius, l.pairs, bad), "Poisson");
  bad = ok;
  bad.beam.young = 0.0;
  expect_input_error(build(l.position, l.radius, l.pairs, bad), "Young");
  bad = ok;
  bad.local_damping = 1.0;
  expect_input_error(build(l.position, l.radius, l.pairs, bad), "local damping");
  bad = ok;
  bad.contact = true;
  bad.contact_law.restitution = 0.0;
  expect_input_error(build(l.position, l.radius, l.pairs, bad), "restitution");

  DemModel model(l.position, l.radius, l.pairs, ok);
  expect_input_error(
      [&] {
        model.add_boundary_condition(KinematicBC::fixed("wall", {0, 9}));
      },
      "particle 9 out of range");
  model.add_boundary_condition(KinematicBC::fixed("wall", {0}));
  expect_input_error(
      [&] {
        model.add_boundary_condition(
            KinematicBC("pull", {0}).velocity(0, TimeFunction::constant(1)));
      },
      "already prescribed by 'wall'");
  expect_input_error([&] { KinematicBC("x", {1}).velocity(3, TimeFunction::constant(1)); },
                     "component 3");
  expect_input_error([&] { model.step(0.0); }, "time step");
  expect_input_error([&] { model.set_velocity({4}, Vec3::Zero()); }, "out of range");
  expect_input_error([&] { select_near_plane(l.position, Vec3::Zero(), Vec3::Zero(), 1.0); },
                     "normal");
  model.step(1e-9);
  EXPECT_THROW(model.set_configuration(l.position, std::vector<Quat>(4, Quat::Identity())),
               RuntimeError);
}

TEST(DemModelInput, SelectorsPickParticlesGeometrically) {
  const auto l = test::cubic(4, 3, 2, 1.0, 0.0, 0.0, 1);
  Box3 box;
  box.lo = Vec3(-0.5, -0.5, -0.5);
  box.hi = Vec3(1.5, 0.5, 1.5);
  EXPECT_EQ(select_in_box(l.position, box), (std::vector<Index>{0, 1, 12, 13}));
  EXPECT_EQ(select_near_plane(l.position, Vec3(3, 0, 0), Vec3(2, 0, 0), 0.1),
            (std::vector<Index>{3, 7, 11, 15, 19, 23}));
  EXPECT_EQ(select_beyond_plane(l.position, Vec3(0, 0, 0.5), Vec3(0, 0, 1)).size(), 12u);
  EXPECT_EQ(select_flagged(l.on_boundary).size(), 24u);
  EXPECT_EQ(intersect(select_in_box(l.position, box), {13, 1, 5}), (std::vector<Index>{1, 13}));
  EXPECT_EQ(select_all(3), (std::vector<Index>{0, 1, 2}));
}

// An imposed displacement is followed exactly, and in a slow pull the reaction is the beam
// force; an imposed velocity moves the particle at that velocity.
TEST(DemModelInput, KinematicConditionsFollowTheirFunctions) {
  const auto c = test::chain(1, 1e-3);
  DemModel model(c.position, c.radius, c.pairs, test::default_parameters());
  const double dt = 0.5 * model.critical_time_step();
  const auto u = TimeFunction::sinusoid(1e-7, 4000 * dt);
  model.add_boundary_condition(KinematicBC::fixed("left", {0}));
  model.add_boundary_condition(
      KinematicBC("right", {1}).displacement(0, u).velocity(1, TimeFunction::constant(1e-4)));
  const BeamStiffness k = model.beams().stiffness[0];
  for (int s = 0; s < 1500; ++s) {
    model.step(dt);
    const ParticleState& st = model.particles();
    EXPECT_DOUBLE_EQ(st.position(1, 0), c.position(1, 0) + u.value(model.time()));
    EXPECT_NEAR(st.position(1, 1), 1e-4 * model.time(), 1e-18);
    EXPECT_EQ(st.position.row(0), c.position.row(0));
    EXPECT_DOUBLE_EQ(st.velocity(1, 0), u.derivative(model.time()));
  }
  // The fixed end holds what the beam pulls with (it carries no inertia: it does not move).
  const BeamResponse r = model.beam_response(0);
  EXPECT_NEAR(model.reaction(0).x(), -r.force_i.x(), 1e-9 * k.axial * 1e-7);
  EXPECT_NEAR(model.reaction(0).y(), -r.force_i.y(), 1e-9 * k.axial * 1e-7);
  EXPECT_NEAR(model.energy_balance_residual(), 0.0,
              1e-6 * std::abs(model.energies().work_boundary) + 1e-30);
}

// A velocity field set while running is an external intervention: its kinetic energy is
// booked as boundary work, so the balance still closes.
TEST(DemModelInput, VelocityResetWhileRunningCountsAsWork) {
  const auto l = test::cubic(3, 3, 3, 2e-3, 0.1, 0.5, 6);
  DemModel model(l.position, l.radius, l.pairs, test::default_parameters());
  model.set_velocity({0, 1, 2}, Vec3(0.3, 0, 0));
  const double dt = 0.5 * model.critical_time_step();
  for (int k = 0; k < 200; ++k) model.step(dt);
  const double before = model.energies().work_boundary;
  model.set_rigid_velocity({5, 6}, Vec3(0, -0.2, 0), Vec3(0, 0, 300.0), Vec3::Zero());
  const double added = model.energies().work_boundary - before;
  EXPECT_GT(added, 0.0);
  const double scale = added + model.energies().kinetic() + model.energies().elastic();
  for (int k = 0; k < 200; ++k) model.step(dt);
  // Only the central difference's O(Δt²) energy offset remains.
  EXPECT_LT(std::abs(model.energy_balance_residual()), 0.05 * scale);
}
