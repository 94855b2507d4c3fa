// The coupled model's one topology change: replace() deactivates the elements keeping the
// nodes' velocities, builds the DE model from the set, couples it, and the energy books of
// a model it retires stay in the budget. On a 2 × 2 × 4 box of H8 cells with a packing
// template cut in two (no calibration: beam parameters of the right order are enough).
#include "shared/mesh/generators.hpp"
#include "solver/common/state_archive.hpp"
#include "solver/fem/boundary_conditions.hpp"
#include "solver/model/coupled_model.hpp"
#include "solver/remesh/packing_template.hpp"
#include "solver/remesh/transfer.hpp"

#include <gtest/gtest.h>

#include <numbers>

using namespace fdem;

namespace {

const Vec3 kV0(1.5, -0.5, 2.0);

struct Box {
  std::unique_ptr<CoupledModel> model;
  PackingTemplate t;
};

Box box() {
  Box b;
  VolumeMesh mesh = make_box(Vec3(0, 0, 0), Vec3(0.006, 0.006, 0.012), {2, 2, 4}, ElementType::H8);
  CookConfig cook;
  cook.radii.mean = 0.6e-3;
  cook.radii.spread = 0.25;
  cook.seed = 4;
  b.t = make_packing_template(mesh, build_face_adjacency(mesh), cook);
  FemModel fe = make_fem_model(std::move(mesh), ElasticMaterial{200e9, 0.3, 7800.0}, {},
                               {InitialVelocity{NodeSelector::all_nodes(), kV0}});
  DemParameters p;
  p.density = 7800.0;
  p.beam = BeamMaterial{200e9, 0.3, 0.5};
  b.model = std::make_unique<CoupledModel>(
      std::move(fe), p,
      [](const MatX3d&, const Eigen::VectorXd&) {
        return std::vector<std::optional<KinematicBC>>{};
      },
      CouplingSettings{});
  b.model->use_template_elements(b.t.element);
  return b;
}

// The DEs of `elements` as the transfer makes them, in region `region`.
DeSet part(const Box& b, const std::vector<Index>& elements, Index region) {
  const CoupledModel& m = *b.model;
  EventPlan plan;
  plan.new_elements = elements;
  plan.pack_elements = elements;
  plan.from_template = true;
  std::vector<Index> ids;
  const PackedRegion r = cut_from_template(
      b.t, m.fe().mesh, m.adjacency(), elements, 7800.0, "test", ids,
      [&](Index e) { return m.fe_state().element_active[static_cast<std::size_t>(e)] != 0; });
  TransferredFields tf =
      transfer_fields(m.fe(), m.fe_state(), m.element_region(), plan, r.packing, DeSet{});
  match_momentum(m.fe(), m.fe_state(), plan, r.packing, r.density, DeSet{}, tf);
  return new_des(r.packing, tf, r.density, region, ids);
}

std::vector<Index> cells_below(const CoupledModel& m, double z) {
  std::vector<Index> out;
  for (Index e = 0; e < m.fe().num_elements(); ++e)
    if (element_centroid(m.fe().mesh, e).z() < z) out.push_back(e);
  return out;
}

Vec3 momentum(const CoupledModel& m) {
  Vec3 p = Vec3::Zero();
  const FemState& fs = m.fe_state();
  for (Index i = 0; i < m.fe().num_nodes(); ++i)
    if (fs.node_active[static_cast<std::size_t>(i)]) p += fs.mass[i] * fs.v.row(i).transpose();
  if (m.de()) p += m.de()->linear_momentum();
  return p;
}

} // namespace

TEST(CoupledModel, ReplaceKeepsUniformMotionUniformAndMomentumExact) {
  Box b = box();
  CoupledModel& m = *b.model;
  const Vec3 p0 = momentum(m);
  const std::vector<Index> lower = cells_below(m, 0.006);
  std::vector<Index> region = m.element_region();
  for (const Index e : lower) region[static_cast<std::size_t>(e)] = 0;
  const DeSet des = part(b, lower, 0);
  m.replace(lower, region, des, /*first_new=*/0, /*initial=*/false);
  EXPECT_EQ(m.fe_active(), 8);
  EXPECT_EQ(m.num_replacements(), 1);
  ASSERT_NE(m.de(), nullptr);
  EXPECT_EQ(m.de()->num_particles(), des.size());
  EXPECT_EQ(m.de()->num_beams(), des.num_beams());
  EXPECT_GT(m.coupling().num_points(), 0);
  EXPECT_EQ(m.de_region(), des.region);
  EXPECT_LT((momentum(m) - p0).norm(), 1e-12 * p0.norm());
  // Every FE node and DE still moves at v0, and a uniform motion stays one.
  const double dt = 0.5 * std::min(m.dt_fe(), m.dt_de());
  m.start(dt);
  for (int k = 0; k < 30; ++k) m.step(dt);
  double worst = 0.0;
  for (Index i = 0; i < m.fe().num_nodes(); ++i)
    if (m.fe_state().node_active[static_cast<std::size_t>(i)])
      worst = std::max(worst, (m.fe_state().v.row(i).transpose() - kV0).norm());
  for (Index p = 0; p < m.de()->num_particles(); ++p)
    worst = std::max(worst, (m.de()->particles().velocity.row(p).transpose() - kV0).norm());
  EXPECT_LT(worst, 1e-9 * kV0.norm());
  EXPECT_LT((momentum(m) - p0).norm(), 1e-10 * p0.norm());
}

TEST(CoupledModel, ASecondReplaceRetiresTheOldBooksAndTheStateRoundTrips) {
  Box b = box();
  CoupledModel& m = *b.model;
  std::vector<Index> region = m.element_region();
  const std::vector<Index> lower = cells_below(m, 0.006);
  for (const Index e : lower) region[static_cast<std::size_t>(e)] = 0;
  m.replace(lower, region, part(b, lower, 0), 0, false);
  const double dt = 0.5 * std::min(m.dt_fe(), m.dt_de());
  m.start(dt);
  for (int k = 0; k < 10; ++k) m.step(dt);
  const EnergyBudget before = m.budget();
  // The whole DE set again, unchanged: a rebuilt model with the same state.
  const DeSet same = m.de_set();
  m.replace({}, m.element_region(), same, same.size(), false);
  m.start(dt); // the new DE model's books start from its state
  const EnergyBudget after = m.budget();
  EXPECT_EQ(m.num_replacements(), 2);
  EXPECT_NEAR(after.kinetic, before.kinetic, 1e-12 * before.kinetic);
  EXPECT_NEAR(after.coupling + after.external, before.coupling + before.external,
              1e-9 * before.kinetic);
  // A model built alike and restored from a checkpoint of this one has its state.
  StateArchive a;
  m.save_state(a);
  Box c = box();
  c.model->restore_state(a);
  EXPECT_EQ(c.model->fe_active(), m.fe_active());
  EXPECT_EQ(c.model->de()->num_particles(), m.de()->num_particles());
  EXPECT_EQ(c.model->de()->particles().position, m.de()->particles().position);
  EXPECT_EQ(c.model->coupling().num_points(), m.coupling().num_points());
  EXPECT_EQ(c.model->budget().kinetic, m.budget().kinetic);
  EXPECT_EQ(c.model->element_region(), m.element_region());
}
