// The DE set: selecting DEs keeps the beams between kept DEs with their broken flags and
// rest states renumbered, appending shifts the other set's beams, and a checkpoint of its
// topology restores it.
#include "shared/util/error.hpp"
#include "solver/common/state_archive.hpp"
#include "solver/model/de_set.hpp"

#include <gtest/gtest.h>

using namespace fdem;

namespace {

// Five DEs on a line, four beams 0-1, 1-2, 2-3, 3-4 (1-2 broken, 2-3 with a rest state).
DeSet chain() {
  DeSet d;
  d.resize(5);
  for (Index p = 0; p < 5; ++p) {
    d.reference.row(p) = Vec3(static_cast<double>(p), 0, 0).transpose();
    d.position.row(p) = d.reference.row(p) + Vec3(0, 0.01 * static_cast<double>(p), 0).transpose();
    d.velocity.row(p) = Vec3(1, 2, static_cast<double>(p)).transpose();
    d.angular_velocity.row(p) = Vec3(0, 0, static_cast<double>(p)).transpose();
    d.radius[p] = 0.5 + 0.01 * static_cast<double>(p);
    d.density[p] = 7800.0 + static_cast<double>(p);
    d.on_boundary[static_cast<std::size_t>(p)] = p % 2;
    d.orientation[static_cast<std::size_t>(p)] =
        Quat(Eigen::AngleAxisd(0.1 * static_cast<double>(p), Vec3::UnitZ()));
    d.region[static_cast<std::size_t>(p)] = p < 3 ? 0 : 1;
    d.template_id[static_cast<std::size_t>(p)] = 10 + p;
  }
  const std::array<std::array<Index, 2>, 4> pairs{{{0, 1}, {1, 2}, {2, 3}, {3, 4}}};
  d.append_beams(pairs);
  d.broken[1] = 1;
  BeamRest r;
  r.beam = 2;
  r.x_i = Vec3(2, 0.5, 0);
  r.x_j = Vec3(3, -0.5, 0);
  d.rest.push_back(r);
  d.check("chain");
  return d;
}

} // namespace

TEST(DeSet, SelectKeepsTheBeamsBetweenKeptDesWithTheirFlagsAndRestStates) {
  const DeSet d = chain();
  const std::vector<std::uint8_t> keep{1, 0, 1, 1, 1}; // drop DE 1
  std::vector<Index> old_to_new;
  const DeSet s = d.select(keep, old_to_new);
  EXPECT_EQ(old_to_new, (std::vector<Index>{0, -1, 1, 2, 3}));
  ASSERT_EQ(s.size(), 4);
  for (Index q : {0, 2, 3, 4}) {
    const Index p = old_to_new[static_cast<std::size_t>(q)];
    EXPECT_EQ(s.reference.row(p), d.reference.row(q));
    EXPECT_EQ(s.position.row(p), d.position.row(q));
    EXPECT_EQ(s.velocity.row(p), d.velocity.row(q));
    EXPECT_EQ(s.angular_velocity.row(p), d.angular_velocity.row(q));
    EXPECT_EQ(s.radius[p], d.radius[q]);
    EXPECT_EQ(s.density[p], d.density[q]);
    EXPECT_EQ(s.on_boundary[static_cast<std::size_t>(p)],
              d.on_boundary[static_cast<std::size_t>(q)]);
    EXPECT_EQ(s.orientation[static_cast<std::size_t>(p)].coeffs(),
              d.orientation[static_cast<std::size_t>(q)].coeffs());
    EXPECT_EQ(s.region[static_cast<std::size_t>(p)], d.region[static_cast<std::size_t>(q)]);
    EXPECT_EQ(s.template_id[static_cast<std::size_t>(p)],
              d.template_id[static_cast<std::size_t>(q)]);
  }
  // Beams 0-1 and 1-2 touch the dropped DE; 2-3 (with its rest state) and 3-4 stay.
  ASSERT_EQ(s.num_beams(), 2);
  EXPECT_EQ(s.pairs.row(0), (Eigen::RowVector2<Index>(1, 2)));
  EXPECT_EQ(s.pairs.row(1), (Eigen::RowVector2<Index>(2, 3)));
  EXPECT_EQ(s.broken, (std::vector<std::uint8_t>{0, 0}));
  ASSERT_EQ(s.rest.size(), 1u);
  EXPECT_EQ(s.rest[0].beam, 0);
  EXPECT_EQ(s.rest[0].x_i, Vec3(2, 0.5, 0));
  EXPECT_NO_THROW(s.check("selected"));
}

TEST(DeSet, AppendShiftsTheOtherSetsBeamsAndRestStates) {
  DeSet a = chain();
  const DeSet b = chain();
  a.append(b);
  ASSERT_EQ(a.size(), 10);
  ASSERT_EQ(a.num_beams(), 8);
  EXPECT_EQ(a.pairs.row(5), (Eigen::RowVector2<Index>(6, 7)));
  EXPECT_EQ(a.broken[5], 1);
  ASSERT_EQ(a.rest.size(), 2u);
  EXPECT_EQ(a.rest[1].beam, 6);
  EXPECT_EQ(a.reference.row(7), b.reference.row(2));
  EXPECT_NO_THROW(a.check("appended"));
  const std::array<std::array<Index, 2>, 1> junction{{{4, 5}}};
  BeamRest r;
  r.x_i = Vec3(4, 1, 0);
  a.append_beams(junction, std::span<const BeamRest>(&r, 1));
  EXPECT_EQ(a.rest.back().beam, 8);
  EXPECT_EQ(a.rest.back().x_i, Vec3(4, 1, 0));
}

TEST(DeSet, CheckNamesWhatDisagrees) {
  DeSet d = chain();
  d.pairs(3, 1) = 7;
  EXPECT_THROW(d.check("bad"), InputError);
  DeSet e = chain();
  e.region.pop_back();
  EXPECT_THROW(e.check("bad"), InputError);
}

TEST(DeSet, TopologyRoundTripsThroughAnArchive) {
  const DeSet d = chain();
  StateArchive a;
  d.save_topology(a, "de/");
  const DeSet r = DeSet::restore_topology(a, "de/", 1234.0);
  EXPECT_EQ(r.reference, d.reference);
  EXPECT_EQ(r.radius, d.radius);
  EXPECT_EQ(r.on_boundary, d.on_boundary);
  EXPECT_EQ(r.pairs, d.pairs);
  EXPECT_EQ(r.region, d.region);
  EXPECT_EQ(r.template_id, d.template_id);
  ASSERT_EQ(r.rest.size(), 1u);
  EXPECT_EQ(r.rest[0].x_j, d.rest[0].x_j);
  EXPECT_EQ(r.density[0], 1234.0);
}
