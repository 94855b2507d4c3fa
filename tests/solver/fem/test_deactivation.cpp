// Deactivating elements: the mass and momentum of what remains are those of
// the mesh without them, what left is reported exactly, nodes without an
// element drop out, and the remaining mesh then evolves exactly like a mesh
// that never had the removed elements.

#include "shared/util/error.hpp"
#include "solver/fem/central_difference.hpp"
#include "solver/fem/deactivation.hpp"
#include "solver/fem/gauss_fields.hpp"
#include "tests/solver/fem/fem_test_meshes.hpp"
#include "tests/solver/fem/fem_test_support.hpp"

#include <gtest/gtest.h>

#include <random>

namespace fdem {
namespace {

const Vec3 lo(0.0, 0.0, 0.0), hi(0.03, 0.02, 0.02);
const std::array<Index, 3> cells{3, 2, 2};
const ElasticMaterial glass = elastic_material(70e9, 0.22, 2500.0);

class Deactivation : public ::testing::TestWithParam<ElementType> {
protected:
  void SetUp() override {
    mesh = make_box(lo, hi, cells, GetParam());
    test::distort_interior(mesh, lo, hi, cells, 0.25, 4);
  }
  // Elements to remove: all elements touching the corner node 0 (so it is
  // orphaned) and one more in the middle.
  std::vector<Index> doomed() const {
    std::vector<Index> out;
    for (Index e = 0; e < mesh.num_elements(); ++e)
      for (Index a = 0; a < mesh.elements.cols(); ++a)
        if (mesh.elements(e, a) == 0) {
          out.push_back(e);
          break;
        }
    out.push_back(mesh.num_elements() / 2 + 1);
    return out;
  }
  // A moving, strained state: random velocities, then some free steps of dt.
  FemState moving_state(const FemModel& model, double& dt) const {
    FemState s = make_state(model);
    std::mt19937 rng(5);
    std::normal_distribution<double> d;
    for (Index i = 0; i < s.v.size(); ++i) s.v.data()[i] = d(rng);
    initialize_state(model, s);
    dt = 0.7 * critical_time_step(model, s);
    for (int n = 0; n < 40; ++n) step(model, s, dt);
    return s;
  }
  VolumeMesh mesh;
};

TEST_P(Deactivation, MassAndMomentumOfTheRestAreConserved) {
  const FemModel model = make_fem_model(mesh, glass);
  double dt = 0.0;
  FemState s = moving_state(model, dt);
  const double mass_before = total_mass(s);
  const Vec3 p_before = momentum_half_step(s);
  const std::vector<Index> removed_ids = doomed();

  const RemovedShare removed = deactivate_elements(model, s, removed_ids);
  ASSERT_EQ(removed.elements, static_cast<Index>(removed_ids.size()));
  double removed_volume = 0.0;
  for (const Index e : removed_ids)
    removed_volume += model.element_volume[static_cast<std::size_t>(e)];
  EXPECT_NEAR(removed.mass, glass.density * removed_volume, 1e-13 * removed.mass);
  EXPECT_NEAR(total_mass(s) + removed.mass, mass_before, 1e-14 * mass_before);
  const Vec3 p_after = momentum_half_step(s);
  double scale = 0.0;
  for (Index i = 0; i < model.num_nodes(); ++i) scale += s.mass[i] * s.v_half.row(i).norm();
  EXPECT_LT((p_after + removed.momentum - p_before).norm(), 1e-14 * scale);
  EXPECT_GT(removed.momentum.norm(), 1e-3 * scale / model.num_elements()); // it did carry some
  EXPECT_GT(removed.strain_energy, 0.0);

  // Node 0 lost every element: it dropped out.
  ASSERT_FALSE(removed.orphan_nodes.empty());
  EXPECT_EQ(removed.orphan_nodes.front(), 0);
  EXPECT_EQ(s.node_active[0], 0);
  EXPECT_EQ(s.mass[0], 0.0);
  EXPECT_EQ(s.v.row(0).norm(), 0.0);

  // Removing again changes nothing.
  const RemovedShare again = deactivate_elements(model, s, removed_ids);
  EXPECT_EQ(again.elements, 0);
  EXPECT_EQ(again.mass, 0.0);

  // The rest keeps its momentum while it vibrates on, with the same step (a
  // new step length would add the usual O(ΔΔt) to the energy balance).
  ASSERT_LE(dt, critical_time_step(model, s));
  for (int n = 0; n < 100; ++n) step(model, s, dt);
  EXPECT_LT((momentum_half_step(s) - p_after).norm(), 1e-13 * scale);
  // The balance holds across the removal (same step length before and after).
  EXPECT_LT(test::relative_residual(s.energy), 1e-10);
  EXPECT_GT(removed.energy, 0.0);
  const Eigen::VectorXd eps = element_max_principal_strain(model, s);
  for (const Index e : removed_ids) EXPECT_EQ(eps[e], 0.0);
}

TEST_P(Deactivation, TheRestEvolvesLikeAMeshThatNeverHadTheElements) {
  const FemModel model = make_fem_model(mesh, glass);
  double dt = 0.0;
  FemState s = moving_state(model, dt);
  const std::vector<Index> removed_ids = doomed();
  deactivate_elements(model, s, removed_ids);

  // The same mesh without those elements (same node numbering; the orphan is
  // simply unused).
  VolumeMesh reduced = mesh;
  std::vector<Index> keep;
  for (Index e = 0; e < mesh.num_elements(); ++e)
    if (std::find(removed_ids.begin(), removed_ids.end(), e) == removed_ids.end())
      keep.push_back(e);
  reduced.elements.resize(static_cast<Index>(keep.size()), mesh.elements.cols());
  for (std::size_t k = 0; k < keep.size(); ++k)
    reduced.elements.row(static_cast<Index>(k)) = mesh.elements.row(keep[k]);
  const FemModel fresh_model = make_fem_model(reduced, glass);
  FemState fresh = make_state(fresh_model, s.time);
  ASSERT_EQ(fresh.mass, s.mass); // bitwise: the same sums in the same order
  fresh.u = s.u;
  fresh.v = s.v;
  fresh.v_half = s.v_half;
  compute_internal_force(fresh_model, fresh);
  ASSERT_EQ(fresh.f_int, s.f_int);
  compute_acceleration(fresh_model, fresh);
  ASSERT_EQ(fresh.a, s.a);
  fresh.step = s.step;
  fresh.dt_previous = s.dt_previous;

  ASSERT_LE(dt, critical_time_step(model, s));
  for (int n = 0; n < 50; ++n) {
    step(model, s, dt);
    step(fresh_model, fresh, dt);
  }
  EXPECT_EQ(s.u, fresh.u);
  EXPECT_EQ(s.v, fresh.v);
}

TEST_P(Deactivation, BadElementIdIsAnInputError) {
  const FemModel model = make_fem_model(mesh, glass);
  FemState s = make_state(model);
  const std::vector<Index> bad{model.num_elements()};
  EXPECT_THROW(deactivate_elements(model, s, bad), InputError);
}

INSTANTIATE_TEST_SUITE_P(H8AndT4, Deactivation, ::testing::Values(ElementType::H8, ElementType::T4),
                         [](const auto& param_info) {
                           return std::string(param_info.param == ElementType::H8 ? "H8" : "T4");
                         });

} // namespace
} // namespace fdem
