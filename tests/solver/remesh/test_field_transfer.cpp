// FE → DE field transfer (sec. 5.1, eq. 26–27): point location and the
// inverse isoparametric map, exact transfer of linear fields and of their gradients, the
// ½ of θ = ½ ∇×u, and the transfer's two physical contracts on a packed region — a
// rigid motion transfers into zero beam forces, a uniform strain into the FE stress.
#include "../shipped_calibration.hpp"
#include "shared/dem/beam_assembly.hpp"
#include "shared/io/calibration_cache.hpp"
#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/generators.hpp"
#include "shared/util/error.hpp"
#include "solver/dem/dem_model.hpp"
#include "solver/fem/face_projection.hpp"
#include "solver/fem/shape_functions.hpp"
#include "solver/remesh/field_transfer.hpp"
#include "solver/remesh/region_packing.hpp"
#include "tests/solver/fem/fem_test_meshes.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <numeric>
#include <random>

using namespace fdem;

namespace {

constexpr double kE = 200e9, kNu = 0.3, kRho = 7800.0;

const Vec3 kLo(0.1, -0.2, 0.3), kHi(1.1, 0.5, 1.0);
constexpr std::array<Index, 3> kCells{4, 3, 3};

// A box mesh whose interior nodes are moved by up to 20 % of a cell: the H8 map is then
// genuinely trilinear (Newton needs several iterations), the outer faces stay planar.
FemModel distorted_box(ElementType type, unsigned seed) {
  VolumeMesh mesh = make_box(kLo, kHi, kCells, type);
  test::distort_interior(mesh, kLo, kHi, kCells, 0.2, seed);
  return make_fem_model(std::move(mesh), ElasticMaterial{kE, kNu, kRho});
}

std::vector<Index> all_elements(const FemModel& m) {
  std::vector<Index> e(static_cast<std::size_t>(m.num_elements()));
  std::iota(e.begin(), e.end(), Index{0});
  return e;
}

MatX3d random_points_in_box(Index n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  MatX3d p(n, 3);
  for (Index i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) p(i, k) = kLo[k] + u(rng) * (kHi[k] - kLo[k]);
  return p;
}

// A random point of the reference element: the cube, or the unit simplex.
std::array<double, 3> random_local(ElementType type, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::array<double, 3> xi{u(rng), u(rng), u(rng)};
  if (type == ElementType::T4) {
    for (double& x : xi) x = 0.5 * (x + 1.0);
    while (xi[0] + xi[1] + xi[2] > 1.0)
      xi = {0.5 * (u(rng) + 1), 0.5 * (u(rng) + 1), 0.5 * (u(rng) + 1)};
  }
  return xi;
}

MatX3d linear_field(const FemModel& m, const Vec3& a, const Mat3& g) {
  MatX3d f(m.num_nodes(), 3);
  for (Index i = 0; i < m.num_nodes(); ++i)
    f.row(i) = (a + g * m.mesh.nodes.row(i).transpose()).transpose();
  return f;
}

Mat3 rotation(const Vec3& theta) {
  return quat_from_rotation_vector(theta).toRotationMatrix();
}

class ElementTypes : public ::testing::TestWithParam<ElementType> {};

} // namespace

// ---------------------------------------------------------------------------------------
// 1. Point location and the inverse map.

