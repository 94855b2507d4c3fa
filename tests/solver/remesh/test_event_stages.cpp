// The stages of a substitution event, each on its own on a small box of H8 cells with
// synthetic data (no calibration): the selection's piece split and plan, the filler's
// errors and its retry, the transfer's momentum, the junction's bonds and rest states, the
// correction's movable set.
#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/generators.hpp"
#include "solver/fem/fem_model.hpp"
#include "solver/remesh/correction.hpp"
#include "solver/remesh/event_plan.hpp"
#include "solver/remesh/filler.hpp"
#include "solver/remesh/junction.hpp"
#include "solver/remesh/transfer.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>
#include <set>

using namespace fdem;

namespace {

// 2 × 2 × 4 cells of 3 mm, element e = x + 2 y + 4 z (make_box's order).
VolumeMesh box_mesh() {
  return make_box(Vec3(0, 0, 0), Vec3(0.006, 0.006, 0.012), {2, 2, 4}, ElementType::H8);
}

Index cell(Index x, Index y, Index z) {
  return x + 2 * y + 4 * z;
}

// A new part of two cells at z = 0, and spheres of 0.6 mm ± 25 % to fill it.
EventPlan two_cell_plan() {
  EventPlan plan;
  plan.new_elements = {cell(0, 0, 0), cell(1, 0, 0)};
  plan.pack_elements = plan.new_elements;
  return plan;
}

CookConfig fine_cook() {
  CookConfig cook;
  cook.radii.mean = 0.6e-3;
  cook.radii.spread = 0.25;
  cook.seed = 3;
  return cook;
}

} // namespace

TEST(ExtendPieces, ASetTouchingItselfAlongAnEdgeSplitsIntoItsFaceConnectedPieces) {
  const VolumeMesh mesh = box_mesh();
  const FaceAdjacency adjacency = build_face_adjacency(mesh);
  // (0,0,1) and (1,1,1) share only the edge x = y = 3 mm.
  const std::vector<Index> diagonal{cell(0, 0, 1), cell(1, 1, 1)};
  const auto pieces = extend_pieces(mesh, adjacency, diagonal);
  ASSERT_EQ(pieces.size(), 2u);
  EXPECT_EQ(pieces[0], std::vector<Index>{cell(0, 0, 1)});
  EXPECT_EQ(pieces[1], std::vector<Index>{cell(1, 1, 1)});
  // A face-connected set stays whole.
  const std::vector<Index> row{cell(0, 0, 1), cell(1, 0, 1), cell(1, 1, 1)};
  EXPECT_EQ(extend_pieces(mesh, adjacency, row), std::vector<std::vector<Index>>{row});
}

TEST(PlanEvent, RepacksWhenAskedOrWhenTheNewSetIsNotPackableAlone) {
  const VolumeMesh mesh = box_mesh();
  const FaceAdjacency adjacency = build_face_adjacency(mesh);
  std::vector<Index> region(static_cast<std::size_t>(mesh.num_elements()), -1);
  for (Index x = 0; x < 2; ++x)
    for (Index y = 0; y < 2; ++y) region[static_cast<std::size_t>(cell(x, y, 0))] = 3;
  const std::vector<Index> layer{cell(0, 0, 1), cell(1, 0, 1), cell(0, 1, 1), cell(1, 1, 1)};
  const EventPlan extend = plan_event(mesh, adjacency, region, layer, {3}, Coalescence::extend,
                                      PartSource::per_region, 0.0);
  EXPECT_FALSE(extend.repack);
  EXPECT_EQ(extend.pack_elements, layer);
  const EventPlan repack = plan_event(mesh, adjacency, region, layer, {3}, Coalescence::repack,
                                      PartSource::per_region, 0.0);
  EXPECT_TRUE(repack.repack);
  EXPECT_EQ(repack.pack_elements.size(), 8u);
  EXPECT_EQ(repack.merged, std::set<Index>{3});
  // Two cells meeting along an edge cannot be packed alone: the cooker repacks the union,
  // the template cuts them as they are.
  const std::vector<Index> diagonal{cell(0, 0, 1), cell(1, 1, 1)};
  EXPECT_TRUE(plan_event(mesh, adjacency, region, diagonal, {3}, Coalescence::extend,
                         PartSource::per_region, 0.0)
                  .repack);
  const EventPlan cut = plan_event(mesh, adjacency, region, diagonal, {3}, Coalescence::extend,
                                   PartSource::packing_template, 0.0);
  EXPECT_FALSE(cut.repack);
  EXPECT_TRUE(cut.from_template);
}

