// Surface loads and the body force of the FE part (solver/fem/surface_load.hpp): the
// consistent nodal forces, the patch test of a uniform stress state (the internal forces
// of σ are the nodal forces of the tractions σ·n on the boundary), a closed pressurised
// box in equilibrium, and a free block under gravity accelerating uniformly.
#include "fem_test_meshes.hpp"
#include "shared/mesh/boundary_shell.hpp"
#include "shared/util/error.hpp"
#include "solver/fem/central_difference.hpp"
#include "solver/fem/surface_load.hpp"

#include <gtest/gtest.h>

using namespace fdem;

namespace {

const Vec3 kLo(0.0, 0.0, 0.0), kHi(0.02, 0.03, 0.05);

// Interior nodes moved, and the nodes inside the faces z = lo and z = hi moved within
// them: those faces are flat but irregular, where the consistent nodal forces differ from
// equal shares.
VolumeMesh distorted_box(ElementType type) {
  VolumeMesh m = make_box(kLo, kHi, {3, 4, 5}, type);
  test::distort_interior(m, kLo, kHi, {3, 4, 5}, 0.2, 7);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> d(-0.2, 0.2);
  const double tol = 1e-12;
  for (Index i = 0; i < m.num_nodes(); ++i) {
    const Vec3 p = m.nodes.row(i).transpose();
    const bool on_z = std::abs(p.z() - kLo.z()) < tol || std::abs(p.z() - kHi.z()) < tol;
    const bool inside_xy = p.x() > kLo.x() + tol && p.x() < kHi.x() - tol &&
                           p.y() > kLo.y() + tol && p.y() < kHi.y() - tol;
    if (!on_z || !inside_xy) continue;
    m.nodes(i, 0) += d(rng) * (kHi.x() - kLo.x()) / 3;
    m.nodes(i, 1) += d(rng) * (kHi.y() - kLo.y()) / 4;
  }
  return m;
}

SurfaceLoad traction_on_plane(const VolumeMesh& m, const FaceAdjacency& adj, double z,
                              const Vec3& t) {
  SurfaceLoad load;
  load.name = "t";
  load.traction = t;
  resolve_surface_load(m, adj, NodeSelector::on_plane(Vec3(0, 0, z), Vec3::UnitZ()), load);
  return load;
}

class SurfaceLoadOn : public ::testing::TestWithParam<ElementType> {};

TEST_P(SurfaceLoadOn, FlatFaceForcesSumToTractionTimesArea) {
  const VolumeMesh m = distorted_box(GetParam());
  const FaceAdjacency adj = build_face_adjacency(m);
  const Vec3 t(1.5e6, -2e6, 7e6);
  const SurfaceLoad load = traction_on_plane(m, adj, kHi.z(), t);
  const double area = (kHi.x() - kLo.x()) * (kHi.y() - kLo.y());
  EXPECT_EQ(static_cast<Index>(load.faces.size()), GetParam() == ElementType::H8 ? 12 : 24);
  Vec3 sum = Vec3::Zero();
  double faces_area = 0.0;
  for (const LoadedFace& f : load.faces) {
    for (int a = 0; a < f.num_nodes; ++a) sum += f.force[static_cast<std::size_t>(a)];
    faces_area += f.area;
    EXPECT_NEAR(f.normal.z(), 1.0, 1e-12); // outward
  }
  EXPECT_NEAR(faces_area, area, 1e-12 * area);
  EXPECT_LT((sum - t * area).norm(), 1e-12 * t.norm() * area);
}

// Patch test: u = ε x with ε the strain of a uniaxial stress σ_zz = s. The elements
// represent it exactly, so at every node f_int equals the nodal forces of the tractions
// ±s e_z on the faces z = hi and z = lo (the lateral faces carry none).
TEST_P(SurfaceLoadOn, UniformStressIsInEquilibriumWithItsTractions) {
  const VolumeMesh mesh = distorted_box(GetParam());
  const FaceAdjacency adj = build_face_adjacency(mesh);
  const double s = 3e7, young = 70e9, nu = 0.22;
  FemModel model = make_fem_model(mesh, ElasticMaterial{young, nu, 2500.0});
  model.surface_loads.push_back(traction_on_plane(mesh, adj, kHi.z(), Vec3(0, 0, s)));
  model.surface_loads.push_back(traction_on_plane(mesh, adj, kLo.z(), Vec3(0, 0, -s)));
  FemState st = make_state(model);
  for (Index i = 0; i < model.num_nodes(); ++i) {
    const Vec3 x = mesh.nodes.row(i).transpose();
    st.u.row(i) =
        Eigen::RowVector3d(-nu * s / young * x.x(), -nu * s / young * x.y(), s / young * x.z());
  }
  compute_internal_force(model, st);
  compute_external_force(model, st);
  const double scale = st.f_ext.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 0.0);
  EXPECT_LT((st.f_int - st.f_ext).cwiseAbs().maxCoeff(), 1e-9 * scale);
}

