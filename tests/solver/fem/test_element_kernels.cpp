// Element kernels on their own: the patch test (a linear displacement field
// gives exact uniform strain at every Gauss point and zero force at interior
// nodes, on a distorted H8 mesh and on T4), rigid-motion objectivity, symmetry
// of the stiffness, mass lumping.

#include "solver/fem/central_difference.hpp"
#include "solver/fem/gauss_fields.hpp"
#include "tests/solver/fem/fem_test_meshes.hpp"

#include <gtest/gtest.h>

#include <random>

namespace fdem {
namespace {

// A general linear field u = u0 + A x (A neither symmetric nor small-rotation).
Mat3 patch_gradient() {
  Mat3 a;
  a << 1.0e-3, -4.0e-4, 2.5e-4, 7.0e-4, -6.0e-4, 3.0e-4, -2.0e-4, 5.0e-4, 8.0e-4;
  return a;
}

class PatchTest : public ::testing::TestWithParam<ElementType> {};

TEST_P(PatchTest, LinearFieldGivesExactUniformStrainAndNoInteriorForce) {
  const Vec3 lo(0.0, 0.0, 0.0), hi(2.0, 1.0, 1.5);
  const std::array<Index, 3> n{4, 3, 3};
  VolumeMesh mesh = make_box(lo, hi, n, GetParam());
  test::distort_interior(mesh, lo, hi, n, 0.3, 7);
  const FemModel model = make_fem_model(mesh, elastic_material(70e9, 0.28, 2700.0));
  FemState s = make_state(model);
  const Mat3 A = patch_gradient();
  const Vec3 u0(1e-4, -2e-4, 3e-4);
  for (Index i = 0; i < model.num_nodes(); ++i)
    s.u.row(i) = (u0 + A * mesh.nodes.row(i).transpose()).transpose();
  compute_internal_force(model, s);

  const Mat3 eps = 0.5 * (A + A.transpose());
  const double lambda = model.material.lambda(), mu = model.material.mu();
  const Mat3 sigma = lambda * eps.trace() * Mat3::Identity() + 2.0 * mu * eps;
  const double e_voigt[6] = {eps(0, 0), eps(1, 1), eps(2, 2), eps(1, 2), eps(0, 2), eps(0, 1)};
  const double s_voigt[6] = {sigma(0, 0), sigma(1, 1), sigma(2, 2),
                             sigma(1, 2), sigma(0, 2), sigma(0, 1)};
  const GaussFields gf = gauss_fields(model, s);
  ASSERT_EQ(gf.strain.rows(), model.num_elements() * gf.points_per_element);
  for (Index r = 0; r < gf.strain.rows(); ++r)
    for (int c = 0; c < 6; ++c) {
      ASSERT_NEAR(gf.strain(r, c), e_voigt[c], 1e-15) << "point " << r << " component " << c;
      ASSERT_NEAR(gf.stress(r, c), s_voigt[c], 1e-15 * 70e9) << "point " << r;
    }
  const double w = 0.5 * (eps.array() * sigma.array()).sum();
  for (Index r = 0; r < gf.strain.rows(); ++r) ASSERT_NEAR(gf.energy_density[r], w, 1e-12 * w);

  // Nodal force scale: σ times a face area.
  const double scale = sigma.norm() * 1.0;
  Index interior = 0;
  for (Index i = 0; i < model.num_nodes(); ++i) {
    const Vec3 p = mesh.nodes.row(i).transpose();
    const bool boundary =
        ((p - lo).array().abs() < 1e-12).any() || ((p - hi).array().abs() < 1e-12).any();
    if (boundary) continue;
    ++interior;
    EXPECT_LT(s.f_int.row(i).norm(), 1e-12 * scale) << "interior node " << i;
  }
  EXPECT_GT(interior, 0);

  // The boundary forces are the tractions σ n: their resultant on the x = hi face
  // is σ e_x times the face area.
  Vec3 fx = Vec3::Zero();
  for (const Index i : mesh.node_groups.at("xmax")) fx += s.f_int.row(i).transpose();
  const Vec3 expected = sigma.col(0) * (hi.y() - lo.y()) * (hi.z() - lo.z());
  EXPECT_LT((fx - expected).norm(), 1e-11 * expected.norm());
}

TEST_P(PatchTest, RigidMotionGivesNoForceAndNoStrain) {
  const Vec3 lo(0.0, 0.0, 0.0), hi(1.0, 1.0, 1.0);
  const std::array<Index, 3> n{3, 3, 3};
  VolumeMesh mesh = make_box(lo, hi, n, GetParam());
  test::distort_interior(mesh, lo, hi, n, 0.3, 11);
  const FemModel model = make_fem_model(mesh, elastic_material(200e9, 0.3, 7800.0));
  FemState s = make_state(model);
  // Infinitesimal rigid motion u = t + θ × x: zero strain in small strain theory.
  const Vec3 t(1e-3, 2e-3, -1e-3), theta(2e-4, -1e-4, 3e-4);
  for (Index i = 0; i < model.num_nodes(); ++i)
    s.u.row(i) = (t + theta.cross(mesh.nodes.row(i).transpose())).transpose();
  compute_internal_force(model, s);
  const double scale = 200e9 * theta.norm(); // a stress a strain of |θ| would give, × 1 m²
  EXPECT_LT(s.f_int.cwiseAbs().maxCoeff(), 1e-13 * scale);
  const GaussFields gf = gauss_fields(model, s);
  EXPECT_LT(gf.strain.cwiseAbs().maxCoeff(), 1e-17);
}

TEST_P(PatchTest, StiffnessIsSymmetricAndForcesSumToZero) {
  const Vec3 lo(0.0, 0.0, 0.0), hi(1.0, 2.0, 1.0);
  const std::array<Index, 3> n{2, 3, 2};
  VolumeMesh mesh = make_box(lo, hi, n, GetParam());
  test::distort_interior(mesh, lo, hi, n, 0.3, 5);
  const FemModel model = make_fem_model(mesh, elastic_material(1.0, 0.3, 1.0));
  FemState s = make_state(model);
  std::mt19937 rng(3);
  std::normal_distribution<double> d;
  MatX3d x(model.num_nodes(), 3), y(model.num_nodes(), 3);
  for (Index i = 0; i < x.size(); ++i) {
    x.data()[i] = d(rng);
    y.data()[i] = d(rng);
  }
  s.u = x;
  compute_internal_force(model, s);
  const MatX3d kx = s.f_int;
  s.u = y;
  compute_internal_force(model, s);
  const MatX3d ky = s.f_int;
  const double yKx = (y.array() * kx.array()).sum(), xKy = (x.array() * ky.array()).sum();
  EXPECT_NEAR(yKx, xKy, 1e-13 * std::abs(yKx));
  EXPECT_GT((x.array() * kx.array()).sum(), 0.0); // positive strain energy
  EXPECT_LT(kx.colwise().sum().norm(), 1e-13 * kx.norm());
}

TEST_P(PatchTest, LumpedMassSumsToDensityTimesVolume) {
  const Vec3 lo(0.0, 0.0, 0.0), hi(1.0, 0.5, 0.25);
  const std::array<Index, 3> n{3, 2, 2};
  VolumeMesh mesh = make_box(lo, hi, n, GetParam());
  test::distort_interior(mesh, lo, hi, n, 0.3, 9);
  const double rho = 2500.0;
  const FemModel model = make_fem_model(mesh, elastic_material(30e9, 0.2, rho));
  const FemState s = make_state(model);
  const double volume = 0.5 * 0.25;
  EXPECT_NEAR(total_mass(s), rho * volume, 1e-12 * rho * volume);
  double sum_v = 0.0;
  for (const double v : model.element_volume) sum_v += v;
  EXPECT_NEAR(sum_v, volume, 1e-14);
  EXPECT_GT(s.mass.minCoeff(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(H8AndT4, PatchTest, ::testing::Values(ElementType::H8, ElementType::T4),
                         [](const auto& param_info) {
                           return std::string(param_info.param == ElementType::H8 ? "H8" : "T4");
                         });

TEST(ElementKernels, MaxPrincipalOfAKnownTensor) {
  // Eigenvalues of [[2,1,0],[1,2,0],[0,0,-1]] are 3, 1, -1.
  const double t[6] = {2.0, 2.0, -1.0, 0.0, 0.0, 1.0};
  EXPECT_NEAR(max_principal(t), 3.0, 1e-14);
  const double d[6] = {-1.0, 4.0, 2.0, 0.0, 0.0, 0.0};
  EXPECT_NEAR(max_principal(d), 4.0, 1e-14);
}

TEST(ElementKernels, CharacteristicLengthOfBrickAndTet) {
  const double brick[8][3] = {{0, 0, 0},   {2, 0, 0},   {2, 1, 0},   {0, 1, 0},
                              {0, 0, 0.5}, {2, 0, 0.5}, {2, 1, 0.5}, {0, 1, 0.5}};
  H8Geometry g;
  ASSERT_GT(h8_geometry(brick, g), 0.0);
  EXPECT_NEAR(h8_volume(g), 1.0, 1e-14);
  EXPECT_NEAR(h8_characteristic_length(brick, 1.0), 0.5, 1e-14); // the thinnest direction
  // Right-corner unit tet: smallest altitude is from the origin to the slanted face, 1/√3.
  const double tet[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  T4Geometry t;
  ASSERT_NEAR(t4_geometry(tet, t), 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(t4_characteristic_length(tet, 1.0 / 6.0), 1.0 / std::sqrt(3.0), 1e-14);
}

} // namespace
} // namespace fdem
