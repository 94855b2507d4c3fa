// Substitution events (sec. 3, 5) through the solver's Simulation: mass and
// momentum across an event, a substitution inside a uniformly moving body changes
// nothing, both coalescence modes on a two-event case, and the reduced notched plate
// (data/cases/small/02_notched_plate.yaml) reaches its expected outcome.
#include "block_case.hpp"
#include "shared/config/parameters.hpp"
#include "shared/io/calibration_cache.hpp"
#include "shared/io/calibration_recipes.hpp"
#include "shared/io/h5.hpp"
#include "shared/util/error.hpp"
#include "solver/common/state_archive.hpp"
#include "solver/remesh/field_transfer.hpp"
#include "solver/run/run_case.hpp"
#include "solver/run/simulation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

using namespace fdem;
namespace fs = std::filesystem;

namespace {

const fs::path kCases = fs::path(FDEM_DATA_DIR) / "cases";

// The free steel block of block_case.hpp, moving uniformly.
CaseFile block_case(Coalescence coalescence) {
  CaseFile c = test::steel_block();
  c.remesh.coalescence = coalescence;
  c.initial_velocity = {1.0, -2.0, 3.0};
  return c;
}

double total_mass(const Simulation& s) {
  double m = fdem::total_mass(s.fe_state());
  if (s.de()) m += s.de()->particles().mass.sum();
  return m;
}

Vec3 total_momentum(const Simulation& s) {
  Vec3 p = momentum(s.fe_state());
  if (s.de()) p += s.de()->linear_momentum();
  return p;
}

std::vector<Index> elements_in(const Simulation& s, double z_lo, double z_hi) {
  std::vector<Index> out;
  for (Index e = 0; e < s.fe().num_elements(); ++e) {
    const double z = element_centroid(s.fe().mesh, e).z();
    if (z > z_lo && z < z_hi && s.fe_state().element_active[static_cast<std::size_t>(e)])
      out.push_back(e);
  }
  return out;
}

} // namespace

TEST(RemeshEvent, UniformMotionMassAndMomentumAreUnchanged) {
  Simulation sim(block_case(Coalescence::extend), fs::path(FDEM_DATA_DIR));
  const double dt = sim.stable_step();
  sim.start(dt);
  for (int k = 0; k < 10; ++k) sim.step(dt);
  const double m0 = total_mass(sim);
  const Vec3 p0 = total_momentum(sim);
  const EventRecord ev = sim.substitute_now(elements_in(sim, 0.02, 0.05), dt);
  EXPECT_EQ(ev.elements_removed, 48);
  ASSERT_GT(ev.des_added, 100);
  EXPECT_NEAR(total_mass(sim), m0, 1e-12 * m0);
  EXPECT_LT((total_momentum(sim) - p0).norm(), 1e-12 * p0.norm());
  // A uniformly moving body has no strain: the event must not create any.
  const double dt2 = sim.stable_step();
  sim.start(dt2);
  for (int k = 0; k < 100; ++k) sim.step(dt2);
  const Vec3 v(1.0, -2.0, 3.0);
  double worst = 0;
  for (Index p = 0; p < sim.de()->num_particles(); ++p)
    worst = std::max(worst, (sim.de()->particles().velocity.row(p).transpose() - v).norm());
  for (Index i = 0; i < sim.fe().num_nodes(); ++i)
    if (sim.fe_state().node_active[static_cast<std::size_t>(i)])
      worst = std::max(worst, (sim.fe_state().v.row(i).transpose() - v).norm());
  EXPECT_LT(worst, 1e-9 * v.norm());
  EXPECT_LT(sim.budget().elastic, 1e-12 * 0.5 * m0 * v.squaredNorm());
  EXPECT_LT((total_momentum(sim) - p0).norm(), 1e-12 * p0.norm());
}