// A pressure on every free face of a closed box: each face pushes along −n with p A, and
// the whole is in equilibrium (resultant zero).
TEST_P(SurfaceLoadOn, PressureOnAClosedBoxHasNoResultant) {
  const VolumeMesh m = distorted_box(GetParam());
  const FaceAdjacency adj = build_face_adjacency(m);
  SurfaceLoad load;
  load.name = "p";
  load.kind = SurfaceLoad::Kind::pressure;
  resolve_surface_load(m, adj, NodeSelector::all_nodes(), load);
  const Vec3 size = kHi - kLo;
  const double total = 2 * (size.x() * size.y() + size.y() * size.z() + size.x() * size.z());
  double area = 0.0, push_z_top = 0.0;
  Vec3 sum = Vec3::Zero();
  for (const LoadedFace& f : load.faces) {
    area += f.area;
    sum += f.resultant;
    EXPECT_LT((f.resultant + f.area * f.normal).norm(), 1e-12 * f.area);
    if (f.centroid.z() > kHi.z() - 1e-9) push_z_top += f.resultant.z();
  }
  EXPECT_NEAR(area, total, 1e-12 * total);
  EXPECT_LT(sum.norm(), 1e-12 * total);
  EXPECT_NEAR(push_z_top, -size.x() * size.y(), 1e-12 * total);
}

// A free block under a body force b: every node accelerates with b, and the central
// difference integrates a constant acceleration exactly, u = ½ b t².
TEST_P(SurfaceLoadOn, GravityAcceleratesAFreeBlockUniformly) {
  FemModel model = make_fem_model(distorted_box(GetParam()), ElasticMaterial{70e9, 0.22, 2500.0});
  model.body_acceleration = Vec3(0.5, -1.0, -9.81);
  FemState st = make_state(model);
  const double dt = 1e-7;
  const int n = 200;
  for (int k = 0; k < n; ++k) step(model, st, dt);
  const double t = n * dt;
  const Vec3 u = 0.5 * model.body_acceleration * t * t, v = model.body_acceleration * t;
  for (Index i = 0; i < model.num_nodes(); ++i) {
    EXPECT_LT((st.u.row(i).transpose() - u).norm(), 1e-9 * u.norm()) << "node " << i;
    EXPECT_LT((st.v.row(i).transpose() - v).norm(), 1e-9 * v.norm()) << "node " << i;
  }
  // The body force's work is the kinetic energy it gave (no strain): the balance closes,
  // with the scheme's own kinetic energy ½ m v^{n−½}·v^{n+½} (central_difference.hpp).
  EXPECT_GT(st.energy.external_work, 0.0);
  EXPECT_LT(std::abs(st.energy.balance_residual()), 1e-9 * st.energy.external_work);
}

INSTANTIATE_TEST_SUITE_P(Elements, SurfaceLoadOn,
                         ::testing::Values(ElementType::H8, ElementType::T4),
                         [](const auto& p) { return std::string(to_string(p.param)); });

TEST(SurfaceLoadInput, ZeroTractionOrNoFreeFaceIsRefusedNamingTheLoad) {
  const VolumeMesh m = make_box(kLo, kHi, {2, 2, 2});
  const FaceAdjacency adj = build_face_adjacency(m);
  SurfaceLoad zero;
  zero.name = "pull";
  try {
    resolve_surface_load(m, adj, NodeSelector::all_nodes(), zero);
    FAIL() << "a zero traction was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("load 'pull': traction is zero"), std::string::npos);
  }
  // The mid plane z = 0.025 holds nodes but no free face.
  SurfaceLoad mid;
  mid.name = "mid";
  mid.traction = Vec3(0, 0, 1);
  try {
    resolve_surface_load(m, adj, NodeSelector::on_plane(Vec3(0, 0, 0.025), Vec3::UnitZ()), mid);
    FAIL() << "a load without a free face was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("load 'mid': selects 9 nodes"), std::string::npos)
        << e.what();
  }
}

} // namespace