TEST(Filler, AnEventsPartTooThinToPackIsNotPackableAndTheInitialRegionsErrorPasses) {
  const VolumeMesh mesh = box_mesh();
  const FaceAdjacency adjacency = build_face_adjacency(mesh);
  EventPlan plan;
  plan.new_elements = {cell(0, 0, 0)};
  plan.pack_elements = plan.new_elements;
  CookConfig cook;
  cook.radii.mean = 4e-3; // larger than the 3 mm cell
  cook.radii.spread = 0.25;
  const DeSet none;
  const std::vector<Index> region(static_cast<std::size_t>(mesh.num_elements()), -1);
  EXPECT_THROW(fill_with_cooker(mesh, adjacency, plan, cook, 7800.0, none, region, {}, false),
               RegionNotPackable);
  try {
    fill_with_cooker(mesh, adjacency, plan, cook, 7800.0, none, region, {}, true);
    FAIL() << "the initial region packed";
  } catch (const RegionNotPackable&) {
    FAIL() << "the initial region's error became RegionNotPackable";
  } catch (const std::runtime_error&) {
  }
}

TEST(Filler, APartThatPacksCarriesTheMassOfItsElements) {
  const VolumeMesh mesh = box_mesh();
  const FaceAdjacency adjacency = build_face_adjacency(mesh);
  const EventPlan plan = two_cell_plan();
  CookConfig cook = fine_cook();
  const std::vector<Index> region(static_cast<std::size_t>(mesh.num_elements()), -1);
  const Filling f = fill_with_cooker(mesh, adjacency, plan, cook, 7800.0, {}, region, {}, false);
  const Packing& pk = f.region.packing;
  ASSERT_GT(pk.num_particles(), 20);
  const double mass =
      (f.region.density * 4.0 / 3.0 * std::numbers::pi * pk.radius.array().cube()).sum();
  EXPECT_NEAR(mass, 7800.0 * 2 * 0.003 * 0.003 * 0.003, 1e-12 * mass);
  EXPECT_TRUE(f.template_ids.empty());
}

TEST(Filler, ARelaxationThatStopsShortIsRetriedLooserWithMoreSweeps) {
  const VolumeMesh mesh = box_mesh();
  const FaceAdjacency adjacency = build_face_adjacency(mesh);
  const EventPlan plan = two_cell_plan();
  CookConfig cook = fine_cook();
  cook.bond_gap_factor = 0.1; // a fixed ε: the looser packing bonds as well
  const std::vector<Index> region(static_cast<std::size_t>(mesh.num_elements()), -1);
  // A sweep limit m the cooker alone fails with at the target fraction but meets, doubled,
  // 0.02 looser: the filler's one retry.
  int m = 0;
  PackedRegion looser;
  for (int k = 1; k <= 64 && m == 0; ++k) {
    CookConfig first = cook;
    first.max_sweeps = k;
    try {
      pack_region(mesh, adjacency, plan.pack_elements, first, 7800.0, "test");
      continue;
    } catch (const RuntimeError&) {
    }
    CookConfig retry = first;
    retry.volume_fraction -= 0.02;
    retry.max_sweeps *= 2;
    try {
      looser = pack_region(mesh, adjacency, plan.pack_elements, retry, 7800.0, "test");
      m = k;
    } catch (const RuntimeError&) {
    }
  }
  ASSERT_GT(m, 0) << "no sweep limit between 1 and 64 separates the two attempts";
  cook.max_sweeps = m;
  const Filling f = fill_with_cooker(mesh, adjacency, plan, cook, 7800.0, {}, region, {}, false);
  EXPECT_EQ(f.region.packing.position, looser.packing.position);
  EXPECT_EQ(f.region.packing.pairs, looser.packing.pairs);
  // Short of what even the retry needs: not packable, nothing half made.
  cook.max_sweeps = 1;
  EXPECT_THROW(fill_with_cooker(mesh, adjacency, plan, cook, 7800.0, {}, region, {}, false),
               RegionNotPackable);
}