TEST(RemeshEvent, BothCoalescenceModesMergeNeighbouringRegions) {
  for (const Coalescence mode : {Coalescence::extend, Coalescence::repack}) {
    const char* name = mode == Coalescence::extend ? "extend" : "repack";
    Simulation sim(block_case(mode), fs::path(FDEM_DATA_DIR));
    const double dt = sim.stable_step();
    sim.start(dt);
    sim.step(dt);
    const double m0 = total_mass(sim);
    const Vec3 p0 = total_momentum(sim);
    sim.substitute_now(elements_in(sim, 0.02, 0.04), dt);
    const Index n_first = sim.de()->num_particles();
    const MatX3d first_reference = sim.de()->particles().reference;
    sim.start(sim.stable_step());
    sim.step(sim.stable_step());
    // The second region touches the first across the face z = 0.04.
    const EventRecord ev = sim.substitute_now(elements_in(sim, 0.04, 0.06), sim.stable_step());
    std::set<Index> regions;
    for (Index r : sim.element_region())
      if (r >= 0) regions.insert(r);
    EXPECT_EQ(regions.size(), 1u) << name;
    EXPECT_NEAR(total_mass(sim), m0, 1e-12 * m0) << name;
    EXPECT_LT((total_momentum(sim) - p0).norm(), 1e-10 * p0.norm()) << name;
    if (mode == Coalescence::extend) {
      // The old DEs are kept, in the same order, with their reference positions.
      EXPECT_EQ(sim.de()->num_particles(), n_first + ev.des_added);
      EXPECT_EQ(sim.de()->particles().reference.topRows(n_first), first_reference);
      EXPECT_GT(ev.beams_added, 0);
    } else {
      // Repacked: the merged region is one new packing of twice the volume.
      EXPECT_EQ(sim.de()->num_particles(), ev.des_added);
      EXPECT_GT(ev.des_added, static_cast<Index>(1.5 * static_cast<double>(n_first)));
    }
  }
}

// The coupling an event sequence leaves (two regions, one extended) solves the operator
// L = C M⁻¹ Cᵀ assembled from scratch from its constraint rows and the masses, through the
// condensed form it factorises (lagrange_coupling.hpp), to 1e-12.
TEST(RemeshEvent, AfterEventsTheCouplingSolvesTheOperatorAssembledFromScratch) {
  Simulation sim(block_case(Coalescence::extend), fs::path(FDEM_DATA_DIR));
  double dt = sim.stable_step();
  sim.start(dt);
  sim.step(dt);
  for (const auto& [lo, hi] :
       {std::pair{0.0, 0.02}, std::pair{0.06, 0.08}, std::pair{0.02, 0.04}}) {
    sim.substitute_now(elements_in(sim, lo, hi), dt);
    dt = sim.stable_step();
    sim.start(dt);
    for (int k = 0; k < 3; ++k) sim.step(dt);
  }
  const CoupledModel& m = sim.model();
  const LagrangeCoupling& c = m.coupling();
  ASSERT_GT(c.num_points(), 0);
  const Eigen::MatrixXd l = Eigen::MatrixXd(c.operator_matrix(m.fe(), m.fe_state(), *m.de()));
  Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(l.rows(), -1.0, 2.0).array().sin();
  const Eigen::VectorXd direct = l.llt().solve(w);
  EXPECT_LT((c.solve(w) - direct).norm(), 1e-12 * direct.norm());
}

// Beams of the DE model whose ends (reference positions) lie on either side of z = z0.
Index beams_crossing(const DemModel& de, double z0) {
  const MatX3d& x = de.particles().reference;
  Index n = 0;
  for (Index b = 0; b < de.num_beams(); ++b)
    n += (x(de.beams().pairs(b, 0), 2) - z0) * (x(de.beams().pairs(b, 1), 2) - z0) < 0 ? 1 : 0;
  return n;
}

// The block's lower half (z < 0.04) substituted, then its upper half: the second event's
// record.
EventRecord halves_substituted(Simulation& sim) {
  const double dt = sim.stable_step();
  sim.start(dt);
  sim.substitute_now(elements_in(sim, 0.0, 0.04), dt);
  sim.start(sim.stable_step());
  return sim.substitute_now(elements_in(sim, 0.04, 0.08), sim.stable_step());
}

// Beams crossing the junction z = 0.04 and planes inside each half, a few radii from the
// junction and from the ends.
struct Crossings {
  Index junction = 0, inside_old = 0, inside_new = 0;
  double inside() const { return static_cast<double>(std::min(inside_old, inside_new)); }
};
Crossings junction_crossings(const DemModel& de) {
  Crossings c{beams_crossing(de, 0.04), beams_crossing(de, 0.025), beams_crossing(de, 0.055)};
  std::printf("beams crossing z = 0.025: %lld, the junction z = 0.04: %lld, z = 0.055: %lld\n",
              static_cast<long long>(c.inside_old), static_cast<long long>(c.junction),
              static_cast<long long>(c.inside_new));
  return c;
}