TEST_P(ElementTypes, LocateInvertsTheIsoparametricMap) {
  const FemModel m = distorted_box(GetParam(), 7);
  const auto elements = all_elements(m);
  const ElementLocator locator(m.mesh, elements);
  const double h = (kHi - kLo).norm();

  // Random points of the box (which the mesh covers exactly): each is found inside an
  // element, and x(ξ) gives it back.
  const MatX3d p = random_points_in_box(2000, 11);
  double worst = 0.0;
  for (Index i = 0; i < p.rows(); ++i) {
    const Point3 x = p.row(i).transpose();
    const ElementPoint ep = locator.locate(x);
    ASSERT_TRUE(ep.inside) << "point " << i;
    EXPECT_EQ(ep.distance, 0.0);
    worst = std::max(worst, (map_to_reference(m.mesh, ep.element, ep.xi) - x).norm());
  }
  std::printf("%s: max |x(xi) - p| / box diagonal = %.2e\n", to_string(GetParam()), worst / h);
  EXPECT_LT(worst, 1e-12 * h);

  // From the forward map: a point made from (e, ξ) is located in e at ξ (interior ξ, so
  // the element is unique).
  std::mt19937 rng(5);
  std::uniform_int_distribution<Index> pick(0, m.num_elements() - 1);
  for (int t = 0; t < 500; ++t) {
    const Index e = pick(rng);
    std::array<double, 3> xi = random_local(GetParam(), rng);
    for (double& c : xi) c *= 0.98; // keep off the faces
    const ElementPoint ep = locator.locate(map_to_reference(m.mesh, e, xi));
    ASSERT_TRUE(ep.inside);
    ASSERT_EQ(ep.element, e);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(ep.xi[k], xi[k], 1e-11);
  }
}

TEST_P(ElementTypes, PointOutsideTakesTheNearestCandidateAtItsClosestPoint) {
  const FemModel m = distorted_box(GetParam(), 8);
  // Candidates: the elements of the lower half (z < mid, a grid plane of the box).
  const double mid = kLo.z() + (kHi.z() - kLo.z()) / 3.0;
  std::vector<Index> lower;
  for (Index e = 0; e < m.num_elements(); ++e)
    if (element_centroid(m.mesh, e).z() < mid) lower.push_back(e);
  const ElementLocator locator(m.mesh, lower);
  // The plane z = mid is a grid plane whose nodes lie on the box boundary only at its
  // rim; distort_interior moves the interior ones, so test against the outer face x = kLo
  // (planar) instead: points a small distance outside it, below z = mid.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  const double gap = 1e-3;
  for (int t = 0; t < 200; ++t) {
    const Point3 p(kLo.x() - gap, kLo.y() + u(rng) * (kHi.y() - kLo.y()),
                   kLo.z() + u(rng) * (mid - kLo.z()) * 0.9);
    const ElementPoint ep = locator.locate(p);
    EXPECT_FALSE(ep.inside);
    EXPECT_TRUE(std::find(lower.begin(), lower.end(), ep.element) != lower.end());
    EXPECT_NEAR(ep.distance, gap, 1e-12);
    const Point3 foot = map_to_reference(m.mesh, ep.element, ep.xi);
    EXPECT_LT((foot - (p + Vec3(gap, 0, 0))).norm(), 1e-11);
  }
  // A point of the upper part, outside every candidate: the nearest candidate is found
  // (checked against brute force over all candidates).
  for (int t = 0; t < 100; ++t) {
    const Point3 p(kLo.x() + u(rng) * (kHi.x() - kLo.x()), kLo.y() + u(rng) * (kHi.y() - kLo.y()),
                   mid + 0.05 + 0.3 * u(rng));
    const ElementPoint ep = locator.locate(p);
    double brute = std::numeric_limits<double>::infinity();
    for (const Index e : lower) brute = std::min(brute, local_coordinates(m.mesh, e, p).distance);
    // Interior nodes move by at most 0.2 × 0.233 < 0.05 in z: the point is above every
    // candidate.
    ASSERT_FALSE(ep.inside);
    EXPECT_NEAR(ep.distance, brute, 1e-14);
    EXPECT_NEAR((map_to_reference(m.mesh, ep.element, ep.xi) - p).norm(), ep.distance, 1e-12);
  }
}

std::string element_type_name(const ::testing::TestParamInfo<ElementType>& param_info) {
  return to_string(param_info.param);
}
INSTANTIATE_TEST_SUITE_P(FieldTransfer, ElementTypes,
                         ::testing::Values(ElementType::H8, ElementType::T4), element_type_name);

// ---------------------------------------------------------------------------------------
// 2. Linear fields are reproduced exactly, with their gradients; θ = ½ ∇×u.