TEST(Transfer, TheNewDesCarryExactlyTheMomentumOfTheElementsTheyReplace) {
  FemModel fe = make_fem_model(box_mesh(), ElasticMaterial{200e9, 0.3, 7800.0});
  FemState fs = make_state(fe);
  // A velocity field with a gradient, so the interpolated DE velocities alone miss the
  // momentum of the replaced nodal shares.
  for (Index i = 0; i < fe.num_nodes(); ++i) {
    const Vec3 x = fe.mesh.nodes.row(i).transpose();
    fs.v.row(i) =
        (Vec3(1.0, -2.0, 0.5) + 300.0 * Vec3(x.z(), x.x() * x.x() * 100.0, -x.y())).transpose();
  }
  EventPlan plan;
  plan.new_elements = {cell(0, 0, 1), cell(1, 0, 1)};
  plan.pack_elements = plan.new_elements;
  Packing pk;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(0.0, 0.006), uy(0.0, 0.003), uz(0.003, 0.006),
      ur(0.3e-3, 0.5e-3);
  const Index n = 40;
  pk.position.resize(n, 3);
  pk.radius.resize(n);
  pk.on_boundary.assign(static_cast<std::size_t>(n), 0);
  for (Index p = 0; p < n; ++p) {
    pk.position.row(p) << ux(rng), uy(rng), uz(rng);
    pk.radius[p] = ur(rng);
  }
  const double density =
      7800.0 * 2 * 2.7e-8 / (4.0 / 3.0 * std::numbers::pi * pk.radius.array().cube()).sum();
  const std::vector<Index> region(static_cast<std::size_t>(fe.num_elements()), -1);
  TransferredFields tf = transfer_fields(fe, fs, region, plan, pk, DeSet{});
  Vec3 replaced = Vec3::Zero();
  const int npe = fe.nodes_per_element;
  for (const Index e : plan.new_elements)
    for (int a = 0; a < npe; ++a)
      replaced += fe.element_node_mass[static_cast<std::size_t>(e * npe + a)] *
                  fs.v.row(fe.mesh.elements(e, a)).transpose();
  const auto momentum = [&](const TransferredFields& t) {
    Vec3 m = Vec3::Zero();
    for (Index p = 0; p < n; ++p)
      m += density * 4.0 / 3.0 * std::numbers::pi * std::pow(pk.radius[p], 3) *
           t.velocity.row(p).transpose();
    return m;
  };
  EXPECT_GT((momentum(tf) - replaced).norm(), 1e-6 * replaced.norm()); // the field alone misses
  const TransferredFields before = tf;
  match_momentum(fe, fs, plan, pk, density, DeSet{}, tf);
  EXPECT_LT((momentum(tf) - replaced).norm(), 1e-12 * replaced.norm());
  // One velocity for all: the field's gradient is kept.
  const Vec3 dv0 = (tf.velocity.row(0) - before.velocity.row(0)).transpose();
  for (Index p = 1; p < n; ++p)
    EXPECT_LT(((tf.velocity.row(p) - before.velocity.row(p)).transpose() - dv0).norm(),
              1e-12 * replaced.norm());
  const DeSet d = new_des(pk, tf, density, 2, {});
  EXPECT_EQ(d.size(), n);
  EXPECT_EQ(d.position.row(3), pk.position.row(3) + tf.displacement.row(3));
  EXPECT_EQ(d.region[5], 2);
  EXPECT_EQ(d.template_id[5], -1);
}

TEST(Junction, BondsTheSmallestGapsUpToTheTargetAndEveryPairWithinTheGapFactor) {
  // Old DEs on z = 0, new ones on z = 2r (+ a gap growing with x): pairs across.
  const Index m = 6;
  MatX3d x(2 * m, 3);
  Eigen::VectorXd r = Eigen::VectorXd::Constant(2 * m, 1.0);
  std::vector<Index> old_c, new_c;
  for (Index k = 0; k < m; ++k) {
    x.row(k) << 10.0 * static_cast<double>(k), 0, 0;
    x.row(m + k) << 10.0 * static_cast<double>(k), 0, 2.0 + 0.05 * static_cast<double>(k);
    old_c.push_back(k);
    new_c.push_back(m + k);
  }
  // Gaps 0, 0.025, 0.05, ...: factor 0.06 takes three, a target of 5 takes five.
  EXPECT_EQ(junction_bonds(x, r, old_c, new_c, 0, 0.06).size(), 3u);
  const BondList five = junction_bonds(x, r, old_c, new_c, 5, 0.06);
  ASSERT_EQ(five.size(), 5u);
  for (const auto& b : five) EXPECT_EQ(b[1] - b[0], m);
  // Never beyond the cooker's cohesive reach, whatever the target.
  x.row(2 * m - 1).z() = 10.0;
  EXPECT_EQ(junction_bonds(x, r, old_c, new_c, 100, 0.06).size(), static_cast<std::size_t>(m - 1));
}