// The junction of an extend event is crossed by nearly as many beams as a plane inside
// either packing. The two wall layers that meet there do not interlock: bonded with the
// packings' own gap alone the junction had 19 beams here against 109 and 117 inside (a weak
// plane); bonded to the inside density it is limited by the pairs the wall layers offer
// within the cooker's reach (gap ≤ 0.4 (r_i + r_j)), about three quarters of it.
TEST(RemeshEvent, PerRegionExtendJunctionIsCrossedLikeThePackingsInside) {
  CaseFile c = block_case(Coalescence::extend);
  c.remesh.packing = PartSource::per_region;
  Simulation sim(c, fs::path(FDEM_DATA_DIR));
  ASSERT_GT(halves_substituted(sim).des_added, 100);
  const Crossings x = junction_crossings(*sim.de());
  EXPECT_GT(static_cast<double>(x.junction), 0.7 * x.inside());
}

// Cut from one packing of the block (remesh.packing template, the default), the two parts
// of an extend event are one lattice: the model's beams are exactly the template's bonds
// between the DEs it holds, and the junction is crossed by as many beams as the planes
// inside.
// With every element DE: every template DE is a DE once, every template bond a beam once.
void expect_beams_are_the_template_bonds(const Simulation& sim, const PackingTemplate& t) {
  const std::vector<Index>& ids = sim.de_template_ids();
  ASSERT_EQ(static_cast<Index>(ids.size()), t.size());
  std::set<std::pair<Index, Index>> model, packing;
  const MatX2i& pairs = sim.de()->beams().pairs;
  for (Index b = 0; b < pairs.rows(); ++b) {
    const Index i = ids[static_cast<std::size_t>(pairs(b, 0))];
    const Index j = ids[static_cast<std::size_t>(pairs(b, 1))];
    ASSERT_GE(std::min(i, j), 0);
    model.insert({std::min(i, j), std::max(i, j)});
  }
  for (Index b = 0; b < t.packing.num_bonds(); ++b)
    packing.insert({t.packing.pairs(b, 0), t.packing.pairs(b, 1)});
  EXPECT_EQ(static_cast<Index>(model.size()), pairs.rows()); // no beam twice
  EXPECT_EQ(model, packing);
}

TEST(RemeshEvent, TemplateExtendPartsAreOnePacking) {
  Simulation sim(block_case(Coalescence::extend), fs::path(FDEM_DATA_DIR));
  ASSERT_GT(halves_substituted(sim).des_added, 100);
  const PackingTemplate* t = sim.packing_template();
  ASSERT_NE(t, nullptr);
  expect_beams_are_the_template_bonds(sim, *t);
  const Crossings x = junction_crossings(*sim.de());
  EXPECT_GT(static_cast<double>(x.junction), 0.9 * x.inside());
}

// A junction beam of an extend event starts with the strain the FE field has along it,
// like the beams inside the new part. The block is pulled along z (base held) and its
// lower half is DE; the upper neighbours are then substituted. The old DEs that were
// coupled to the replaced faces have moved and rolled with the dynamics of the coupling,
// away from where the FE field puts them; bonded at their reference configuration the
// junction beams took that mismatch as strain (and the compatibility correction, which
// holds the old DEs, added its own change to them).
// The block of block_case() at rest, base held, top pulled along z from rest to 2 m/s
// over 20 µs.
CaseFile pulled_block() {
  CaseFile c = block_case(Coalescence::extend);
  c.initial_velocity = {0, 0, 0};
  BoundarySection hold;
  hold.name = "hold";
  hold.kind = ConditionKind::fixed;
  hold.point = {0, 0, 0};
  BoundarySection pull;
  pull.name = "pull";
  pull.kind = ConditionKind::velocity;
  pull.point = {0, 0, 0.08};
  pull.components = {"z"};
  pull.function = FunctionKind::ramp;
  pull.t0 = 0;
  pull.t1 = 2e-5;
  pull.v0 = 0;
  pull.v1 = 2.0;
  c.boundary_conditions = {hold, pull};
  return c;
}

// Pulls the block 40 steps, makes its lower half (z < 0.04) DE, and runs `steps` more
// steps coupled; returns the step.
double lower_half_substituted(Simulation& sim, int steps) {
  double dt = sim.stable_step();
  sim.start(dt);
  for (int k = 0; k < 40; ++k) sim.step(dt);
  sim.substitute_now(elements_in(sim, 0.0, 0.04), dt);
  dt = sim.stable_step();
  sim.start(dt);
  for (int k = 0; k < steps; ++k) sim.step(dt);
  return dt;
}

