// A DE model grown by a remeshing event (old DEs and beams first, new ones after) keeps
// what its predecessor computed: the beams as bonded and the contact candidates, searched
// only around the added DEs. These tests hold the grown model to the one built from
// scratch, bit for bit, and the partial searches to the full search they stand for.
#include "solver/dem/contact_detection.hpp"
#include "solver/dem/dem_model.hpp"
#include "tests/solver/dem/lattices.hpp"

#include <gtest/gtest.h>

#include <array>
#include <map>
#include <memory>
#include <random>
#include <set>

namespace fdem {
namespace {

struct Cloud {
  MatX3d position;
  Eigen::VectorXd radius;
};

// n spheres of radii in [0.7, 1.3] r at random in a box of about n packed spheres, so each
// has a few neighbours within reach and some overlap.
Cloud random_cloud(Index n, double r, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double side = 2.0 * r * std::cbrt(static_cast<double>(n));
  Cloud c{MatX3d(n, 3), Eigen::VectorXd(n)};
  for (Index p = 0; p < n; ++p) {
    c.position.row(p) << side * unit(rng), side * unit(rng), 0.5 * side * unit(rng);
    c.radius[p] = r * (0.7 + 0.6 * unit(rng));
  }
  return c;
}

struct BeamIndex {
  MatX2i pairs;
  std::vector<Index> offset, entry;
};

// Beams between every third pair of near neighbours, with the per-particle incidence the
// DE model keeps (BeamSet).
BeamIndex some_beams(const Cloud& c) {
  ContactCandidates all;
  BeamIndex none{MatX2i(0, 2), std::vector<Index>(c.position.rows() + 1, 0), {}};
  find_contact_candidates(c.position, c.radius, 0.0, none.pairs, none.offset, none.entry, all);
  std::vector<std::array<Index, 2>> chosen;
  for (Index k = 0; k < all.size(); k += 3) chosen.push_back({all.first[k], all.second[k]});
  BeamIndex b;
  b.pairs.resize(static_cast<Index>(chosen.size()), 2);
  for (std::size_t k = 0; k < chosen.size(); ++k)
    b.pairs.row(static_cast<Index>(k)) << chosen[k][0], chosen[k][1];
  const BeamSet set = make_beams(c.position, std::vector<Quat>(c.position.rows(), Quat::Identity()),
                                 c.radius, b.pairs, test::default_parameters().beam);
  b.offset = set.incidence_offset;
  b.entry = set.incidence;
  return b;
}

TEST(ContactDetection, PairsNearFlaggedOnesAreTheFullSearchRestrictedToThem) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const Cloud c = random_cloud(600, 1e-3, seed);
    const BeamIndex b = some_beams(c);
    const double reach = 0.3e-3;
    ContactCandidates full;
    find_contact_candidates(c.position, c.radius, reach, b.pairs, b.offset, b.entry, full);
    std::mt19937 rng(seed + 10);
    std::vector<std::uint8_t> flagged(600);
    for (auto& f : flagged) f = std::uniform_int_distribution<int>(0, 9)(rng) == 0;
    const ContactPairs near =
        find_pairs_near(c.position, c.radius, reach, flagged, b.pairs, b.offset, b.entry);
    ContactPairs expected;
    for (Index k = 0; k < full.size(); ++k)
      if (flagged[static_cast<std::size_t>(full.first[k])] ||
          flagged[static_cast<std::size_t>(full.second[k])]) {
        expected.first.push_back(full.first[k]);
        expected.second.push_back(full.second[k]);
        expected.beam.push_back(full.beam[k]);
      }
    ASSERT_GT(expected.size(), 20) << seed;
    EXPECT_EQ(near.first, expected.first) << seed;
    EXPECT_EQ(near.second, expected.second) << seed;
    EXPECT_EQ(near.beam, expected.beam) << seed;
  }
}