TEST(Junction, OldEndsRelaxWhereTheFeFieldPutsThem) {
  FemModel fe = make_fem_model(box_mesh(), ElasticMaterial{200e9, 0.3, 7800.0});
  FemState fs = make_state(fe);
  // A small rigid rotation θ about z plus a translation: u = t + θ × X.
  const Vec3 t(1e-5, -2e-5, 3e-6), theta(0, 0, 2e-4);
  for (Index i = 0; i < fe.num_nodes(); ++i)
    fs.u.row(i) = (t + theta.cross(Vec3(fe.mesh.nodes.row(i).transpose()))).transpose();
  DeSet d;
  d.resize(2);
  d.reference.row(0) << 0.002, 0.002, 0.0029; // old DE just below the new element
  d.reference.row(1) << 0.002, 0.002, 0.0035;
  d.radius.setConstant(0.4e-3);
  d.density.setConstant(7800.0);
  for (Index p = 0; p < 2; ++p) {
    const Vec3 xr = d.reference.row(p).transpose();
    d.position.row(p) = (xr + t + theta.cross(xr)).transpose();
    d.orientation[static_cast<std::size_t>(p)] = quat_from_rotation_vector(theta);
  }
  const BondList bonds{{0, 1}};
  const std::vector<Index> elements{cell(0, 0, 1)};
  const auto relaxed = fe_relaxed_ends(fe, fs, elements, bonds, 1, d);
  ASSERT_EQ(relaxed.size(), 1u);
  // The FE field is the DE's own rigid motion: its relaxed state is its reference.
  EXPECT_LT((relaxed.at(0).first - Vec3(d.reference.row(0).transpose())).norm(), 1e-15);
  EXPECT_LT(relaxed.at(0).second.angularDistance(Quat::Identity()), 1e-12);
  const std::vector<BeamRest> rests = junction_rests(bonds, relaxed, d);
  ASSERT_EQ(rests.size(), 1u);
  EXPECT_EQ(rests[0].x_j, Vec3(d.reference.row(1).transpose()));
}

TEST(Junction, FromTheTemplateAreItsBondsBetweenKeptAndNewDes) {
  // Template of 4 DEs, bonds 0-1, 1-2, 2-3, 0-3; DEs 0, 1 kept, 2, 3 new.
  PackingTemplate t;
  t.packing.position = MatX3d::Zero(4, 3);
  t.packing.pairs.resize(4, 2);
  t.packing.pairs << 0, 1, 1, 2, 2, 3, 0, 3;
  t.bond_offset = {0, 2, 4, 6, 8};
  t.bond_list = {0, 3, 0, 1, 1, 2, 2, 3};
  DeSet d;
  d.resize(4);
  d.template_id = {0, 1, 2, 3};
  const std::vector<Index> new_ids{2, 3};
  EXPECT_EQ(template_junction(t, d, 2, new_ids), (BondList{{0, 3}, {1, 2}}));
  // A kept DE packed on its own (no template id) has no template bond.
  d.template_id[0] = -1;
  EXPECT_EQ(template_junction(t, d, 2, new_ids), (BondList{{1, 2}}));
}

TEST(Correction, MovableDesAreTheNewOnesAndTheJunctionsUpToTheRelaxDepth) {
  // A chain 0-1-2-3-4-5 of old DEs and a new DE 6 bonded to 5 by the junction beam 5.
  BeamSet beams;
  beams.pairs.resize(6, 2);
  for (Index b = 0; b < 5; ++b) beams.pairs.row(b) << b, b + 1;
  beams.pairs.row(5) << 5, 6;
  beams.broken.assign(6, 0);
  beams.broken[1] = 1; // 1-2 broken: the growth stops there
  const CouplingInterface rows;
  const std::vector<double> radius(7, 1.0);
  const std::vector<Index> junction{5};
  CorrectionSettings s;
  s.relax = true;
  s.relax_depth = 2;
  EXPECT_EQ(movable_des(7, 6, junction, beams, rows, {}, radius, s),
            (std::vector<std::uint8_t>{0, 0, 0, 1, 1, 1, 1}));
  s.relax_depth = 10;
  EXPECT_EQ(movable_des(7, 6, junction, beams, rows, {}, radius, s),
            (std::vector<std::uint8_t>{0, 0, 1, 1, 1, 1, 1}));
  s.relax = false; // the new DEs only
  EXPECT_EQ(movable_des(7, 6, junction, beams, rows, {}, radius, s),
            (std::vector<std::uint8_t>{0, 0, 0, 0, 0, 0, 1}));
  // A cluster that nothing holds is left as it is: 2-3-4-5-6 is held by its beam to... none
  // (1-2 broken, 0-1 outside): with all of 2..6 movable and no row or held dof, it drops.
  std::vector<std::uint8_t> movable{0, 0, 1, 1, 1, 1, 1};
  const std::vector<std::uint8_t> held(42, 0);
  drop_unanchored(movable, held, beams, rows);
  EXPECT_EQ(movable, (std::vector<std::uint8_t>(7, 0)));
  // Held by a beam to a DE kept as it is (1-2 intact now), the cluster stays movable.
  beams.broken[1] = 0;
  movable = {0, 0, 1, 1, 1, 1, 1};
  drop_unanchored(movable, held, beams, rows);
  EXPECT_EQ(movable, (std::vector<std::uint8_t>{0, 0, 1, 1, 1, 1, 1}));
}
