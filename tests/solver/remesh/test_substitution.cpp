// Substitution criterion (eq. 48, 50) and region selection (sec. 3, 5.2): each criterion
// equals its closed form on uniform and graded states and picks exactly the elements above the
// threshold; selection grows, splits into components, repairs non-manifold contacts and
// coalesces with the DE regions it touches, deterministically.

#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/generators.hpp"
#include "shared/util/error.hpp"
#include "solver/fem/gauss_fields.hpp"
#include "solver/remesh/substitution.hpp"
#include "tests/solver/fem/fem_test_meshes.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <numeric>
#include <random>
#include <set>

namespace fdem {
namespace {

const ElasticMaterial steel = elastic_material(200e9, 0.3, 8000.0);

using Kind = SubstitutionCriterion::Kind;

// u = G x at every node: a uniform strain sym(G) (exactly reproduced by H8 and T4).
void set_affine(const FemModel& model, FemState& state, const Mat3& grad) {
  for (Index i = 0; i < model.num_nodes(); ++i)
    state.u.row(i) = (grad * model.mesh.nodes.row(i).transpose()).transpose();
}

// The criterion's quantity for a strain tensor, computed independently of the kernels: σ from
// Hooke's law, eigenvalues by Eigen's iterative solver, the deviator and contractions as
// tensors.
double oracle(Kind kind, const Mat3& eps, const ElasticMaterial& m) {
  const Mat3 sigma = m.lambda() * eps.trace() * Mat3::Identity() + 2.0 * m.mu() * eps;
  switch (kind) {
  case Kind::max_principal_strain:
    return Eigen::SelfAdjointEigenSolver<Mat3>(eps).eigenvalues().maxCoeff();
  case Kind::equivalent_strain: {
    const Mat3 dev = eps - eps.trace() / 3.0 * Mat3::Identity();
    return std::sqrt(2.0 / 3.0 * dev.cwiseProduct(dev).sum());
  }
  case Kind::max_principal_stress:
    return Eigen::SelfAdjointEigenSolver<Mat3>(sigma).eigenvalues().maxCoeff();
  case Kind::energy_density:
    return 0.5 * sigma.cwiseProduct(eps).sum();
  }
  return 0.0;
}

const std::vector<std::pair<Kind, std::string>> all_kinds{
    {Kind::max_principal_strain, "max_principal_strain"},
    {Kind::equivalent_strain, "equivalent_strain"},
    {Kind::max_principal_stress, "max_principal_stress"},
    {Kind::energy_density, "strain_energy_density"},
};

class Criterion : public ::testing::TestWithParam<ElementType> {};

TEST_P(Criterion, UniformStateOnADistortedBoxEqualsTheTensorFormula) {
  const Vec3 lo(0, 0, 0), hi(0.3, 0.2, 0.1);
  const std::array<Index, 3> n{3, 2, 2};
  VolumeMesh mesh = make_box(lo, hi, n, GetParam());
  test::distort_interior(mesh, lo, hi, n, 0.25, 7);
  const FemModel model = make_fem_model(mesh, steel);
  FemState state = make_state(model);
  Mat3 eps, spin;
  eps << 2e-3, 4e-4, -3e-4, 4e-4, -1e-3, 6e-4, -3e-4, 6e-4, 5e-4;
  spin << 0, 3e-3, -1e-3, -3e-3, 0, 2e-3, 1e-3, -2e-3, 0; // a rotation adds no strain
  set_affine(model, state, eps + spin);
  for (const auto& [kind, name] : all_kinds) {
    const auto c = SubstitutionCriterion::from_name(name, 1.0);
    ASSERT_EQ(c.kind(), kind);
    const double expected = oracle(kind, eps, steel);
    const Eigen::VectorXd v = c.element_values(model, state);
    ASSERT_EQ(v.size(), model.num_elements());
    for (Index e = 0; e < v.size(); ++e)
      EXPECT_NEAR(v[e], expected, 1e-9 * std::abs(expected)) << name << " element " << e;
  }
}

TEST_P(Criterion, UniaxialStrainAndUniaxialStressGiveTheClosedForms) {
  const FemModel model =
      make_fem_model(make_box(Vec3(0, 0, 0), Vec3(1, 1, 1), {2, 2, 2}, GetParam()), steel);
  FemState state = make_state(model);
  const double e = 1e-3, nu = steel.poisson, E = steel.young;
  const double p_wave = steel.lambda() + 2.0 * steel.mu(); // λ + 2μ
  struct Case {
    Mat3 grad;
    std::array<double, 4> expected; // in all_kinds order
  };
  const std::vector<Case> cases{
      {Eigen::Vector3d(e, 0, 0).asDiagonal(), {e, 2.0 / 3.0 * e, p_wave * e, 0.5 * p_wave * e * e}},
      {Eigen::Vector3d(e, -nu * e, -nu * e).asDiagonal(),
       {e, 2.0 / 3.0 * (1.0 + nu) * e, E * e, 0.5 * E * e * e}},
  };
  for (const Case& c : cases) {
    set_affine(model, state, c.grad);
    for (std::size_t k = 0; k < all_kinds.size(); ++k) {
      const auto crit = SubstitutionCriterion::from_name(all_kinds[k].second, 1.0);
      const Eigen::VectorXd v = crit.element_values(model, state);
      for (Index el = 0; el < v.size(); ++el)
        EXPECT_NEAR(v[el], c.expected[k], 1e-9 * c.expected[k]) << all_kinds[k].second;
    }
  }
}

// u_x = ½ a x²: every H8 and every Kuhn T4 of a box cell has its nodes on the cell's planes
// x₀ and x₁, so the nodal interpolant is the chord, linear in x with slope a (x₀ + x₁)/2: each
// element is in uniaxial strain ε_xx = a x_c with x_c the centre of its cell, exactly.
double cell_centre_x(const VolumeMesh& mesh, Index e) {
  double lo = INFINITY, hi = -INFINITY;
  for (Index a = 0; a < mesh.elements.cols(); ++a) {
    lo = std::min(lo, mesh.nodes(mesh.elements(e, a), 0));
    hi = std::max(hi, mesh.nodes(mesh.elements(e, a), 0));
  }
  return 0.5 * (lo + hi);
}

TEST_P(Criterion, GradedStatePicksExactlyTheElementsAboveTheThreshold) {
  const FemModel model =
      make_fem_model(make_box(Vec3(0, 0, 0), Vec3(1, 0.2, 0.2), {10, 2, 2}, GetParam()), steel);
  FemState state = make_state(model);
  const double a = 0.01;
  for (Index i = 0; i < model.num_nodes(); ++i) {
    const double x = model.mesh.nodes(i, 0);
    state.u.row(i) = Eigen::RowVector3d(0.5 * a * x * x, 0, 0);
  }
  const double x_cut = 0.8; // between the centres 0.75 and 0.85
  for (const auto& [kind, name] : all_kinds) {
    const auto value_at = [&, kind = kind](double x) {
      return oracle(kind, Eigen::Vector3d(a * x, 0, 0).asDiagonal(), steel);
    };
    const auto c = SubstitutionCriterion::from_name(name, value_at(x_cut));
    const Eigen::VectorXd v = c.element_values(model, state);
    std::vector<Index> expected;
    for (Index e = 0; e < model.num_elements(); ++e) {
      const double xc = cell_centre_x(model.mesh, e);
      EXPECT_NEAR(v[e], value_at(xc), 1e-9 * value_at(xc)) << name << " element " << e;
      if (xc > x_cut) expected.push_back(e);
    }
    ASSERT_FALSE(expected.empty());
    EXPECT_EQ(c.elements_meeting(model, state), expected) << name;
    EXPECT_EQ(c.elements_meeting(v), expected) << name;
  }
  // eq. 48 itself: max ε > 0.008 picks the elements with a x_c > 0.008, x_c ∈ {0.85, 0.95}.
  const auto eq48 = SubstitutionCriterion::from_name("max_principal_strain", 0.008);
  std::vector<Index> expected;
  for (Index e = 0; e < model.num_elements(); ++e)
    if (cell_centre_x(model.mesh, e) > 0.8) expected.push_back(e);
  EXPECT_EQ(eq48.elements_meeting(model, state), expected);
}

INSTANTIATE_TEST_SUITE_P(H8AndT4, Criterion, ::testing::Values(ElementType::H8, ElementType::T4),
                         [](const auto& p) { return std::string(to_string(p.param)); });

// One interior node moved: only the elements around it strain. The strain there is
// sym(d ⊗ ∇N_a), whose largest eigenvalue (d·g + |d||g|)/2 is > 0, so every criterion but σ₁
// (which the volumetric part can make negative) is > 0 exactly on the node's star.
TEST(CriterionConcentrated, PerturbedNodePicksItsStar) {
  const FemModel model = make_fem_model(make_box(Vec3(0, 0, 0), Vec3(4, 4, 4), {4, 4, 4}), steel);
  FemState state = make_state(model);
  const Index node = 1 + 5 * (2 + 5 * 2); // grid node (1, 2, 2), interior
  state.u.row(node) = Eigen::RowVector3d(1e-3, 5e-4, -3e-4);
  std::vector<Index> star;
  for (Index e = 0; e < model.num_elements(); ++e)
    for (int a = 0; a < 8; ++a)
      if (model.mesh.elements(e, a) == node) star.push_back(e);
  ASSERT_EQ(star.size(), 8u);
  for (const std::string name :
       {"max_principal_strain", "equivalent_strain", "strain_energy_density"}) {
    const auto c = SubstitutionCriterion::from_name(name, 1e-300);
    EXPECT_EQ(c.elements_meeting(model, state), star) << name;
    const Eigen::VectorXd v = c.element_values(model, state);
    for (Index e = 0; e < v.size(); ++e)
      if (!std::binary_search(star.begin(), star.end(), e)) {
        EXPECT_EQ(v[e], 0.0) << name;
      }
  }
  // The elements on the −x side of the node are stretched along x, the others compressed: at a
  // threshold between the two groups' values, the stretched four are picked.
  const auto eps1 = SubstitutionCriterion::from_name("max_principal_strain", 1.0);
  const Eigen::VectorXd v = eps1.element_values(model, state);
  std::vector<Index> minus_x;
  double lo_minus = INFINITY, hi_plus = -INFINITY;
  for (const Index e : star) {
    if (element_centroid(model.mesh, e).x() < 1.0) {
      minus_x.push_back(e);
      lo_minus = std::min(lo_minus, v[e]);
    } else {
      hi_plus = std::max(hi_plus, v[e]);
    }
  }
  ASSERT_LT(hi_plus, lo_minus);
  const auto between =
      SubstitutionCriterion::from_name("max_principal_strain", 0.5 * (hi_plus + lo_minus));
  EXPECT_EQ(between.elements_meeting(model, state), minus_x);
}

TEST(CriterionActivity, InactiveElementsAreMinusInfinityAndNeverMeet) {
  const FemModel model = make_fem_model(make_box(Vec3(0, 0, 0), Vec3(3, 1, 1), {3, 1, 1}), steel);
  FemState state = make_state(model);
  set_affine(model, state, Eigen::Vector3d(1e-3, 0, 0).asDiagonal());
  state.element_active[1] = 0;
  for (const std::string& name : SubstitutionCriterion::names()) {
    const auto c = SubstitutionCriterion::from_name(name, 1e-12);
    const Eigen::VectorXd v = c.element_values(model, state);
    EXPECT_EQ(v[1], -std::numeric_limits<double>::infinity()) << name;
    EXPECT_EQ(c.elements_meeting(model, state), (std::vector<Index>{0, 2})) << name;
  }
}

TEST(CriterionInput, NamesThresholdsAndErrors) {
  const std::vector<std::string> names = SubstitutionCriterion::names();
  ASSERT_EQ(names.size(), all_kinds.size());
  for (std::size_t k = 0; k < names.size(); ++k) {
    EXPECT_EQ(names[k], all_kinds[k].second);
    const auto c = SubstitutionCriterion::from_name(names[k], 0.25);
    EXPECT_EQ(c.name(), names[k]);
    EXPECT_EQ(c.threshold(), 0.25);
    EXPECT_NE(c.describe().find(names[k]), std::string::npos);
  }
  EXPECT_EQ(SubstitutionCriterion::from_name(SubstitutionCriterion::default_name, 0.008).kind(),
            Kind::max_principal_strain);
  EXPECT_EQ(SubstitutionCriterion().name(), SubstitutionCriterion::default_name);
  EXPECT_EQ(SubstitutionCriterion().threshold(), 0.008); // eq. 48
  try {
    (void)SubstitutionCriterion::from_name("tresca", 1.0);
    ADD_FAILURE() << "unknown name accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("tresca"), std::string::npos) << what;
    for (const std::string& n : names) EXPECT_NE(what.find(n), std::string::npos) << what;
  }
  for (const double bad : {0.0, -1e-3, std::nan(""), double(INFINITY)})
    EXPECT_THROW((void)SubstitutionCriterion::from_name("equivalent_strain", bad), InputError)
        << bad;
}

// The criterion against the Gauss-point output of the FE part (gauss_fields.hpp), on a random
// state of a mesh big enough to time: values must agree, and the rate is reported.
TEST(CriterionRate, AgreesWithGaussFieldsAndReportsElementsPerSecond) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  for (const ElementType type : {ElementType::H8, ElementType::T4}) {
    const std::array<Index, 3> n = type == ElementType::H8 ? std::array<Index, 3>{30, 30, 30}
                                                           : std::array<Index, 3>{16, 16, 16};
    VolumeMesh mesh = make_box(lo, hi, n, type);
    test::distort_interior(mesh, lo, hi, n, 0.2, 3);
    const FemModel model = make_fem_model(mesh, steel);
    FemState state = make_state(model);
    std::mt19937 rng(11);
    std::normal_distribution<double> d(0.0, 1e-4);
    for (Index i = 0; i < state.u.size(); ++i) state.u.data()[i] = d(rng);

    const GaussFields g = gauss_fields(model, state);
    const Index ng = g.points_per_element;
    Eigen::VectorXd values;
    for (const std::string& name : SubstitutionCriterion::names()) {
      const auto c = SubstitutionCriterion::from_name(name, 1e-3);
      c.element_values(model, state, values); // warm-up, sizes the buffer
      for (Index e = 0; e < model.num_elements(); ++e) {
        double expected = -INFINITY;
        for (Index p = 0; p < ng; ++p) {
          const Index r = e * ng + p;
          double strain[6], stress[6];
          for (int k = 0; k < 6; ++k) {
            strain[k] = g.strain(r, k);
            stress[k] = g.stress(r, k);
          }
          const double pv = c.kind() == Kind::max_principal_strain ? g.max_principal_strain[r]
                            : c.kind() == Kind::energy_density     ? g.energy_density[r]
                                                                   : c.point_value(strain, stress);
          expected = std::max(expected, pv);
        }
        ASSERT_NEAR(values[e], expected, 1e-12 * std::abs(expected) + 1e-300)
            << name << " element " << e;
      }

      // The thresholded path decides without the values: same elements, at a threshold that
      // splits the mesh in half, midway between two values (no element sits on it).
      std::vector<double> sorted(values.data(), values.data() + values.size());
      std::sort(sorted.begin(), sorted.end());
      const std::size_t half = sorted.size() / 2;
      const auto at_median =
          SubstitutionCriterion::from_name(name, 0.5 * (sorted[half - 1] + sorted[half]));
      std::vector<Index> meeting;
      at_median.elements_meeting(model, state, meeting);
      EXPECT_EQ(meeting, at_median.elements_meeting(values)) << name;
      EXPECT_EQ(meeting.size(), sorted.size() - half) << name;

      const int reps = 5;
      const auto timed = [&](const auto& run) {
        const auto t0 = std::chrono::steady_clock::now();
        for (int r = 0; r < reps; ++r) run();
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return static_cast<double>(reps * model.num_elements()) / s;
      };
      const double rate_values = timed([&] { c.element_values(model, state, values); });
      const double rate_meeting = timed([&] { at_median.elements_meeting(model, state, meeting); });
      std::cout << "[ rate     ] " << to_string(type) << " " << name << ": element_values "
                << rate_values << ", elements_meeting " << rate_meeting << " elements/s ("
                << model.num_elements() << " elements, " << omp_get_max_threads() << " threads)\n";
      RecordProperty(std::string(to_string(type)) + "_" + name + "_values_per_s",
                     std::to_string(rate_values));
      RecordProperty(std::string(to_string(type)) + "_" + name + "_meeting_per_s",
                     std::to_string(rate_meeting));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Selection on unit-cell H8 boxes: cell (i, j, k) is element i + nx (j + ny k).

struct Grid {
  std::array<Index, 3> n;
  VolumeMesh mesh;
  FaceAdjacency adjacency;
  std::vector<std::uint8_t> active;
  std::vector<Index> region;

  explicit Grid(std::array<Index, 3> cells)
      : n(cells), mesh(make_box(Vec3(0, 0, 0),
                                Vec3(double(cells[0]), double(cells[1]), double(cells[2])), cells)),
        adjacency(build_face_adjacency(mesh)), active(std::size_t(mesh.num_elements()), 1),
        region(std::size_t(mesh.num_elements()), -1) {}

  Index cell(Index i, Index j, Index k) const { return i + n[0] * (j + n[1] * k); }
  std::array<Index, 3> ijk(Index e) const {
    return {e % n[0], (e / n[0]) % n[1], e / (n[0] * n[1])};
  }
  void make_de(Index e, Index r) {
    active[std::size_t(e)] = 0;
    region[std::size_t(e)] = r;
  }
  std::vector<RegionPlan> select(std::vector<Index> seeds, int layers = 0) const {
    return select_regions(mesh, adjacency, seeds, active, region, SelectionRule{layers});
  }
  // Cells within L1 distance `radius` of cell c (the face-neighbour ball), ascending.
  std::vector<Index> ball(Index c, Index radius) const {
    std::vector<Index> out;
    const auto a = ijk(c);
    for (Index e = 0; e < mesh.num_elements(); ++e) {
      const auto b = ijk(e);
      if (std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]) <= radius)
        out.push_back(e);
    }
    return out;
  }
  // The elements a plan packs: its new elements and those of the regions it merges.
  std::vector<Index> packed(const RegionPlan& p) const {
    std::vector<Index> out = p.new_elements;
    for (Index e = 0; e < mesh.num_elements(); ++e)
      if (std::binary_search(p.merged_regions.begin(), p.merged_regions.end(),
                             region[std::size_t(e)]))
        out.push_back(e);
    std::sort(out.begin(), out.end());
    return out;
  }
  bool manifold(std::span<const Index> elements) const {
    return extract_boundary_shell(mesh, adjacency, elements).manifold();
  }
};

TEST(Selection, GrowthByLayersGivesTheFaceNeighbourBall) {
  const Grid g({7, 7, 7});
  const Index centre = g.cell(3, 3, 3), corner = g.cell(0, 0, 0);
  for (const auto& [seed, counts] : std::vector<std::pair<Index, std::array<std::size_t, 3>>>{
           {centre, {1, 7, 25}}, {corner, {1, 4, 10}}}) {
    for (int layers = 0; layers <= 2; ++layers) {
      const auto plans = g.select({seed}, layers);
      ASSERT_EQ(plans.size(), 1u);
      EXPECT_EQ(plans[0].new_elements.size(), counts[std::size_t(layers)]) << layers;
      EXPECT_EQ(plans[0].new_elements, g.ball(seed, layers)) << layers;
      EXPECT_TRUE(plans[0].merged_regions.empty());
    }
  }
}

TEST(Selection, GrowthOnlyCrossesActiveElements) {
  Grid g({7, 7, 7});
  for (Index e = 0; e < g.mesh.num_elements(); ++e)
    if (g.ijk(e)[0] == 4) g.active[std::size_t(e)] = 0; // removed, no region: a wall
  const auto plans = g.select({g.cell(3, 3, 3)}, 2);
  ASSERT_EQ(plans.size(), 1u);
  std::vector<Index> expected;
  for (const Index e : g.ball(g.cell(3, 3, 3), 2))
    if (g.ijk(e)[0] <= 3) expected.push_back(e);
  EXPECT_EQ(expected.size(), 19u);
  EXPECT_EQ(plans[0].new_elements, expected);
}

TEST(Selection, SeparatedPartsAreSeparatePlansFaceContactJoinsThem) {
  const Grid g({9, 3, 3});
  const Index a = g.cell(1, 1, 1), b = g.cell(7, 1, 1);
  const auto apart = g.select({b, a}, 1);
  ASSERT_EQ(apart.size(), 2u);
  EXPECT_EQ(apart[0].new_elements, g.ball(a, 1));
  EXPECT_EQ(apart[1].new_elements, g.ball(b, 1));

  // Grown by one layer, (3,1,1) and (4,1,1) share a face: one region.
  const auto joined = g.select({g.cell(2, 1, 1), g.cell(5, 1, 1)}, 1);
  ASSERT_EQ(joined.size(), 1u);
  std::vector<Index> expected = g.ball(g.cell(2, 1, 1), 1);
  for (const Index e : g.ball(g.cell(5, 1, 1), 1)) expected.push_back(e);
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(joined[0].new_elements.size(), 14u);
  EXPECT_EQ(joined[0].new_elements, expected);
}

// Two cells touching at a corner or along an edge: their union has a non-manifold boundary;
// filling the star of the offending nodes gives the 2×2×2 block around them.
TEST(Selection, CornerAndEdgeContactsAreMadeManifold) {
  const Grid g({3, 3, 3});
  std::vector<Index> block;
  for (Index k = 0; k < 2; ++k)
    for (Index j = 0; j < 2; ++j)
      for (Index i = 0; i < 2; ++i) block.push_back(g.cell(i, j, k));
  std::sort(block.begin(), block.end());
  for (const std::vector<Index>& pair : {std::vector<Index>{g.cell(0, 0, 0), g.cell(1, 1, 1)},
                                         std::vector<Index>{g.cell(0, 0, 0), g.cell(1, 1, 0)}}) {
    ASSERT_FALSE(g.manifold(pair));
    const auto plans = g.select(pair);
    ASSERT_EQ(plans.size(), 1u);
    EXPECT_EQ(plans[0].new_elements, block);
    EXPECT_TRUE(g.manifold(plans[0].new_elements));
  }
}

TEST(Selection, FaceContactCoalescesWithTheRegionsTouched) {
  Grid g({7, 3, 3});
  for (Index e = 0; e < g.mesh.num_elements(); ++e) {
    if (g.ijk(e)[0] == 0) g.make_de(e, 0);
    if (g.ijk(e)[0] == 6) g.make_de(e, 3); // region ids need not be dense
  }
  const Index near0 = g.cell(1, 1, 1), alone = g.cell(3, 1, 1), near3 = g.cell(5, 1, 1);
  const auto plans = g.select({near3, alone, near0});
  ASSERT_EQ(plans.size(), 3u);
  EXPECT_EQ(plans[0].new_elements, std::vector<Index>{near0});
  EXPECT_EQ(plans[0].merged_regions, std::vector<Index>{0});
  EXPECT_EQ(plans[1].new_elements, std::vector<Index>{alone});
  EXPECT_TRUE(plans[1].merged_regions.empty());
  EXPECT_EQ(plans[2].new_elements, std::vector<Index>{near3});
  EXPECT_EQ(plans[2].merged_regions, std::vector<Index>{3});
  for (const RegionPlan& p : plans) EXPECT_TRUE(g.manifold(g.packed(p)));

  // Grown by one layer, the middle cell's region touches none; grown by two, the column
  // x = 1..5 through the middle bridges both regions into one.
  const auto bridge = g.select({alone}, 2);
  ASSERT_EQ(bridge.size(), 1u);
  EXPECT_EQ(bridge[0].merged_regions, (std::vector<Index>{0, 3}));
  EXPECT_TRUE(g.manifold(g.packed(bridge[0])));
  for (const Index e : g.ball(alone, 2))
    EXPECT_TRUE(
        std::binary_search(bridge[0].new_elements.begin(), bridge[0].new_elements.end(), e));
}

TEST(Selection, CornerContactWithARegionCoalescesAndIsMadeManifold) {
  Grid g({3, 3, 3});
  g.make_de(g.cell(0, 0, 0), 0);
  const auto plans = g.select({g.cell(1, 1, 1)});
  ASSERT_EQ(plans.size(), 1u);
  EXPECT_EQ(plans[0].merged_regions, std::vector<Index>{0});
  std::vector<Index> rest_of_block;
  for (Index k = 0; k < 2; ++k)
    for (Index j = 0; j < 2; ++j)
      for (Index i = 0; i < 2; ++i)
        if (i + j + k > 0) rest_of_block.push_back(g.cell(i, j, k));
  std::sort(rest_of_block.begin(), rest_of_block.end());
  EXPECT_EQ(plans[0].new_elements, rest_of_block);
  EXPECT_TRUE(g.manifold(g.packed(plans[0])));
}

// Random seeds near two existing regions: the plans are a function of the seed set (order and
// repeats do not matter) and satisfy the contract: disjoint, ascending, every seed grown,
// each packed union face-connected and manifold, different plans sharing no node.
TEST(Selection, DeterministicAndPackableForRandomSeeds) {
  Grid g({10, 10, 10});
  for (Index e = 0; e < g.mesh.num_elements(); ++e) {
    const auto c = g.ijk(e);
    if (c[0] >= 4 && c[0] <= 5 && c[1] >= 4 && c[1] <= 5 && c[2] >= 4 && c[2] <= 5) g.make_de(e, 0);
    if (c[0] == 9 && c[1] == 9) g.make_de(e, 1);
  }
  std::mt19937 rng(2024);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<Index> seeds;
    while (seeds.size() < 12) {
      const Index e = std::uniform_int_distribution<Index>(0, g.mesh.num_elements() - 1)(rng);
      if (g.active[std::size_t(e)]) seeds.push_back(e);
    }
    const auto plans = g.select(seeds, 1);
    std::vector<Index> shuffled = seeds;
    shuffled.insert(shuffled.end(), seeds.begin(), seeds.begin() + 4);
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    const auto again = g.select(shuffled, 1);
    ASSERT_EQ(plans.size(), again.size());
    for (std::size_t p = 0; p < plans.size(); ++p) {
      EXPECT_EQ(plans[p].new_elements, again[p].new_elements);
      EXPECT_EQ(plans[p].merged_regions, again[p].merged_regions);
    }

    std::vector<int> owner(std::size_t(g.mesh.num_elements()), -1);
    std::vector<int> node_owner(std::size_t(g.mesh.num_nodes()), -1);
    for (std::size_t p = 0; p < plans.size(); ++p) {
      const auto& ne = plans[p].new_elements;
      EXPECT_TRUE(std::is_sorted(ne.begin(), ne.end()));
      if (p > 0) {
        EXPECT_LT(plans[p - 1].new_elements.front(), ne.front());
      }
      for (const Index e : ne) {
        EXPECT_TRUE(g.active[std::size_t(e)]);
        EXPECT_EQ(owner[std::size_t(e)], -1) << "element " << e << " in two plans";
        owner[std::size_t(e)] = int(p);
      }
      const std::vector<Index> packed = g.packed(plans[p]);
      const BoundaryShell shell = extract_boundary_shell(g.mesh, g.adjacency, packed);
      EXPECT_TRUE(shell.manifold());
      for (const Index e : packed)
        for (int a = 0; a < 8; ++a) {
          int& o = node_owner[std::size_t(g.mesh.elements(e, a))];
          EXPECT_TRUE(o == -1 || o == int(p)) << "plans " << o << " and " << p << " touch";
          o = int(p);
        }
      // Face-connected: a flood fill over faces inside `packed` reaches all of it.
      std::vector<Index> stack{packed.front()};
      std::set<Index> seen{packed.front()};
      while (!stack.empty()) {
        const Index e = stack.back();
        stack.pop_back();
        for (int f = 0; f < 6; ++f) {
          const Index nb = g.adjacency.across(e, f);
          if (nb >= 0 && std::binary_search(packed.begin(), packed.end(), nb) &&
              seen.insert(nb).second)
            stack.push_back(nb);
        }
      }
      EXPECT_EQ(seen.size(), packed.size());
    }
    for (const Index s : seeds)
      for (const Index e : g.ball(s, 1))
        if (g.active[std::size_t(e)]) {
          EXPECT_GE(owner[std::size_t(e)], 0) << e;
        }
  }
}

TEST(Selection, InputErrorsAndTheIrreparableCase) {
  Grid g({3, 3, 3});
  g.make_de(g.cell(0, 0, 0), 0);
  EXPECT_TRUE(g.select({}).empty());
  EXPECT_THROW(g.select({27}), InputError);
  EXPECT_THROW(g.select({-1}), InputError);
  EXPECT_THROW(g.select({g.cell(0, 0, 0)}), InputError); // a DE element
  EXPECT_THROW(g.select({g.cell(1, 1, 1)}, -1), InputError);
  std::vector<std::uint8_t> short_active(5, 1);
  EXPECT_THROW(select_regions(g.mesh, g.adjacency, std::vector<Index>{1}, short_active, g.region),
               InputError);
  Grid inconsistent({3, 3, 3});
  inconsistent.region[4] = 2; // active but in a region
  EXPECT_THROW(inconsistent.select({1}), InputError);

  // Two cells along an edge whose other two neighbours were removed without a region: nothing
  // can make that edge manifold.
  Grid holes({2, 2, 1});
  holes.active[std::size_t(holes.cell(1, 0, 0))] = 0;
  holes.active[std::size_t(holes.cell(0, 1, 0))] = 0;
  EXPECT_THROW(holes.select({holes.cell(0, 0, 0), holes.cell(1, 1, 0)}), RuntimeError);
}

} // namespace
} // namespace fdem