TEST(RemeshEvent, ExtendJunctionBeamsStartWithTheFeStrainAlongThem) {
  Simulation sim(pulled_block(), fs::path(FDEM_DATA_DIR));
  lower_half_substituted(sim, 150);
  const Index n_old = sim.de()->num_particles();
  const std::vector<Index> fresh = elements_in(sim, 0.04, 0.06);
  // The FE strain at each new DE's place, read before the elements go.
  const ElementLocator locator(sim.fe().mesh, fresh);
  const MatX3d u_fe = sim.fe_state().u;
  const FemModel& fe = sim.fe();
  const EventRecord ev = sim.substitute_now(fresh, sim.stable_step());
  ASSERT_GT(ev.des_added, 50);
  const DemModel& de = *sim.de();
  const MatX3d& x0 = de.particles().reference;
  double err_junction = 0, err_inside = 0, strain = 0;
  Index n_junction = 0, n_inside = 0;
  for (Index b = 0; b < de.num_beams(); ++b) {
    const Index i = de.beams().pairs(b, 0), j = de.beams().pairs(b, 1);
    if (j < n_old) continue; // an old beam
    const Vec3 mid = 0.5 * (x0.row(i) + x0.row(j)).transpose();
    const ElementPoint ep = locator.locate(mid);
    const Mat3 g = field_gradient(fe.mesh, u_fe, ep.element, ep.xi);
    const Vec3 e = (x0.row(j) - x0.row(i)).normalized().transpose();
    const double expected = e.dot(0.5 * (g + g.transpose()) * e);
    const double got = de.beam_response(b).elongation / de.beams().section[b].length;
    const double err = std::abs(got - expected);
    if (i < n_old) {
      err_junction += err;
      ++n_junction;
    } else {
      err_inside += err;
      ++n_inside;
    }
    strain += std::abs(expected);
  }
  ASSERT_GT(n_junction, 20);
  err_junction /= static_cast<double>(n_junction);
  err_inside /= static_cast<double>(n_inside);
  strain /= static_cast<double>(n_junction + n_inside);
  std::printf("mean FE strain along the new beams %.3g; mean error: junction %.3g, inside %.3g\n",
              strain, err_junction, err_inside);
  ASSERT_GT(strain, 1e-4); // the block is strained
  EXPECT_LT(err_junction, 1.5 * err_inside + 0.05 * strain);
}

// An extension starts from the state it replaces: the FE nodes that stay keep their
// velocities, every row of the new coupling (carried over, moved, or new) holds at once,
// so the first coupled step has no mismatch to take out as an impulse, and the beams
// leave the new DEs and the old ones at the junction balanced (they were not: the removal
// recomputed the interface nodes' velocities without the removed elements' and the
// coupling's forces, and the old DEs at the junction kept the place where the coupling
// force, now gone, had held them).
TEST(RemeshEvent, AnExtensionKeepsTheVelocitiesMeetsEveryRowAndBalancesTheJunction) {
  Simulation sim(pulled_block(), fs::path(FDEM_DATA_DIR));
  lower_half_substituted(sim, 150);
  const Index n_old = sim.de()->num_particles();
  const MatX3d v_fe = sim.fe_state().v;
  double v_scale = 0;
  for (Index i = 0; i < v_fe.rows(); ++i) v_scale = std::max(v_scale, v_fe.row(i).norm());
  ASSERT_GT(v_scale, 0.1);
  ASSERT_LT(sim.coupling().max_velocity_mismatch(sim.fe_state(), *sim.de(), false),
            1e-12 * v_scale);
  const EventRecord ev = sim.substitute_now(elements_in(sim, 0.04, 0.06), sim.stable_step());
  ASSERT_GT(ev.des_added, 50);
  const FemState& fs = sim.fe_state();
  Index changed = 0;
  for (Index i = 0; i < fs.v.rows(); ++i)
    if (fs.node_active[static_cast<std::size_t>(i)] && fs.v.row(i) != v_fe.row(i)) ++changed;
  EXPECT_EQ(changed, 0);
  const DemModel& de = *sim.de();
  const double mismatch = sim.coupling().max_velocity_mismatch(fs, de, false);
  // Net beam force on each free DE that is new or ends a junction beam, against the mean
  // axial force of the beams on them.
  const Index n = de.num_particles();
  std::vector<std::uint8_t> watched(static_cast<std::size_t>(n), 0), held(watched);
  for (Index p = n_old; p < n; ++p) watched[static_cast<std::size_t>(p)] = 1;
  for (Index b = 0; b < de.num_beams(); ++b)
    if (de.beams().pairs(b, 0) < n_old && de.beams().pairs(b, 1) >= n_old)
      watched[static_cast<std::size_t>(de.beams().pairs(b, 0))] = 1;
  for (const CouplingPoint& cp : sim.coupling().interface().points)
    held[static_cast<std::size_t>(cp.particle)] = 1;
  for (Index p = 0; p < n; ++p)
    for (int c = 0; c < 3; ++c)
      if (de.translation_prescribed(p, c)) held[static_cast<std::size_t>(p)] = 1;
  MatX3d f = MatX3d::Zero(n, 3);
  double axial = 0;
  Index counted = 0;
  for (Index b = 0; b < de.num_beams(); ++b) {
    if (de.beams().broken[static_cast<std::size_t>(b)]) continue;
    const BeamResponse r = de.beam_response(b);
    const Index i = de.beams().pairs(b, 0), j = de.beams().pairs(b, 1);
    f.row(i) += r.force_i.transpose();
    f.row(j) -= r.force_i.transpose();
    if (watched[static_cast<std::size_t>(i)] || watched[static_cast<std::size_t>(j)]) {
      axial += std::abs(r.axial_force);
      ++counted;
    }
  }
  ASSERT_GT(counted, 100);
  axial /= static_cast<double>(counted);
  double worst = 0;
  Index free_watched = 0;
  for (Index p = 0; p < n; ++p) {
    if (!watched[static_cast<std::size_t>(p)] || held[static_cast<std::size_t>(p)]) continue;
    worst = std::max(worst, f.row(p).norm());
    ++free_watched;
  }
  std::printf("after the extension: row mismatch %.3g m/s (velocities up to %.3g m/s); net beam "
              "force on %ld free new or junction DEs up to %.3g N, mean axial force %.3g N\n",
              mismatch, v_scale, static_cast<long>(free_watched), worst, axial);
  ASSERT_GT(free_watched, 20);
  EXPECT_LT(mismatch, 1e-9 * v_scale);
  EXPECT_LT(worst, 0.05 * axial);
}