TEST_P(ElementTypes, LinearFieldsAndTheirGradientsTransferExactly) {
  const FemModel m = distorted_box(GetParam(), 9);
  FemState s = make_state(m);
  const Vec3 a(1e-3, -2e-3, 0.5e-3), b(0.3, -0.1, 0.2);
  Mat3 g, gv;
  g << 1.0e-3, 2.0e-4, -3.0e-4, -5.0e-4, 2.0e-3, 1.0e-4, 4.0e-4, -6.0e-4, -1.5e-3;
  gv << 3.0, -1.0, 2.0, 0.5, -2.0, 4.0, -1.5, 1.0, 1.0;
  s.u = linear_field(m, a, g);
  s.v = linear_field(m, b, gv);

  const MatX3d p = random_points_in_box(1500, 21);
  const auto elements = all_elements(m);
  const TransferredFields t = transfer_from_fe(m, s, elements, p);
  ASSERT_EQ(t.displacement.rows(), p.rows());
  EXPECT_EQ(t.outside, 0);
  double u_scale = s.u.cwiseAbs().maxCoeff(), v_scale = s.v.cwiseAbs().maxCoeff();
  double err_u = 0, err_v = 0, err_g = 0, err_theta = 0, err_omega = 0;
  for (Index i = 0; i < p.rows(); ++i) {
    const Vec3 x = p.row(i).transpose();
    err_u = std::max(err_u, (t.displacement.row(i).transpose() - (a + g * x)).norm() / u_scale);
    err_v = std::max(err_v, (t.velocity.row(i).transpose() - (b + gv * x)).norm() / v_scale);
    const ElementPoint ep = local_coordinates(m.mesh, t.element[i], x);
    EXPECT_TRUE(ep.inside);
    err_g =
        std::max(err_g, (displacement_gradient(m, s.u, t.element[i], ep.xi) - g).norm() / g.norm());
    err_theta =
        std::max(err_theta,
                 (rotation_vector_from_quat(t.orientation[i]) - axial_vector(g)).norm() / g.norm());
    err_omega = std::max(
        err_omega, (t.angular_velocity.row(i).transpose() - axial_vector(gv)).norm() / gv.norm());
  }
  std::printf("%s: relative errors u %.1e v %.1e grad u %.1e theta %.1e omega %.1e\n",
              to_string(GetParam()), err_u, err_v, err_g, err_theta, err_omega);
  EXPECT_LT(err_u, 1e-12);
  EXPECT_LT(err_v, 1e-12);
  EXPECT_LT(err_g, 1e-10);
  EXPECT_LT(err_theta, 1e-10);
  EXPECT_LT(err_omega, 1e-10);
  // θ = ½ ∇×u written out, against the axial vector used above.
  const Vec3 half_curl(0.5 * (g(2, 1) - g(1, 2)), 0.5 * (g(0, 2) - g(2, 0)),
                       0.5 * (g(1, 0) - g(0, 1)));
  EXPECT_LT((axial_vector(g) - half_curl).norm(), 1e-18);
}

TEST_P(ElementTypes, RigidRotationGivesItsRotationVector) {
  const FemModel m = distorted_box(GetParam(), 10);
  FemState s = make_state(m);
  const Vec3 theta0 = 1e-3 * Vec3(0.3, -0.8, 0.52).normalized();
  const Vec3 shift(2e-4, -1e-4, 3e-4);
  s.u = linear_field(m, shift, rotation(theta0) - Mat3::Identity());
  const MatX3d p = random_points_in_box(500, 31);
  const TransferredFields t = transfer_from_fe(m, s, all_elements(m), p);
  double worst = 0.0;
  for (Index i = 0; i < p.rows(); ++i)
    worst = std::max(worst, (rotation_vector_from_quat(t.orientation[i]) - theta0).norm());
  // axial(R − I) = sin φ n, so the error is φ − sin φ ≈ φ³/6 (≤ the O(φ²) promised); the
  // paper's eq. 31 without the ½ would be off by φ itself.
  const double phi = theta0.norm();
  std::printf("%s: |theta - theta0| = %.2e for phi = %.0e (phi^3/6 = %.2e)\n",
              to_string(GetParam()), worst, phi, phi * phi * phi / 6);
  EXPECT_LT(worst, phi * phi * phi / 6 * 1.01 + 1e-15);
}