// The extended list for a grown set, after the old particles moved since their list was
// built: every pair that can touch while no particle has moved more than skin/2 from
// where its list began is in it, ascending, with the full search's beam tags and a
// per-particle index that lists each pair at both ends.
TEST(ContactDetection, ExtendedListIsAVerletListOfTheGrownSet) {
  const double skin = 0.25e-3;
  for (const unsigned seed : {4u, 5u}) {
    const Cloud c = random_cloud(800, 1e-3, seed);
    const Index first_new = 500;
    Cloud old{c.position.topRows(first_new), c.radius.head(first_new)};
    // The old list at the old positions, then the old particles move by up to 0.45 skin.
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> pm(-1.0, 1.0);
    MatX3d at_build = old.position;
    for (Index p = 0; p < first_new; ++p)
      at_build.row(p) +=
          (0.45 * skin / std::sqrt(3.0)) * Vec3(pm(rng), pm(rng), pm(rng)).transpose();
    const BeamIndex b = some_beams(c);
    MatX2i old_pairs(0, 2);
    std::vector<Index> old_offset(first_new + 1, 0), old_entry;
    ContactCandidates before;
    find_contact_candidates(at_build, old.radius, skin, old_pairs, old_offset, old_entry, before);
    // Old beams in the old list are tagged by the caller's rule (old beams keep their
    // indices): here the grown set's beams all have a new end, so none is.
    MatX2i grown_pairs(0, 2);
    std::vector<std::array<Index, 2>> kept;
    for (Index k = 0; k < b.pairs.rows(); ++k)
      if (b.pairs(k, 1) >= first_new) kept.push_back({b.pairs(k, 0), b.pairs(k, 1)});
    grown_pairs.resize(static_cast<Index>(kept.size()), 2);
    for (std::size_t k = 0; k < kept.size(); ++k)
      grown_pairs.row(static_cast<Index>(k)) << kept[k][0], kept[k][1];
    const BeamSet beams = make_beams(c.position, std::vector<Quat>(800, Quat::Identity()), c.radius,
                                     grown_pairs, test::default_parameters().beam);
    ContactCandidates grown;
    extend_contact_candidates(c.position, c.radius, first_new, grown_pairs, beams.incidence_offset,
                              beams.incidence, before, grown);
    ASSERT_EQ(grown.position_at_build.rows(), 800);
    EXPECT_EQ(grown.skin, skin);
    std::set<std::array<Index, 2>> listed;
    for (Index k = 0; k < grown.size(); ++k) {
      ASSERT_LT(grown.first[k], grown.second[k]);
      if (k > 0) {
        ASSERT_TRUE(grown.first[k - 1] < grown.first[k] || (grown.first[k - 1] == grown.first[k] &&
                                                            grown.second[k - 1] < grown.second[k]));
      }
      listed.insert({grown.first[k], grown.second[k]});
    }
    // Worst admissible motion: every particle skin/2 from where its list began, towards
    // each other: a pair closer than r_i + r_j + skin at those starting points must be listed.
    Index checked = 0;
    for (Index i = 0; i < 800; ++i)
      for (Index j = i + 1; j < 800; ++j) {
        const double d = (grown.position_at_build.row(j) - grown.position_at_build.row(i)).norm();
        if (d < c.radius[i] + c.radius[j] + skin) {
          ++checked;
          EXPECT_TRUE(listed.count({i, j})) << seed << ": pair " << i << ", " << j;
        }
      }
    EXPECT_GT(checked, 200);
    // Beam tags as a full search gives them, and both ends index every pair.
    ContactCandidates full;
    find_contact_candidates(c.position, c.radius, skin, grown_pairs, beams.incidence_offset,
                            beams.incidence, full);
    std::map<std::array<Index, 2>, Index> tag;
    for (Index k = 0; k < full.size(); ++k) tag[{full.first[k], full.second[k]}] = full.beam[k];
    for (Index k = 0; k < grown.size(); ++k) {
      const auto it = tag.find({grown.first[k], grown.second[k]});
      EXPECT_EQ(grown.beam[k], it == tag.end() ? grown.beam[k] : it->second);
    }
    Index tagged = 0;
    for (Index k = 0; k < grown.size(); ++k) tagged += grown.beam[k] >= 0;
    EXPECT_EQ(tagged, grown_pairs.rows());
    ASSERT_EQ(grown.offset.size(), 801u);
    for (Index p = 0; p < 800; ++p)
      for (Index q = grown.offset[p]; q < grown.offset[p + 1]; ++q) {
        const Index k = grown.entry[q] >> 1;
        EXPECT_EQ((grown.entry[q] & 1) ? grown.second[k] : grown.first[k], p);
      }
    // Old particles moved more than skin/2: the list is the full search's.
    MatX3d far = c.position;
    far.row(0) = at_build.row(0) + Vec3(0.6 * skin, 0.0, 0.0).transpose();
    ContactCandidates rebuilt, expected;
    extend_contact_candidates(far, c.radius, first_new, grown_pairs, beams.incidence_offset,
                              beams.incidence, before, rebuilt);
    find_contact_candidates(far, c.radius, skin, grown_pairs, beams.incidence_offset,
                            beams.incidence, expected);
    EXPECT_EQ(rebuilt.first, expected.first);
    EXPECT_EQ(rebuilt.second, expected.second);
    EXPECT_EQ(rebuilt.entry, expected.entry);
  }
}

