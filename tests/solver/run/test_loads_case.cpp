// Loads of a case through the solver (solver/fem/surface_load.hpp and the coupled model's
// hand-over to DEs): a traction's resultant is the same before and after the elements it
// acts on turn into DEs, with the energy balance closed around the event; a block under a
// body force, half FE half DE, falls as one, u = ½ b t²; loads that select nothing or
// mix kinds are refused naming the load.
#include "block_case.hpp"
#include "shared/util/error.hpp"
#include "solver/common/state_archive.hpp"
#include "solver/run/run_case.hpp"
#include "solver/run/simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

using namespace fdem;
namespace fs = std::filesystem;

namespace {

CaseFile block() {
  return test::steel_block();
}

LoadSection pull_on_top(double t1) {
  LoadSection l;
  l.name = "pull";
  l.kind = LoadKind::traction;
  l.select = NodeSelection::plane;
  l.point = {0, 0, 0.08};
  l.normal = {0, 0, 1};
  l.traction = {2e6, 0, 1e7};
  l.function = FunctionKind::ramp;
  l.t0 = 0;
  l.t1 = t1;
  l.v0 = 0;
  l.v1 = 1;
  return l;
}

std::vector<Index> elements_above(const Simulation& s, double z) {
  std::vector<Index> out;
  for (Index e = 0; e < s.fe().num_elements(); ++e)
    if (element_centroid(s.fe().mesh, e).z() > z &&
        s.fe_state().element_active[static_cast<std::size_t>(e)])
      out.push_back(e);
  return out;
}

TEST(TractionLoad, ResultantIsKeptThroughASubstitutionAndTheBalanceCloses) {
  CaseFile c = block();
  BoundarySection clamp;
  clamp.name = "clamp";
  clamp.point = {0, 0, 0};
  clamp.normal = {0, 0, 1};
  c.boundary_conditions.push_back(clamp);
  c.loads.push_back(pull_on_top(5e-4));
  Simulation sim(c, fs::path(FDEM_DATA_DIR));
  const double dt = sim.stable_step();
  sim.start(dt);
  for (int k = 0; k < 200; ++k) sim.step(dt);
  const Vec3 before = sim.model().load_resultant(0);
  const double area = 0.04 * 0.04, s = sim.time() / 5e-4; // mid-ramp
  EXPECT_LT((before - s * area * Vec3(2e6, 0, 1e7)).norm(), 1e-12 * before.norm());
  // The two top layers become DEs, the loaded faces with them.
  const EventRecord ev = sim.substitute_now(elements_above(sim, 0.06), dt);
  ASSERT_EQ(ev.elements_removed, 32);
  ASSERT_TRUE(sim.de());
  ASSERT_EQ(sim.de()->loads().size(), 1u);
  EXPECT_GT(sim.de()->loads()[0].particles.size(), 10u);
  const Vec3 after = sim.model().load_resultant(0);
  EXPECT_LT((after - before).norm(), 1e-12 * before.norm());
  // No FE face carries it any more: the DEs do, all of it.
  Vec3 de_sum = Vec3::Zero();
  for (const Vec3& f : sim.de()->loads()[0].forces) de_sum += f;
  EXPECT_LT((s * de_sum - before).norm(), 1e-12 * before.norm());
  const double dt2 = sim.stable_step();
  sim.start(dt2);
  for (int k = 0; k < 300; ++k) sim.step(dt2);
  const Vec3 later = sim.model().load_resultant(0);
  EXPECT_LT((later - std::min(1.0, sim.time() / 5e-4) * area * Vec3(2e6, 0, 1e7)).norm(),
            1e-12 * later.norm());
  // The load's work is in the books, on the FE faces and on the DEs after them (measured
  // 1.1e-3 of the work; without the DEs' share of it the residual is of the order of it).
  const EnergyBudget b = sim.budget();
  EXPECT_GT(b.external, 0.0);
  EXPECT_LT(std::abs(b.residual), 5e-3 * b.external);
}

TEST(BodyForce, AHalfFeHalfDeBlockFallsAsOne) {
  CaseFile c = block();
  c.remesh.enabled = false;
  c.de.initial_region = InitialRegion::box;
  c.de.region_lo = {-1, -1, -1};
  c.de.region_hi = {1, 1, 0.04};
  c.body_force.acceleration = {0, 3.0, -9.81};
  Simulation sim(c, fs::path(FDEM_DATA_DIR));
  ASSERT_TRUE(sim.de());
  const double dt = sim.stable_step();
  sim.start(dt);
  const int n = 400;
  for (int k = 0; k < n; ++k) sim.step(dt);
  const Vec3 g(0, 3.0, -9.81);
  const double t = sim.time();
  const Vec3 u = 0.5 * g * t * t;
  double worst = 0.0;
  for (Index i = 0; i < sim.fe().num_nodes(); ++i)
    if (sim.fe_state().node_active[static_cast<std::size_t>(i)])
      worst = std::max(worst, (sim.fe_state().u.row(i).transpose() - u).norm());
  const ParticleState& ps = sim.de()->particles();
  for (Index p = 0; p < sim.de()->num_particles(); ++p)
    worst = std::max(worst, (ps.position.row(p) - ps.reference.row(p) - u.transpose()).norm());
  EXPECT_LT(worst, 1e-6 * u.norm());
  const EnergyBudget b = sim.budget();
  EXPECT_GT(b.external, 0.0);
  EXPECT_LT(std::abs(b.residual), 1e-6 * b.external);
}

// A DE model built at an event reads its conditions' functions at the run's time: a ramp
// condition on the face the event turns into DEs goes on where it was.
TEST(DeConditions, ANewModelReadsItsFunctionsAtTheEventsTime) {
  CaseFile c = block();
  BoundarySection drive;
  drive.name = "drive";
  drive.kind = ConditionKind::velocity;
  drive.point = {0, 0, 0.08};
  drive.normal = {0, 0, 1};
  drive.components = {"z"};
  drive.function = FunctionKind::ramp;
  drive.t0 = 0;
  drive.t1 = 1e-3;
  drive.v0 = 0;
  drive.v1 = 1;
  c.boundary_conditions.push_back(drive);
  Simulation sim(c, fs::path(FDEM_DATA_DIR));
  const double dt = sim.stable_step();
  sim.start(dt);
  for (int k = 0; k < 200; ++k) sim.step(dt);
  sim.substitute_now(elements_above(sim, 0.06), dt);
  const double dt2 = sim.stable_step();
  sim.start(dt2);
  for (int k = 0; k < 20; ++k) sim.step(dt2);
  ASSERT_TRUE(sim.de());
  const Index bc = sim.model().de_condition(0);
  ASSERT_GE(bc, 0);
  const double v = sim.time() / 1e-3; // the ramp now
  const KinematicBC& held = sim.de()->boundary_conditions()[static_cast<std::size_t>(bc)];
  ASSERT_FALSE(held.particles.empty());
  for (const Index p : held.particles)
    EXPECT_NEAR(sim.de()->particles().velocity(p, 2), v, 2.0 * dt2 / 1e-3) << "DE " << p;
}

// A steel sphere strikes a free block (FE, or DE where it lands): the block and the sphere
// exchange momentum, their total is kept to round-off, and the sphere is slowed.
class ImpactOn : public ::testing::TestWithParam<bool> {};

// The block without events, its top half DE from the start if `top_de`.
CaseFile struck_block(bool top_de) {
  CaseFile c = block();
  c.remesh.enabled = false;
  if (top_de) {
    c.de.initial_region = InitialRegion::box;
    c.de.region_lo = {-1, -1, 0.04};
    c.de.region_hi = {1, 1, 1};
  }
  return c;
}

TEST_P(ImpactOn, AFreeBlockAndASphereKeepTheirTotalMomentum) {
  CaseFile c = struck_block(GetParam());
  ImpactorSection ball;
  ball.name = "ball";
  ball.shape = ImpactorShape::sphere;
  ball.radius = 0.01;
  ball.position = {0.021, 0.019, 0.08 + 0.0102};
  ball.velocity = {0.5, 0, -10};
  ball.mass = 0.3;
  c.impactors.push_back(ball);
  Simulation sim(c, fs::path(FDEM_DATA_DIR));
  const auto momentum_now = [&]() -> Vec3 {
    Vec3 p = momentum(sim.fe_state());
    if (sim.de()) p += sim.de()->linear_momentum();
    return p + sim.model().impactors()[0].mass * sim.model().impactors()[0].velocity;
  };
  const Vec3 p0 = momentum_now();
  const double dt = sim.stable_step();
  sim.start(dt);
  double largest_force = 0.0;
  for (int k = 0; k < 1500; ++k) {
    sim.step(dt);
    largest_force = std::max(largest_force, sim.model().impactors()[0].force.norm());
  }
  const Impactor& imp = sim.model().impactors()[0];
  EXPECT_GT(largest_force, 1e3);     // it struck
  EXPECT_GT(imp.velocity.z(), -9.0); // and was slowed
  EXPECT_LT((momentum_now() - p0).norm(), 1e-9 * p0.norm());
}

INSTANTIATE_TEST_SUITE_P(Parts, ImpactOn, ::testing::Values(false, true),
                         [](const auto& p) { return std::string(p.param ? "De" : "Fe"); });

// Mid-contact, a checkpoint holds the impactor: the restored run goes on bitwise.
TEST(Impactor, ARunRestoredInContactContinuesBitwise) {
  CaseFile c = struck_block(true);
  ImpactorSection wall;
  wall.name = "wall";
  wall.shape = ImpactorShape::half_space;
  wall.position = {0, 0, 0.08 + 1e-4};
  wall.axis = {0, 0, -1}; // out of the wall, down towards the block
  wall.velocity = {0, 0, -5};
  wall.motion = ImpactorMotion::imposed;
  c.impactors.push_back(wall);
  Simulation sim(c, fs::path(FDEM_DATA_DIR));
  const double dt = sim.stable_step();
  sim.start(dt);
  for (int k = 0; k < 200; ++k) sim.step(dt);
  ASSERT_GT(sim.model().impactors()[0].force.norm(), 0.0); // in contact
  StateArchive saved;
  sim.save_state(saved);
  const auto copy = test::restored_beside(sim, c, saved, dt, 100);
  EXPECT_EQ(sim.model().impactors()[0].force, copy->model().impactors()[0].force);
  EXPECT_EQ(sim.model().impactors()[0].position, copy->model().impactors()[0].position);
  // Imposed: the wall kept its velocity while it pushed.
  EXPECT_EQ(sim.model().impactors()[0].velocity, Vec3(0, 0, -5));
}

TEST(ImpactorInput, AnImpactorInsideTheBodyIsRefused) {
  CaseFile c = block();
  ImpactorSection ball;
  ball.name = "ball";
  ball.radius = 0.01;
  ball.position = {0.02, 0.02, 0.085};
  ball.mass = 1;
  c.impactors.push_back(ball);
  try {
    Simulation sim(c, fs::path(FDEM_DATA_DIR));
    FAIL() << "an impactor inside the body was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("impactor 'ball': starts inside the body"),
              std::string::npos)
        << e.what();
  }
}

void expect_refused(const CaseFile& c, const std::string& words) {
  try {
    Simulation sim(c, fs::path(FDEM_DATA_DIR));
    FAIL() << "accepted; expected an error with '" << words << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(LoadInput, BadLoadsAreRefusedNamingTheLoad) {
  CaseFile c = block();
  LoadSection l = pull_on_top(1e-5);
  l.select = NodeSelection::group;
  l.group = "no_such_group";
  c.loads = {l};
  expect_refused(c, "load 'pull'");
  l = pull_on_top(1e-5);
  l.point = {0, 0, 0.04}; // an inner plane: nodes, no free face
  c.loads = {l};
  expect_refused(c, "load 'pull': selects 25 nodes");
  l = pull_on_top(1e-5);
  l.kind = LoadKind::pressure;
  c.loads = {l};
  expect_refused(c, "load 'pull': kind pressure takes no `traction`");
  l = pull_on_top(1e-5);
  c.loads = {l, l};
  expect_refused(c, "name 'pull' used twice");
}

} // namespace
