// Essential conditions do what they say: imposed displacements are met
// exactly at every step (table, sinusoid), imposed velocities integrate to the
// right displacement, fixed and symmetry components never move, initial
// velocities land on the selected nodes, and selectors pick the right nodes.

#include "solver/fem/central_difference.hpp"
#include "tests/solver/fem/fem_test_meshes.hpp"

#include <gtest/gtest.h>

#include <set>

namespace fdem {
namespace {

const Vec3 lo(0, 0, 0), hi(0.03, 0.02, 0.02);

TEST(BoundaryConditions, EachConditionHoldsAtEveryStep) {
  const VolumeMesh mesh = make_box(lo, hi, {3, 2, 2}, ElementType::H8);
  const auto table = TimeFunction::table({0.0, 2e-6, 5e-6}, {0.0, 1e-6, -5e-7});
  const auto ramp = TimeFunction::ramp(0.0, 3e-6, 0.0, 2.0); // m/s
  const FemModel model = make_fem_model(
      mesh, elastic_material(70e9, 0.3, 2700.0),
      {BoundaryCondition::fixed("clamp", NodeSelector::on_plane(lo, Vec3(1, 0, 0))),
       BoundaryCondition::symmetry("sym", NodeSelector::named("ymin"), 1),
       BoundaryCondition::displacement("table", NodeSelector::on_plane(hi, Vec3(-2, 0, 0)),
                                       {true, false, false}, table),
       BoundaryCondition::velocity(
           "ramp", NodeSelector::in_box(Box3{Vec3(0.005, 0, 0.02), Vec3(0.03, 0.02, 0.02)}),
           {false, false, true}, ramp)},
      {InitialVelocity{NodeSelector::in_box(Box3{Vec3(0.005, 0, 0), Vec3(0.025, 0.02, 0.02)}),
                       Vec3(0.0, 0.0, -0.5)}});
  FemState s = make_state(model);
  // Initial velocity on the interior x-stations, except on zmax where the
  // velocity condition (0 at t0) rules.
  for (Index i = 0; i < model.num_nodes(); ++i) {
    const double x = mesh.nodes(i, 0), z = mesh.nodes(i, 2);
    const bool selected = x > 0.004 && x < 0.026 && z < 0.019;
    EXPECT_EQ(s.v(i, 2), selected ? -0.5 : 0.0) << "node " << i;
  }
  const double dt = 0.5 * critical_time_step(model, s);
  std::vector<double> z_integral(static_cast<std::size_t>(model.num_nodes()), 0.0);
  for (int n = 0; n < 200; ++n) {
    const double t_mid = s.time + 0.5 * dt;
    step(model, s, dt);
    for (Index i = 0; i < model.num_nodes(); ++i) {
      const Vec3 p = mesh.nodes.row(i).transpose();
      if (p.x() == lo.x()) {
        ASSERT_EQ(s.u.row(i).norm(), 0.0);
      }
      if (p.y() == lo.y()) {
        ASSERT_EQ(s.u(i, 1), 0.0);
      }
      if (p.x() == hi.x()) {
        ASSERT_NEAR(s.u(i, 0), table.value(s.time), 1e-18) << "t = " << s.time;
      }
      if (p.z() == hi.z() && p.x() != lo.x()) {
        z_integral[static_cast<std::size_t>(i)] += dt * ramp.value(t_mid);
        ASSERT_NEAR(s.u(i, 2), z_integral[static_cast<std::size_t>(i)], 1e-18);
        ASSERT_EQ(s.v(i, 2), ramp.value(s.time));
      }
    }
  }
  // The clamp carries load: its reaction is not zero.
  EXPECT_GT(s.reaction[0].norm(), 0.0);
}

TEST(BoundaryConditions, SelectorsPickTheExpectedNodes) {
  const VolumeMesh mesh = make_box(lo, hi, {3, 2, 2}, ElementType::T4);
  const auto plane = select_nodes(mesh, NodeSelector::on_plane(hi, Vec3(0, 0, 5)), "test");
  EXPECT_EQ(plane, mesh.node_groups.at("zmax"));
  const auto all = select_nodes(mesh, NodeSelector::all_nodes(), "test");
  EXPECT_EQ(static_cast<Index>(all.size()), mesh.num_nodes());
  const auto box = select_nodes(
      mesh, NodeSelector::in_box(Box3{Vec3(0.01, 0, 0), Vec3(0.02, 0.02, 0.0)}), "test");
  // x ∈ {0.01, 0.02}, y ∈ {0, 0.01, 0.02}, z = 0: six nodes.
  EXPECT_EQ(box.size(), 6u);
  for (const Index i : box) {
    EXPECT_EQ(mesh.nodes(i, 2), 0.0);
    EXPECT_GE(mesh.nodes(i, 0), 0.01 - 1e-12);
  }
  // An oblique plane: x + y = 0.03 (through grid points with x, y on the grid).
  const auto diag =
      select_nodes(mesh, NodeSelector::on_plane(Vec3(0.03, 0, 0), Vec3(1, 1, 0)), "test");
  for (const Index i : diag) EXPECT_NEAR(mesh.nodes(i, 0) + mesh.nodes(i, 1), 0.03, 1e-12);
  EXPECT_EQ(diag.size(), 3u * 3u); // (x, y) ∈ {(0.03,0), (0.02,0.01), (0.01,0.02)} × 3 z
}

} // namespace
} // namespace fdem