// Largest relative gap (|x_i − x_j| / (r_i + r_j) − 1, reference positions) of the beams
// with both ends in [first, last).
double largest_gap(const DemModel& de, Index first, Index last) {
  const MatX3d& x = de.particles().reference;
  const Eigen::VectorXd& r = de.particles().radius;
  double g = 0.0;
  for (Index b = 0; b < de.num_beams(); ++b) {
    const Index i = de.beams().pairs(b, 0), j = de.beams().pairs(b, 1);
    if (i < first || j >= last) continue;
    g = std::max(g, (x.row(i) - x.row(j)).norm() / (r[i] + r[j]) - 1.0);
  }
  return g;
}

// An extension part is bonded by the calibration entry's gap factor (de.bond_rule
// calibrated, the default), not by the one a small first region needed to reach the
// coordination target through its walls (de.bond_rule coordination reuses that one).
TEST(RemeshEvent, ExtensionPartsAreBondedByTheCalibratedGapFactor) {
  const CaseFile base = block_case(Coalescence::extend);
  const CalibrationCache cache =
      CalibrationCache::open(fs::path(FDEM_DATA_DIR) / base.de.calibration_cache);
  const auto entry =
      cache.find(calibration_key(calibration::recipe_by_name(base.de.recipe), base.de.nu_mu,
                                 base.material.young, base.material.poisson));
  ASSERT_TRUE(entry.has_value());
  double gap_first = 0.0;
  for (const BondRule rule : {BondRule::calibrated, BondRule::coordination}) {
    CaseFile c = base;
    c.de.bond_rule = rule;
    c.remesh.packing = PartSource::per_region; // the rule is for parts packed on their own
    Simulation sim(c, fs::path(FDEM_DATA_DIR));
    const double dt = sim.stable_step();
    sim.start(dt);
    sim.substitute_now(elements_in(sim, 0.0, 0.02), dt); // 40 x 40 x 20 mm, r = 2.5 mm
    const Index n_first = sim.de()->num_particles();
    gap_first = largest_gap(*sim.de(), 0, n_first);
    sim.start(sim.stable_step());
    sim.substitute_now(elements_in(sim, 0.02, 0.06), sim.stable_step());
    const Index n = sim.de()->num_particles();
    const double gap_new = largest_gap(*sim.de(), n_first, n);
    std::printf("%s: first region bonded up to a gap of %.4f, extension part up to %.4f "
                "(calibrated %.4f)\n",
                rule == BondRule::calibrated ? "calibrated" : "coordination", gap_first, gap_new,
                entry->bond_gap_factor);
    if (rule == BondRule::calibrated) {
      EXPECT_LE(gap_new, entry->bond_gap_factor * (1 + 1e-12));
      EXPECT_GT(gap_new, 0.9 * entry->bond_gap_factor);
    } else {
      EXPECT_GT(gap_new, 1.2 * entry->bond_gap_factor);
    }
  }
  EXPECT_GT(gap_first, 1.2 * entry->bond_gap_factor); // the walls of the thin first region
}