// A lattice whose upper layers are added to a model that has run: built as a growth of
// it, the new model has the beams, forces, stable step and motion of one built from the
// same DE set from scratch, bit for bit, through contacts and breakage.
TEST(DemDynamics, ModelGrownFromItsPredecessorRunsAsOneBuiltFromScratch) {
  auto l = test::cubic(6, 6, 5, 2e-3, 0.1, 0.5, 21);
  const Index n = l.radius.size(), first_new = 6 * 6 * 3;
  const auto [old_pairs, all_pairs] = test::old_beams_first(l.pairs, first_new);
  DemParameters params = test::default_parameters();
  params.contact = true;
  params.failure = FailureCriterion::axial_strain(2e-3);
  const std::vector<std::uint8_t> no_flags;

  // The old part runs with its lowest layer pulled off, so beams break, and its middle
  // layer's spheres knock into each other.
  DemModel old(l.position.topRows(first_new), l.radius.head(first_new), old_pairs, params);
  // A junction beam relaxed away from its reference (CoupledModel::rebond_beams), as it
  // will be in the grown model.
  const Vec3 rest_i = l.position.row(all_pairs(0, 0)).transpose() + Vec3(1e-6, 0, 0);
  const Vec3 rest_j = l.position.row(all_pairs(0, 1)).transpose();
  old.rebond_beam(0, rest_i, Quat::Identity(), rest_j, Quat::Identity());
  std::vector<Index> bottom, even, odd;
  for (Index p = 0; p < 36; ++p) bottom.push_back(p);
  for (Index p = 36; p < 72; p += 2) {
    even.push_back(p);
    odd.push_back(p + 1);
  }
  old.set_velocity(bottom, Vec3(0.0, 0.0, -20.0));
  old.set_velocity(even, Vec3(15.0, 0.0, 0.0)); // towards its odd neighbour along x
  old.set_velocity(odd, Vec3(-15.0, 0.0, 0.0));
  const auto in_middle = [](Index p) { return p >= 36 && p < 72; };
  for (Index b = 0; b < old.num_beams(); ++b)
    if (in_middle(old.beams().pairs(b, 0)) || in_middle(old.beams().pairs(b, 1))) old.break_beam(b);
  const double dt = 0.5 * old.critical_time_step();
  Index touched_before = 0;
  for (int s = 0; s < 200; ++s) {
    old.step(dt);
    touched_before = std::max(touched_before, old.num_contacts());
  }
  ASSERT_GT(old.num_broken_beams(), 10);
  ASSERT_GT(touched_before, 0);

  // The grown set: the old DEs where they are, the new ones at rest at their lattice sites.
  MatX3d position = l.position;
  position.topRows(first_new) = old.particles().position;
  std::vector<Quat> orientation(static_cast<std::size_t>(n), Quat::Identity());
  for (Index p = 0; p < first_new; ++p) orientation[p] = old.particles().orientation[p];
  MatX3d velocity = MatX3d::Zero(n, 3), spin = MatX3d::Zero(n, 3);
  velocity.topRows(first_new) = old.particles().velocity;
  spin.topRows(first_new) = old.particles().angular_velocity;
  const auto build = [&](const DemModel* from) {
    auto m = std::make_unique<DemModel>(l.position, l.radius, all_pairs, params, no_flags, from);
    m->rebond_beam(0, rest_i, Quat::Identity(), rest_j, Quat::Identity());
    for (Index b = 0; b < old.num_beams(); ++b)
      if (old.beams().broken[b]) m->break_beam(b);
    m->set_configuration(position, orientation);
    m->set_velocities(velocity, spin);
    if (from) m->continue_contact_candidates(*from);
    return m;
  };
  ASSERT_TRUE(build(nullptr)->extends(old));
  const auto scratch = build(nullptr), grown = build(&old);
  ASSERT_EQ(grown->num_broken_beams(), scratch->num_broken_beams());
  for (Index b = 0; b < scratch->num_beams(); ++b) {
    EXPECT_EQ(grown->beams().section[b].length, scratch->beams().section[b].length) << b;
    EXPECT_EQ(grown->beams().stiffness[b].bending, scratch->beams().stiffness[b].bending) << b;
    EXPECT_EQ(grown->beams().ends[b].perp_j, scratch->beams().ends[b].perp_j) << b;
    EXPECT_EQ(grown->beams().contact_distance[b], scratch->beams().contact_distance[b]) << b;
  }
  EXPECT_EQ(grown->contact_model().normal_stiffness(1e-3, 1e-5),
            scratch->contact_model().normal_stiffness(1e-3, 1e-5));
  EXPECT_EQ(grown->critical_time_step(first_new), scratch->critical_time_step(first_new));
  Index touched = 0;
  for (int s = 0; s < 300; ++s) {
    grown->step(dt);
    scratch->step(dt);
    touched = std::max(touched, scratch->num_contacts());
  }
  EXPECT_GT(touched, 0);
  EXPECT_EQ(grown->num_broken_beams(), scratch->num_broken_beams());
  EXPECT_EQ(grown->particles().position, scratch->particles().position);
  EXPECT_EQ(grown->particles().angular_velocity, scratch->particles().angular_velocity);
  EXPECT_EQ(grown->energies().kinetic(), scratch->energies().kinetic());
  EXPECT_NEAR(grown->energies().contact_elastic, scratch->energies().contact_elastic,
              1e-12 * (scratch->energies().elastic() + scratch->energies().kinetic()));
}

// A model whose first DEs differ from the predecessor's is not its growth.
TEST(DemDynamics, AModelOfOtherDesIsNotAGrowth) {
  const auto l = test::cubic(3, 3, 3, 2e-3, 0.1, 0.5, 8);
  const DemParameters params = test::default_parameters();
  const DemModel a(l.position, l.radius, l.pairs, params);
  Eigen::VectorXd radius = l.radius;
  radius[4] *= 1.01;
  MatX3d moved = l.position;
  moved(2, 1) += 1e-9;
  EXPECT_TRUE(DemModel(l.position, l.radius, l.pairs, params).extends(a));
  EXPECT_FALSE(DemModel(l.position, radius, l.pairs, params).extends(a));
  EXPECT_FALSE(DemModel(moved, l.radius, l.pairs, params).extends(a));
  EXPECT_FALSE(
      DemModel(l.position, l.radius, l.pairs.topRows(l.pairs.rows() - 1), params).extends(a));
  DemParameters other = params;
  other.beam.young *= 2.0;
  EXPECT_FALSE(DemModel(l.position, l.radius, l.pairs, other).extends(a));
}

} // namespace
} // namespace fdem
