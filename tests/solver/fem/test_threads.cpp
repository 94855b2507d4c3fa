// OpenMP: 1 and 2 threads give bitwise identical trajectories, energies and
// reactions (per-element force buffers gathered per node in a fixed order,
// fixed-block reductions), through loads, constraints and a deactivation.

#include "solver/fem/central_difference.hpp"
#include "solver/fem/deactivation.hpp"
#include "solver/fem/gauss_fields.hpp"
#include "tests/solver/fem/fem_test_meshes.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cstring>

namespace fdem {
namespace {

struct Trajectory {
  MatX3d u, v;
  std::vector<double> energies;
  std::vector<Vec3> reactions;
  Eigen::VectorXd strain;
};

Trajectory run(const FemModel& model, int threads) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  FemState s = make_state(model);
  const double dt = 0.8 * critical_time_step(model, s);
  Trajectory r;
  for (int n = 0; n < 40; ++n) {
    if (n == 20) {
      std::vector<Index> doomed;
      for (Index e = 0; e < model.num_elements(); e += 7) doomed.push_back(e);
      deactivate_elements(model, s, doomed);
    }
    step(model, s, dt);
    r.energies.insert(r.energies.end(), {s.energy.kinetic, s.energy.strain, s.energy.external_work,
                                         s.energy.removed});
    r.reactions.insert(r.reactions.end(), s.reaction.begin(), s.reaction.end());
  }
  r.u = s.u;
  r.v = s.v;
  r.strain = element_max_principal_strain(model, s);
  omp_set_num_threads(saved);
  return r;
}

bool bitwise_equal(const double* a, const double* b, std::size_t n) {
  return std::memcmp(a, b, n * sizeof(double)) == 0;
}

class Threads : public ::testing::TestWithParam<ElementType> {};

TEST_P(Threads, OneAndTwoThreadsAreBitwiseIdentical) {
  // Just large enough that every loop runs in parallel (central_difference.cpp
  // thresholds: 256 elements, 1024 nodes; deterministic_sum: blocks of 1024):
  // a 2 × 2 × 114 column, 456 H8 or 2736 T4, 1035 nodes.
  const Vec3 lo(0, 0, 0), hi(0.02, 0.02, 1.14);
  const std::array<Index, 3> n{2, 2, 114};
  VolumeMesh mesh = make_box(lo, hi, n, GetParam());
  test::distort_interior(mesh, lo, hi, n, 0.2, 8);
  ASSERT_GT(mesh.num_nodes(), 1024);
  ASSERT_GE(mesh.num_elements(), 256);
  const FemModel model = make_fem_model(
      mesh, elastic_material(70e9, 0.3, 2700.0),
      {BoundaryCondition::fixed("clamp", NodeSelector::named("zmin")),
       BoundaryCondition::velocity("pull", NodeSelector::named("zmax"), {true, false, true},
                                   TimeFunction::ramp(0.0, 1e-6, 0.0, 1.0))},
      {InitialVelocity{NodeSelector::in_box(Box3{Vec3(0, 0, 0.3), Vec3(0.02, 0.02, 0.8)}),
                       Vec3(0.1, -0.2, 0.3)}},
      {NodalLoad{"side", NodeSelector::named("ymax"), Vec3(0, -1e4, 0),
                 TimeFunction::constant(1)}});
  const Trajectory one = run(model, 1);
  const Trajectory two = run(model, 2);
  EXPECT_TRUE(bitwise_equal(one.u.data(), two.u.data(), static_cast<std::size_t>(one.u.size())));
  EXPECT_TRUE(bitwise_equal(one.v.data(), two.v.data(), static_cast<std::size_t>(one.v.size())));
  EXPECT_TRUE(bitwise_equal(one.energies.data(), two.energies.data(), one.energies.size()));
  ASSERT_EQ(one.reactions.size(), two.reactions.size());
  EXPECT_TRUE(bitwise_equal(one.reactions.data()->data(), two.reactions.data()->data(),
                            3 * one.reactions.size()));
  EXPECT_TRUE(bitwise_equal(one.strain.data(), two.strain.data(),
                            static_cast<std::size_t>(one.strain.size())));
  EXPECT_GT(one.u.cwiseAbs().maxCoeff(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(H8AndT4, Threads, ::testing::Values(ElementType::H8, ElementType::T4),
                         [](const auto& param_info) {
                           return std::string(param_info.param == ElementType::H8 ? "H8" : "T4");
                         });

} // namespace
} // namespace fdem