// A checkpoint taken after an extend event (its junction beams relaxed off their
// references) continues bitwise in a Simulation restored from it.
TEST(RemeshEvent, StateAfterAnExtendEventRestoresBitwise) {
  const CaseFile c = pulled_block();
  Simulation sim(c, fs::path(FDEM_DATA_DIR));
  double dt = lower_half_substituted(sim, 100);
  sim.substitute_now(elements_in(sim, 0.04, 0.06), dt);
  dt = sim.stable_step();
  sim.start(dt);
  for (int k = 0; k < 10; ++k) sim.step(dt);
  StateArchive saved;
  sim.save_state(saved);
  EXPECT_TRUE(saved.has("sim/de/rest"));
  EXPECT_GT(saved.integers("sim/de/rest_beam").size(), 20u);
  const auto copy = test::restored_beside(sim, c, saved, dt, 100);
  StateArchive a, b;
  sim.save_state(a);
  copy->save_state(b);
  EXPECT_TRUE(a.differences(b).empty()) << a.differences(b).front();
}

// Two new elements that touch each other only along an edge, where an element of the
// existing region fills one of the other two places around the edge: the merged region is
// packable, the new elements alone are not. The event extends the region with the fourth
// element around the edge (kept DEs in place, their beams kept) instead of repacking the
// merged region, which lost its crack and interpolated the old fields across it.
TEST(RemeshEvent, ExtendWithNewElementsTouchingAlongAnEdgeKeepsTheRegion) {
  Simulation sim(block_case(Coalescence::extend), fs::path(FDEM_DATA_DIR));
  const double dt = sim.stable_step();
  sim.start(dt);
  // Cell (i, j) of the layer 0.04 < z < 0.05.
  const auto cell = [&](int i, int j) {
    for (const Index e : elements_in(sim, 0.04, 0.05)) {
      const Vec3 c = element_centroid(sim.fe().mesh, e);
      if (std::floor(c.x() / 0.01) == i && std::floor(c.y() / 0.01) == j) return e;
    }
    return Index{-1};
  };
  std::vector<Index> first = elements_in(sim, 0.0, 0.04);
  first.push_back(cell(1, 0));
  sim.substitute_now(first, dt);
  const Index n_first = sim.de()->num_particles();
  const MatX2i first_pairs = sim.de()->beams().pairs;
  const MatX3d first_reference = sim.de()->particles().reference;
  const std::vector<Index> diagonal{cell(0, 0), cell(1, 1)};
  const Index fourth = cell(0, 1);
  sim.start(sim.stable_step());
  const EventRecord ev = sim.substitute_now(diagonal, sim.stable_step());
  EXPECT_EQ(ev.elements_removed, 3); // the two and cell (0, 1)
  EXPECT_FALSE(sim.fe_state().element_active[static_cast<std::size_t>(fourth)]);
  EXPECT_EQ(sim.de()->num_particles(), n_first + ev.des_added);
  EXPECT_EQ(sim.de()->particles().reference.topRows(n_first), first_reference);
  EXPECT_EQ(sim.de()->beams().pairs.topRows(first_pairs.rows()), first_pairs);
}