// A coupling row moved to its DE centre reads any linear field there exactly, on every
// element face of a distorted mesh, for centres up to half a cell behind the face.
TEST_P(ElementTypes, CouplingRowsExtrapolatedToTheCentresReadLinearFieldsThere) {
  const FemModel m = distorted_box(GetParam(), 11);
  const Vec3 b(0.3, -0.1, 0.2);
  Mat3 g;
  g << 3.0, -1.0, 2.0, 0.5, -2.0, 4.0, -1.5, 1.0, 1.0;
  const MatX3d f = linear_field(m, b, g);
  const int npe = nodes_per_element(m.mesh.type), npf = nodes_per_face(m.mesh.type);
  const int faces = m.mesh.type == ElementType::H8 ? 6 : 4;
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double cell = (kHi - kLo).minCoeff() / 4;
  CouplingInterface iface;
  std::vector<Vec3> centres;
  for (Index e = 0; e < m.num_elements(); e += 3)
    for (int lf = 0; lf < faces; ++lf) {
      const std::array<Index, 4> fn = element_face(m.mesh, e, lf);
      CouplingPoint cp;
      cp.particle = static_cast<Index>(centres.size());
      cp.fe_element = e;
      cp.num_nodes = npf;
      Point3 x = Point3::Zero();
      if (npf == 4) {
        const double eta = 2 * u(rng) - 1, xi = 2 * u(rng) - 1;
        std::array<double, 4> n;
        q4_shape({xi, eta}, n);
        for (int a = 0; a < 4; ++a) x += n[a] * m.mesh.nodes.row(fn[a]).transpose();
      } else {
        double l1 = u(rng), l2 = u(rng);
        if (l1 + l2 > 1) l1 = 1 - l1, l2 = 1 - l2;
        const std::array<double, 3> n{1 - l1 - l2, l1, l2};
        for (int a = 0; a < 3; ++a) x += n[a] * m.mesh.nodes.row(fn[a]).transpose();
      }
      cp.face_point = cp.point = x;
      // Behind the face: away from the element's centroid, up to half a cell.
      const Vec3 out = (x - element_centroid(m.mesh, e)).normalized();
      Vec3 d = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * cell;
      if (d.dot(out) < 0) d -= 2 * d.dot(out) * out;
      centres.push_back(x + d);
      iface.points.push_back(cp);
    }
  MatX3d ref(static_cast<Index>(centres.size()), 3);
  for (std::size_t k = 0; k < centres.size(); ++k)
    ref.row(static_cast<Index>(k)) = centres[k].transpose();
  // Half way (the solver's default): the row reads the field at X* + ½ (X_p − X*).
  CouplingInterface half = iface;
  extrapolate_to_centres(m.mesh, half, ref, 0.5);
  double half_worst = 0.0;
  for (const CouplingPoint& cp : half.points) {
    const Vec3 at = 0.5 * (cp.face_point + ref.row(cp.particle).transpose());
    EXPECT_LT((cp.point - at).norm(), 1e-15);
    Vec3 read = Vec3::Zero();
    for (int a = 0; a < npe; ++a) read += cp.shape[a] * f.row(cp.nodes[a]).transpose();
    half_worst = std::max(half_worst, (read - (b + g * at)).norm());
  }
  EXPECT_LT(half_worst, 1e-12 * f.cwiseAbs().maxCoeff());
  EXPECT_THROW(extrapolate_to_centres(m.mesh, half, ref, 1.5), InputError);
  extrapolate_to_centres(m.mesh, iface, ref);
  double worst = 0.0, face_worst = 0.0;
  for (const CouplingPoint& cp : iface.points) {
    ASSERT_EQ(cp.num_nodes, npe);
    const Vec3 x = ref.row(cp.particle).transpose();
    EXPECT_EQ((cp.point - x).norm(), 0.0);
    double sum = 0.0;
    Vec3 read = Vec3::Zero();
    for (int a = 0; a < npe; ++a) {
      EXPECT_EQ(cp.nodes[a], m.mesh.elements(cp.fe_element, a));
      sum += cp.shape[a];
      read += cp.shape[a] * f.row(cp.nodes[a]).transpose();
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    worst = std::max(worst, (read - (b + g * x)).norm());
    face_worst = std::max(face_worst, (b + g * cp.face_point - (b + g * x)).norm());
  }
  std::printf("%s: %zu rows, |v(X_p) - row| %.1e (the face point's value is off by up to %.2f)\n",
              to_string(GetParam()), iface.points.size(), worst, face_worst);
  EXPECT_LT(worst, 1e-12 * f.cwiseAbs().maxCoeff());
  EXPECT_GT(face_worst, 0.1);

  CouplingInterface bad;
  bad.points.push_back(CouplingPoint{});
  bad.points.back().fe_element = m.num_elements();
  EXPECT_THROW(extrapolate_to_centres(m.mesh, bad, ref), InputError);
}

// ---------------------------------------------------------------------------------------
// 3–4. On a packed region with calibrated beams.

namespace {

CalibrationEntry calibration_200gpa() {
  return test::shipped_calibration(kE, kNu);
}

// 32 mean radii across: about the calibration block's cross-section (33.9 radii), so that
// the wall layers weigh about as much as they did when E_μ, r_μ were fitted.
constexpr double kSide = 0.016;
constexpr double kRadius = 0.5e-3;

// A 4×4×4 H8 cube, all of it packed with the calibration's recipe, and its beam parameters.
struct PackedCube {
  FemModel fe;
  PackedRegion region;
  CalibrationEntry cal;
  DemParameters params;

  PackedCube() {
    VolumeMesh mesh = make_box(Vec3::Zero(), Vec3::Constant(kSide), {4, 4, 4});
    fe = make_fem_model(std::move(mesh), ElasticMaterial{kE, kNu, kRho});
    cal = calibration_200gpa();
    CookConfig cook;
    cook.radii.mean = kRadius;
    cook.radii.spread = cal.recipe.radius_spread;
    cook.coordination = cal.recipe.coordination_target;
    cook.seed = 4;
    region = pack_region(fe.mesh, build_face_adjacency(fe.mesh), all_elements(fe), cook, kRho,
                         "test cube");
    params.density = region.density;
    params.beam = BeamMaterial{cal.E_mu, cal.nu_mu, cal.r_mu};
    params.contact = false;
  }

  // DEs placed by the transfer of the FE state (θ scaled by theta_factor to mimic eq. 31).
  std::unique_ptr<DemModel> place(const TransferredFields& t, double theta_factor = 1.0) const {
    auto de = std::make_unique<DemModel>(region.packing, params);
    std::vector<Quat> q = t.orientation;
    for (Quat& qi : q) qi = quat_from_rotation_vector(theta_factor * rotation_vector_from_quat(qi));
    de->set_configuration(region.packing.position + t.displacement, q);
    de->compute_forces();
    return de;
  }
  TransferredFields transfer(const FemState& s) const {
    return transfer_from_fe(fe, s, region.elements, region.packing.position);
  }
};

PackedCube& cube() {
  static PackedCube c;
  return c;
}

double max_beam_force(const DemModel& de) {
  double f = 0.0;
  for (Index b = 0; b < de.num_beams(); ++b) f = std::max(f, de.beam_response(b).force_i.norm());
  return f;
}

// Love–Weber mean stress of the beams whose midpoint is in `box` (all when empty), over the
// volume `volume`: σ = (1/V) Σ_b (x_j − x_i) ⊗ F_b→i, each beam once (the ½ of the
// per-particle form Σ_p Σ_{b∋p} ½ … is there because that form meets every beam twice).
// Tension positive: a stretched beam pulls i towards j. Symmetric part (the skew part
// balances the beam torques).
Mat3 love_stress(const DemModel& de, double volume, const Box3& box = Box3{}) {
  Mat3 s = Mat3::Zero();
  const auto& x = de.particles().position;
  for (Index b = 0; b < de.num_beams(); ++b) {
    const Index i = de.beams().pairs(b, 0), j = de.beams().pairs(b, 1);
    const Vec3 xi = x.row(i).transpose(), xj = x.row(j).transpose();
    if (!box.empty() && !box.contains(0.5 * (xi + xj))) continue;
    s += (xj - xi) * de.beam_response(b).force_i.transpose();
  }
  s /= volume;
  return 0.5 * (s + s.transpose());
}

Mat3 hooke(const Mat3& eps, double e, double nu) {
  const double lambda = e * nu / ((1 + nu) * (1 - 2 * nu)), mu = e / (2 * (1 + nu));
  return lambda * eps.trace() * Mat3::Identity() + 2 * mu * eps;
}

double relative(const Mat3& a, const Mat3& b) {
  return (a - b).norm() / b.norm();
}

double contract(const Mat3& a, const Mat3& b) {
  return a.cwiseProduct(b).sum();
}

} // namespace

TEST(FieldTransferPacked, RigidMotionTransfersIntoZeroBeamForces) {
  PackedCube& c = cube();
  FemState s = make_state(c.fe);
  const Vec3 centre = Vec3::Constant(0.5 * kSide);
  const Vec3 theta0 = 1e-3 * Vec3(0.6, -0.3, 0.74).normalized();
  const Mat3 r = rotation(theta0);
  const Vec3 shift(3e-5, -2e-5, 1e-5), v0(0.4, -0.2, 0.1), omega(30.0, 10.0, -20.0);
  for (Index i = 0; i < c.fe.num_nodes(); ++i) {
    const Vec3 x = c.fe.mesh.nodes.row(i).transpose();
    s.u.row(i) = (shift + (r - Mat3::Identity()) * (x - centre)).transpose();
    s.v.row(i) = (v0 + omega.cross(x - centre)).transpose();
  }
  const TransferredFields t = c.transfer(s);
  const auto rigid = c.place(t);

  // The rigid velocity comes over exactly: v = v0 + ω × (X − c), spin ω.
  double err_v = 0, err_w = 0;
  for (Index p = 0; p < rigid->num_particles(); ++p) {
    const Vec3 x = c.region.packing.position.row(p).transpose();
    err_v = std::max(err_v, (t.velocity.row(p).transpose() - v0 - omega.cross(x - centre)).norm());
    err_w = std::max(err_w, (t.angular_velocity.row(p).transpose() - omega).norm());
  }
  EXPECT_LT(err_v, 1e-12 * v0.norm());
  EXPECT_LT(err_w, 1e-12 * omega.norm());

  // Scale: the same packing under a uniform strain of the rotation's size.
  FemState strained = make_state(c.fe);
  Mat3 eps = Mat3::Zero();
  eps(2, 2) = 1e-3;
  strained.u = linear_field(c.fe, Vec3::Zero(), eps);
  const double scale = max_beam_force(*c.place(c.transfer(strained)));

  // The paper's eq. 31 (θ = ∇×u, no ½): the DEs then turn twice as far as the material.
  const auto doubled = c.place(t, 2.0);

  const double ratio = max_beam_force(*rigid) / scale;
  const double ratio_doubled = max_beam_force(*doubled) / scale;
  std::printf("rigid: %lld DEs (%lld outside the elements, max %.2e r), %lld beams; max beam "
              "force / max under strain 1e-3: %.2e (theta = curl u: %.2e)\n",
              static_cast<long long>(rigid->num_particles()), static_cast<long long>(t.outside),
              t.max_outside_distance / kRadius, static_cast<long long>(rigid->num_beams()), ratio,
              ratio_doubled);
  // Positions are exactly rigid (a linear field is interpolated exactly); what is left is
  // the rotation φ − sin φ ≈ φ³/6 that θ = axial(R − I) misses: ~1e-8 of the strain forces.
  EXPECT_LT(ratio, 1e-3);
  EXPECT_GT(ratio_doubled, 1e-2);
}

namespace {

// Static relaxation of the interior with the boundary DEs (on_boundary) held at their
// transferred state, as the coupling holds them to the FE: K_ff Δa_f = −(K a₀)_f with K
// the beam network's reference tangent (shared/dem/beam_assembly.hpp) and a₀ the
// transferred (affine) dofs. Interior clusters that no held DE reaches (rattlers, loose
// pairs) have rigid modes and stay where the transfer put them. Factorised once.
class InteriorRelaxation {
public:
  explicit InteriorRelaxation(const PackedCube& c) : n_(c.region.packing.num_particles()) {
    const DemModel de(c.region.packing, c.params);
    const auto& beams = de.beams();
    std::vector<Index> parent(static_cast<std::size_t>(n_));
    std::iota(parent.begin(), parent.end(), Index{0});
    auto root = [&](Index i) {
      while (parent[i] != i) i = parent[i] = parent[parent[i]];
      return i;
    };
    for (Index b = 0; b < beams.size(); ++b)
      parent[root(beams.pairs(b, 0))] = root(beams.pairs(b, 1));
    std::vector<std::uint8_t> anchored(static_cast<std::size_t>(n_), 0);
    for (Index p = 0; p < n_; ++p)
      if (c.region.packing.on_boundary[p]) anchored[root(p)] = 1;
    free_dof_.assign(static_cast<std::size_t>(6 * n_), -1);
    Index nf = 0;
    for (Index p = 0; p < n_; ++p)
      if (!c.region.packing.on_boundary[p] && anchored[root(p)])
        for (int a = 0; a < 6; ++a) free_dof_[6 * p + a] = nf++;

    const std::vector<Quat> identity(static_cast<std::size_t>(n_), Quat::Identity());
    k_ = assemble_beam_tangent(c.region.packing.position, identity, beams.pairs, beams.stiffness,
                               beams.ends);
    std::vector<Eigen::Triplet<double>> trip;
    for (Index col = 0; col < k_.outerSize(); ++col)
      for (Eigen::SparseMatrix<double>::InnerIterator it(k_, col); it; ++it)
        if (free_dof_[it.row()] >= 0 && free_dof_[col] >= 0)
          trip.emplace_back(free_dof_[it.row()], free_dof_[col], it.value());
    kff_.resize(nf, nf);
    kff_.setFromTriplets(trip.begin(), trip.end());
    solver_.compute(kff_);
    if (solver_.info() != Eigen::Success) throw std::runtime_error("K_ff is not factorisable");
  }

  // Relaxed positions and orientations from the transferred fields.
  std::pair<MatX3d, std::vector<Quat>> relax(const PackedCube& c,
                                             const TransferredFields& t) const {
    Eigen::VectorXd a0(6 * n_);
    for (Index p = 0; p < n_; ++p) {
      a0.segment<3>(6 * p) = t.displacement.row(p).transpose();
      a0.segment<3>(6 * p + 3) = rotation_vector_from_quat(t.orientation[p]);
    }
    const Eigen::VectorXd r0 = k_ * a0;
    Eigen::VectorXd rhs(kff_.rows());
    for (Index d = 0; d < 6 * n_; ++d)
      if (free_dof_[d] >= 0) rhs[free_dof_[d]] = -r0[d];
    const Eigen::VectorXd delta = solver_.solve(rhs);
    EXPECT_LT((kff_ * delta - rhs).norm(), 1e-8 * rhs.norm());
    std::pair<MatX3d, std::vector<Quat>> out{c.region.packing.position,
                                             std::vector<Quat>(static_cast<std::size_t>(n_))};
    for (Index p = 0; p < n_; ++p) {
      Eigen::Matrix<double, 6, 1> a = a0.segment<6>(6 * p);
      for (int i = 0; i < 6; ++i)
        if (free_dof_[6 * p + i] >= 0) a[i] += delta[free_dof_[6 * p + i]];
      out.first.row(p) += a.head<3>().transpose();
      out.second[p] = quat_from_rotation_vector(a.tail<3>());
    }
    return out;
  }

private:
  Index n_;
  std::vector<Index> free_dof_;
  Eigen::SparseMatrix<double> k_, kff_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver_;
};

} // namespace

// The FE stress C:ε (E = 200 GPa, ν = 0.3) against the DE Love stress, for a uniaxial and
// a general strain of 1e-4.
//
// AFFINE (the transferred state itself): every beam sees the affine motion, which the
// network's non-affine fluctuations would soften — a Voigt-type upper estimate. Measured on
// this packing (whole region, V = region volume): bulk part +9 %, deviatoric part +60 %,
// relative tensor error 0.25 (uniaxial strain) and 0.27 (general). Asserted: the
// minimum-potential-energy bound ε:σ_affine ≥ ε:σ_relaxed (exact: both are 2W/V, and the
// relaxed state minimises W for the same held boundary), and a tensor error below 0.35.
//
// RELAXED (boundary DEs held at the transferred state, interior in static equilibrium):
// the stress of the beams with their midpoint at least 3 radii from the faces. Measured:
// tensor error 0.064 and 0.096, σ_zz +7 % and +4 %. What remains is (i) the calibration's
// modulus being that of a walled block (its F/A includes the looser wall layers, so the
// bulk of a packing is a little stiffer than E) and (ii) the held boundary, which stiffens
// the fluctuations near it: on the same recipe the error falls with size, 0.09–0.15 at 24
// radii, 0.06–0.10 at 32, 0.055–0.06 at 40. Asserted: below 0.12 at 32 radii. The whole
// region relaxed (reported only: it includes the held layer) is off by ~0.10, σ_zz −5 %.
TEST(FieldTransferPacked, UniformStrainTransfersIntoTheFeStress) {
  PackedCube& c = cube();
  const InteriorRelaxation relaxation(c);
  Mat3 general;
  general << 1.0, 0.2, -0.1, 0.2, -0.3, 0.15, -0.1, 0.15, 0.5;
  Mat3 uniaxial = Mat3::Zero();
  uniaxial(2, 2) = 1.0;
  const std::array<std::pair<const char*, Mat3>, 2> cases{
      {{"uniaxial strain", 1e-4 * uniaxial}, {"general strain", 1e-4 * general}}};
  const double margin = 3.0 * kRadius;
  Box3 inner;
  inner.extend(Vec3::Constant(margin));
  inner.extend(Vec3::Constant(kSide - margin));
  const double inner_volume = std::pow(kSide - 2 * margin, 3);

  for (const auto& [name, eps] : cases) {
    FemState s = make_state(c.fe);
    s.u = linear_field(c.fe, Vec3(1e-6, 0, -2e-6), eps);
    const TransferredFields t = c.transfer(s);
    const auto de = c.place(t);
    const Mat3 fe_stress = hooke(eps, kE, kNu);
    const Mat3 affine = love_stress(*de, c.region.volume);
    const auto [x, q] = relaxation.relax(c, t);
    de->set_configuration(x, q);
    de->compute_forces();
    const Mat3 relaxed_whole = love_stress(*de, c.region.volume);
    const Mat3 relaxed_inner = love_stress(*de, inner_volume, inner);

    auto deviator = [](const Mat3& m) { return Mat3(m - m.trace() / 3 * Mat3::Identity()); };
    auto report = [&](const char* what, const Mat3& sig) {
      std::printf(
          "  %-22s sigma_zz %.4g MPa (x%.3f)  bulk x%.3f  deviator x%.3f  tensor error "
          "%.3f\n",
          what, sig(2, 2) / 1e6, sig(2, 2) / fe_stress(2, 2), sig.trace() / fe_stress.trace(),
          contract(deviator(sig), deviator(eps)) / contract(deviator(fe_stress), deviator(eps)),
          relative(sig, fe_stress));
    };
    std::printf("%s 1e-4: FE sigma_zz %.4g MPa; DE (%lld DEs):\n", name, fe_stress(2, 2) / 1e6,
                static_cast<long long>(de->num_particles()));
    report("affine, whole", affine);
    report("relaxed, whole", relaxed_whole);
    report("relaxed, interior", relaxed_inner);

    EXPECT_GT(contract(eps, affine), contract(eps, relaxed_whole)) << name;
    EXPECT_LT(relative(affine, fe_stress), 0.35) << name;
    EXPECT_LT(relative(relaxed_inner, fe_stress), 0.12) << name;
  }
}