// The reduced notched plate: the first substitution comes before any beam breaks, more
// follow and coalesce, and the crack runs across the ligament, perpendicular to the load.
TEST(NotchedPlateCase, SubstitutesThenCracksAcrossTheCentre) {
  RunOptions o;
  o.case_file = kCases / "small" / "02_notched_plate.yaml";
  o.output = fs::path(FDEM_TEST_TMP) / "notched_plate_small";
  const RunSummary s = run_case(o);
  ASSERT_GE(s.n_events, 2);
  // The energy budget closes through the events (the events' own jumps are reported
  // apart, in /events/energy_jump), and no event changes the total energy by 2 % or more.
  EXPECT_LT(s.energy_balance_error, 5e-3);
  EXPECT_LT(s.worst_energy_jump, 0.02);
  const auto f = h5::File::open_read(o.output / "results.h5");
  const std::vector<double> ev = f.read_vector<double>("/events/time");
  const std::vector<double> t = f.read_vector<double>("/history/time");
  const Eigen::MatrixXd counts =
      f.read_matrix<double>("/history/series/fe_de_counts", h5::Dim("T"), h5::Dim(3));
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] <= ev.front()) {
      EXPECT_EQ(counts(static_cast<Index>(k), 2), 0.0) << "t = " << t[k];
    }
  ASSERT_GT(s.n_beams_broken, 10);
  // Broken-beam midpoints of the last frame. The crack: those within 0.25 m (2.5
  // elements) in x of their median, which must hold nearly all of them, lie centred on
  // the notches at x = 1.5 m and run across the width (y), narrow in x. The few others are
  // damage where the bulk itself reaches the substitution and failure strains late in
  // the run (the nominal strain of the pulled plate is 0.0065 at 10 ms, 0.008 at the end)
  // before the crack has cut the plate.
  const std::vector<std::string> frames = f.children("/frames");
  std::string last = frames.front();
  for (const auto& k : frames)
    if (std::stoi(k) > std::stoi(last)) last = k;
  const MatX3d x = f.read_matrix<double, 3>("/frames/" + last + "/de/position", h5::Dim("N"), 3);
  const MatX2i pairs = f.read_matrix<Index, 2>("/frames/" + last + "/beams/pairs", h5::Dim("M"), 2);
  const std::vector<std::uint8_t> broken =
      f.read_vector<std::uint8_t>("/frames/" + last + "/beams/broken");
  std::vector<Vec3> mid;
  std::vector<double> xs;
  for (Index b = 0; b < pairs.rows(); ++b)
    if (broken[static_cast<std::size_t>(b)]) {
      mid.push_back(0.5 * (x.row(pairs(b, 0)) + x.row(pairs(b, 1))).transpose());
      xs.push_back(mid.back().x());
    }
  std::nth_element(xs.begin(), xs.begin() + static_cast<std::ptrdiff_t>(xs.size() / 2), xs.end());
  const double median = xs[xs.size() / 2];
  // The crack cuts the DE region: of the beams that cross the plane x = median, intact ones
  // would hold the two sides together.
  Index crossing = 0, crossing_broken = 0;
  for (Index b = 0; b < pairs.rows(); ++b)
    if ((x(pairs(b, 0), 0) - median) * (x(pairs(b, 1), 0) - median) < 0) {
      ++crossing;
      crossing_broken += broken[static_cast<std::size_t>(b)] ? 1 : 0;
    }
  std::printf("beams across x = %.3f m: %ld, broken %ld\n", median, long(crossing),
              long(crossing_broken));
  ASSERT_GE(crossing, 10);
  EXPECT_GE(crossing_broken, 0.9 * static_cast<double>(crossing));
  std::vector<Vec3> crack;
  for (const Vec3& m : mid)
    if (std::abs(m.x() - median) < 0.25) crack.push_back(m);
  Vec3 mean = Vec3::Zero();
  for (const Vec3& m : crack) mean += m / static_cast<double>(crack.size());
  Mat3 cov = Mat3::Zero();
  double y_lo = 1e9, y_hi = -1e9;
  for (const Vec3& m : crack) {
    cov += (m - mean) * (m - mean).transpose() / static_cast<double>(crack.size());
    y_lo = std::min(y_lo, m.y());
    y_hi = std::max(y_hi, m.y());
  }
  const double share = static_cast<double>(crack.size()) / static_cast<double>(mid.size());
  std::printf("crack: %zu of %zu broken beams (%.2f), centre x = %.3f m, y from %.3f to %.3f m, "
              "sd x %.3f y %.3f\n",
              crack.size(), mid.size(), share, mean.x(), y_lo, y_hi, std::sqrt(cov(0, 0)),
              std::sqrt(cov(1, 1)));
  EXPECT_GT(share, 0.85);
  EXPECT_NEAR(mean.x(), 1.5, 0.3);
  EXPECT_GT(y_hi - y_lo, 0.6);
  EXPECT_GT(cov(1, 1), 2.0 * cov(0, 0));
}

// The reduced Kalthoff-Winkler case: the first substitution happens at the notch tip and
// not before the dilatational wave from the impacted edge can reach it.
TEST(KalthoffCase, FirstSubstitutionAtTheTipAfterTheWaveArrives) {
  RunOptions o;
  o.case_file = kCases / "small" / "03_kalthoff.yaml";
  o.output = fs::path(FDEM_TEST_TMP) / "kalthoff_small";
  const RunSummary s = run_case(o);
  ASSERT_GE(s.n_events, 1);
  EXPECT_LT(s.worst_energy_jump, 0.02);
  const auto f = h5::File::open_read(o.output / "results.h5");
  const std::vector<double> ev = f.read_vector<double>("/events/time");
  // c_d = sqrt((lambda + 2 mu) / rho); the impact edge x = 0 is 50 mm from the tip.
  const double e = 190e9, nu = 0.3, rho = 8000;
  const double cd = std::sqrt(e * (1 - nu) / ((1 + nu) * (1 - 2 * nu)) / rho);
  EXPECT_GE(ev.front(), 0.05 / cd);
  // The DEs of the first frame that has any are around the tip (x = 50, y = 25 mm).
  std::vector<std::string> frames = f.children("/frames");
  std::sort(frames.begin(), frames.end(),
            [](const std::string& a, const std::string& b) { return std::stoi(a) < std::stoi(b); });
  for (const std::string& k : frames) {
    // Every frame holds a DE part, empty before the first event.
    const MatX3d x = f.read_matrix<double, 3>("/frames/" + k + "/de/position", h5::Dim("N"), 3);
    if (x.rows() == 0) continue;
    const Vec3 c = x.colwise().mean().transpose();
    std::printf("first DE frame %s: %lld DEs centred at (%.1f, %.1f) mm\n", k.c_str(),
                static_cast<long long>(x.rows()), 1e3 * c.x(), 1e3 * c.y());
    EXPECT_LT(std::hypot(c.x() - 0.05, c.y() - 0.025), 0.02);
    break;
  }
}

// The message of the InputError setting up the case throws (empty: none).
std::string setup_refusal(const CaseFile& c) {
  try {
    Simulation sim(c, fs::path(FDEM_DATA_DIR));
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

// A body whose one packing would be absurdly large is refused when the case is set up,
// with the way out named, not at the first event in the middle of a run.
TEST(RemeshEvent, TemplateTooLargeToPackIsRefusedAtTheStart) {
  CaseFile c = block_case(Coalescence::extend);
  c.remesh.template_mode = TemplateMode::whole;
  c.de.radius_mean = 2e-5; // ~10⁹ spheres in the block
  const std::string what = setup_refusal(c);
  EXPECT_NE(what.find("remesh.packing template"), std::string::npos) << what;
  EXPECT_NE(what.find("per_region"), std::string::npos) << what;
}

// Made on demand, the template is refused at the start when one of its tiles alone is too
// large to pack (elements far larger than the DEs), and not when the body is.
TEST(RemeshEvent, TemplateTileTooLargeToPackIsRefusedAtTheStart) {
  CaseFile c = block_case(Coalescence::extend);
  c.de.radius_mean = 2e-5; // ~10⁹ spheres in the block, ~10⁷ in one 10 mm element
  EXPECT_EQ(setup_refusal(c), "");
  c.de.radius_mean = 4e-6; // ~10⁹ in one element
  const std::string what = setup_refusal(c);
  EXPECT_NE(what.find("tile"), std::string::npos) << what;
  EXPECT_NE(what.find("radius"), std::string::npos) << what;
}

// Made on demand in tiles of 2 x 2 x 2 elements, the template serves the events as one
// packing would: after both halves of the block are substituted the model's beams are
// exactly the template's bonds (those across the tiles' seams included), and a state saved
// after the events restores bitwise (the tiles are packed again in the order saved).
TEST(RemeshEvent, TiledTemplateServesEventsAsOnePackingAndRestoresBitwise) {
  CaseFile c = pulled_block();
  c.remesh.template_tile_size = 0.02;
  Simulation sim(c, fs::path(FDEM_DATA_DIR));
  double dt = lower_half_substituted(sim, 50);
  const PackingTemplate* t = sim.packing_template();
  ASSERT_NE(t, nullptr);
  ASSERT_GT(t->tiles.num_tiles(), 4);
  const std::size_t tiles_after_one = t->tile_order.size();
  EXPECT_LT(tiles_after_one, static_cast<std::size_t>(t->tiles.num_tiles()));
  sim.substitute_now(elements_in(sim, 0.04, 0.08), dt);
  EXPECT_EQ(t->tile_order.size(), static_cast<std::size_t>(t->tiles.num_tiles()));
  expect_beams_are_the_template_bonds(sim, *t);

  dt = sim.stable_step();
  sim.start(dt);
  for (int k = 0; k < 10; ++k) sim.step(dt);
  StateArchive saved;
  sim.save_state(saved);
  Simulation copy(c, fs::path(FDEM_DATA_DIR));
  copy.restore_state(saved);
  ASSERT_NE(copy.packing_template(), nullptr);
  EXPECT_EQ(copy.packing_template()->packing.position, t->packing.position);
  EXPECT_EQ(copy.packing_template()->packing.pairs, t->packing.pairs);
  for (int k = 0; k < 50; ++k) {
    sim.step(dt);
    copy.step(dt);
  }
  EXPECT_EQ(sim.de()->particles().position, copy.de()->particles().position);
  StateArchive a, b;
  sim.save_state(a);
  copy.save_state(b);
  EXPECT_TRUE(a.differences(b).empty()) << a.differences(b).front();
}
