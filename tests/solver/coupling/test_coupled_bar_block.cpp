// FE–DE coupling (sec. 4) on a small bar whose lower half is DE and upper half FE:
// interface geometry, the algebra of C and L, and the physics of the coupled step
// (translation and rotation pass unchanged, momentum is conserved, the constraint holds
// every step, coupling forces do no net work and the energy of the whole balances).
#include "../shipped_calibration.hpp"
#include "shared/io/calibration_cache.hpp"
#include "shared/mesh/generators.hpp"
#include "shared/util/error.hpp"
#include "solver/coupling/coupled_step.hpp"
#include "solver/fem/central_difference.hpp"
#include "solver/fem/deactivation.hpp"
#include "solver/fem/gauss_fields.hpp"
#include "solver/remesh/field_transfer.hpp"
#include "solver/remesh/region_packing.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <random>

#include <filesystem>

using namespace fdem;

namespace {

constexpr double kE = 200e9, kNu = 0.3, kRho = 8000.0;
constexpr double kSide = 0.01, kLength = 0.03, kMid = 0.015;

CalibrationEntry calibration_200gpa() {
  return test::shipped_calibration(kE, kNu);
}

struct CoupledBar {
  FemModel fe;
  FemState fs;
  std::unique_ptr<DemModel> de;
  PackedRegion region;
  LagrangeCoupling coupling;
  CouplingWork work;

  // FE 4×4×12 H8 over the whole bar; the elements below z = kMid become DE.
  // `at_centre`: rows at the DE centres (de.coupling_point: centre).
  explicit CoupledBar(std::vector<BoundaryCondition> fe_bcs = {}, bool lever_arm = true,
                      double radius = 0.6e-3, bool at_centre = false) {
    VolumeMesh mesh = make_box(Vec3(0, 0, 0), Vec3(kSide, kSide, kLength), {4, 4, 12});
    fe = make_fem_model(std::move(mesh), ElasticMaterial{kE, kNu, kRho}, std::move(fe_bcs));
    fs = make_state(fe);
    std::vector<Index> lower;
    for (Index e = 0; e < fe.num_elements(); ++e)
      if (element_centroid(fe.mesh, e).z() < kMid) lower.push_back(e);
    const FaceAdjacency adjacency = build_face_adjacency(fe.mesh);
    CookConfig cook;
    cook.radii.mean = radius;
    cook.radii.spread = 0.25;
    cook.seed = 3;
    region = pack_region(fe.mesh, adjacency, lower, cook, kRho, "test region");
    deactivate_elements(fe, fs, region.elements);
    const CalibrationEntry cal = calibration_200gpa();
    DemParameters p;
    p.density = region.density;
    p.beam = BeamMaterial{cal.E_mu, cal.nu_mu, cal.r_mu};
    de = std::make_unique<DemModel>(region.packing, p);
    CouplingInterface iface = find_coupling_interface(
        fe.mesh, adjacency, region.elements, fs.element_active, region.packing.position,
        region.packing.radius, region.packing.on_boundary);
    if (at_centre) extrapolate_to_centres(fe.mesh, iface, region.packing.position);
    coupling = LagrangeCoupling(std::move(iface), fe, fs, *de, lever_arm);
  }
  double dt = 0.0;
  void start() {
    dt = 0.5 * std::min(critical_time_step(fe, fs), de->critical_time_step());
    start_coupled(fe, fs, *de, coupling, dt, work);
  }
  void step() { coupled_step(fe, fs, *de, coupling, dt, dt, work); }
  Vec3 momentum_total() const { return momentum(fs) + de->linear_momentum(); }
};

} // namespace

TEST(CouplingInterface, CoupledDEsFaceTheInterfacePlaneOnly) {
  CoupledBar bar;
  const CouplingInterface& iface = bar.coupling.interface();
  EXPECT_EQ(iface.coupling_faces, 16);
  EXPECT_EQ(iface.coupling_faces_without_point, 0);
  EXPECT_EQ(iface.unmatched_particles, 0);
  ASSERT_GT(iface.points.size(), 16u);
  EXPECT_LT(static_cast<Index>(iface.points.size()), iface.boundary_particles);
  for (const CouplingPoint& cp : iface.points) {
    EXPECT_NEAR(cp.point.z(), kMid, 1e-12);
    const double r = bar.region.packing.radius[cp.particle];
    // A boundary DE sits about one radius from the wall it touches.
    EXPECT_NEAR(cp.distance, r, 0.2 * r) << "particle " << cp.particle;
    double sum = 0;
    for (int a = 0; a < 4; ++a) sum += cp.shape[a];
    EXPECT_NEAR(sum, 1.0, 1e-14);
  }
}

TEST(LagrangeCoupling, ConstraintHasFullRowRankAndLIsSpd) {
  CoupledBar bar;
  const Eigen::MatrixXd c =
      Eigen::MatrixXd(bar.coupling.constraint_matrix(bar.fe.num_nodes(), bar.de->num_particles()));
  Eigen::FullPivHouseholderQR<Eigen::MatrixXd> qr(c);
  EXPECT_EQ(qr.rank(), c.rows());
  const Eigen::MatrixXd l = Eigen::MatrixXd(bar.coupling.operator_matrix(bar.fe, bar.fs, *bar.de));
  EXPECT_LT((l - l.transpose()).cwiseAbs().maxCoeff(), 1e-12 * l.cwiseAbs().maxCoeff());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(l);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // L = C M⁻¹ Cᵀ against the dense product.
  const Index nf = bar.fe.num_nodes(), nd = bar.de->num_particles();
  Eigen::VectorXd inv_m(c.cols());
  for (Index i = 0; i < nf; ++i)
    for (int k = 0; k < 3; ++k)
      inv_m[3 * i + k] = bar.fs.node_active[i] ? 1.0 / bar.fs.mass[i] : 0.0;
  for (Index p = 0; p < nd; ++p)
    for (int k = 0; k < 3; ++k) {
      inv_m[3 * nf + 3 * p + k] = 1.0 / bar.de->particles().mass[p];
      inv_m[3 * nf + 3 * nd + 3 * p + k] = 1.0 / bar.de->particles().inertia[p];
    }
  const Eigen::MatrixXd l_full = c * inv_m.asDiagonal() * c.transpose();
  EXPECT_LT((l - l_full).cwiseAbs().maxCoeff(), 1e-9 * l.cwiseAbs().maxCoeff());
  // The condensed solve (lagrange_coupling.hpp) inverts this L: Λ = L⁻¹ w against a dense
  // Cholesky of the product formed here.
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  Eigen::VectorXd w(l_full.rows());
  for (Index r = 0; r < w.size(); ++r) w[r] = normal(rng);
  const Eigen::VectorXd direct = l_full.llt().solve(w);
  const Eigen::VectorXd condensed = bar.coupling.solve(w);
  EXPECT_LT((condensed - direct).norm(), 1e-12 * direct.norm());
  EXPECT_GT(bar.coupling.num_condensed_dofs(), 0);
  EXPECT_LT(bar.coupling.num_condensed_dofs(), bar.coupling.num_constraints());
}

TEST(CoupledStep, UniformTranslationPassesUnchanged) {
  CoupledBar bar;
  const Vec3 v(1.0, -2.0, 3.0);
  for (Index i = 0; i < bar.fe.num_nodes(); ++i)
    if (bar.fs.node_active[i]) bar.fs.v.row(i) = v.transpose();
  bar.de->set_velocity(select_all(bar.de->num_particles()), v);
  initialize_state(bar.fe, bar.fs);
  bar.start();
  for (int s = 0; s < 200; ++s) bar.step();
  for (Index i = 0; i < bar.fe.num_nodes(); ++i)
    if (bar.fs.node_active[i]) {
      EXPECT_LT((bar.fs.v.row(i).transpose() - v).norm(), 1e-9);
    }
  for (Index p = 0; p < bar.de->num_particles(); ++p)
    EXPECT_LT((bar.de->particles().velocity.row(p).transpose() - v).norm(), 1e-9);
  // The multipliers stay at round-off of the interface forces' natural scale.
  EXPECT_LT(bar.coupling.multipliers().cwiseAbs().maxCoeff(), 1e-3);
}

namespace {

// Largest deviation from the rigid velocity field ω × (x − c) after 100 steps, over FE
// nodes and DEs, relative to |ω| times the bar's length.
double rigid_rotation_error(bool lever_arm, bool at_centre = false) {
  CoupledBar bar({}, lever_arm, 0.6e-3, at_centre);
  const Vec3 omega(20.0, -10.0, 30.0); // rad/s: ~1e-4 rad over the run
  const Point3 centre(0.005, 0.005, 0.015);
  for (Index i = 0; i < bar.fe.num_nodes(); ++i)
    if (bar.fs.node_active[i])
      bar.fs.v.row(i) = omega.cross(bar.fe.mesh.nodes.row(i).transpose() - centre).transpose();
  bar.de->set_rigid_velocity(select_all(bar.de->num_particles()), Vec3::Zero(), omega, centre);
  initialize_state(bar.fe, bar.fs);
  bar.start();
  for (int s = 0; s < 100; ++s) bar.step();
  double worst = 0;
  for (Index i = 0; i < bar.fe.num_nodes(); ++i)
    if (bar.fs.node_active[i]) {
      const Point3 x = bar.fe.mesh.nodes.row(i).transpose() + bar.fs.u.row(i).transpose();
      worst = std::max(worst, (bar.fs.v.row(i).transpose() - omega.cross(x - centre)).norm());
    }
  for (Index p = 0; p < bar.de->num_particles(); ++p) {
    const Point3 x = bar.de->particles().position.row(p).transpose();
    worst = std::max(
        worst, (bar.de->particles().velocity.row(p).transpose() - omega.cross(x - centre)).norm());
  }
  return worst / (omega.norm() * kLength);
}

} // namespace

// With the lever arm the interface is exact for rigid motions; what remains is linear
// FE's view of a rotation θ (a strain of order θ², and velocities that do not turn: |ω|²
// R t ~ θ |ω| R), ~1e-4 relative here. The paper's eq. 24 (no lever arm) forces the DE
// centres, one radius r inside, to move like the face: an error of order r / L.
TEST(CoupledStep, SmallRigidRotationPassesUnchanged) {
  const double with_arm = rigid_rotation_error(true);
  const double without = rigid_rotation_error(false);
  const double centre = rigid_rotation_error(true, true);
  std::printf("rigid rotation error / (|omega| L): lever arm %.3g, eq. 24 alone %.3g, rows at "
              "the DE centres %.3g\n",
              with_arm, without, centre);
  EXPECT_LT(with_arm, 5e-4);
  EXPECT_LT(centre, 5e-4);
  EXPECT_GT(without, 10 * with_arm);
}

// A uniform strain rate with a spin, v = b + G X on both sides: the rows at the DE centres
// meet it exactly, so a coupled DE is not held against the strain over its lever arm; rows at
// the face points ask the DE's point X* to move like the FE there, which the rigid DE can
// only do for the spin, so they are off by about |sym G| r.
TEST(CoupledStep, UniformStrainRateMeetsTheRowsAtTheDeCentres) {
  const Vec3 b(0.2, -0.1, 0.3);
  Mat3 g;
  g << 40.0, -10.0, 20.0, 5.0, -30.0, 25.0, -15.0, 10.0, 60.0; // 1/s
  const Vec3 spin = axial_vector(g);
  auto mismatch = [&](bool at_centre) {
    CoupledBar bar({}, true, 0.6e-3, at_centre);
    for (Index i = 0; i < bar.fe.num_nodes(); ++i)
      bar.fs.v.row(i) = (b + g * bar.fe.mesh.nodes.row(i).transpose()).transpose();
    bar.de->set_velocity_field(select_all(bar.de->num_particles()),
                               [&](const Vec3& x) { return Vec3(b + g * x); });
    bar.de->set_angular_velocity(select_all(bar.de->num_particles()), spin);
    return bar.coupling.max_velocity_mismatch(bar.fs, *bar.de, false);
  };
  const double centre = mismatch(true), face = mismatch(false);
  const Mat3 sym = 0.5 * (g + g.transpose());
  std::printf("uniform strain rate: |C v| %.2e m/s at the DE centres, %.2e at the face points "
              "(|sym G| r = %.2e)\n",
              centre, face, sym.norm() * 0.6e-3);
  EXPECT_LT(centre, 1e-14);
  EXPECT_GT(face, 0.2 * sym.norm() * 0.6e-3);
}

namespace {

// A vibration that starts compatible across the interface: a field constant along z, the
// interface normal.
void start_compatible_vibration(CoupledBar& bar) {
  auto field = [](const Vec3& x) {
    return Vec3(0.1 * std::sin(600 * x.y()), 0.05 * std::cos(500 * x.x()),
                0.2 * std::sin(400 * x.x()) * std::cos(300 * x.y()));
  };
  for (Index i = 0; i < bar.fe.num_nodes(); ++i)
    if (bar.fs.node_active[i]) bar.fs.v.row(i) = field(bar.fe.mesh.nodes.row(i)).transpose();
  bar.de->set_velocity_field(select_all(bar.de->num_particles()), field);
  initialize_state(bar.fe, bar.fs);
  bar.start();
}

} // namespace

// Rows at the DE centres couple through all eight nodes of the FE element across: the
// constraint still holds every step and momentum and energy are kept.
TEST(CoupledStep, RowsAtTheDeCentresKeepTheConstraintMomentumAndEnergy) {
  CoupledBar bar({}, true, 0.6e-3, true);
  ASSERT_EQ(bar.coupling.interface().points.front().num_nodes, 8);
  start_compatible_vibration(bar);
  const Vec3 p0 = bar.momentum_total();
  double mismatch = 0, across = 0;
  for (int s = 0; s < 600; ++s) {
    bar.step();
    mismatch = std::max(mismatch, bar.coupling.max_velocity_mismatch(bar.fs, *bar.de, false));
    across = std::max(across, std::abs(bar.work.fe));
  }
  EXPECT_LT(mismatch, 1e-11);
  EXPECT_LT((bar.momentum_total() - p0).norm(), 1e-12 * (1.0 + p0.norm()));
  ASSERT_GT(across, 0.0);
  EXPECT_LT(std::abs(bar.work.total(*bar.de)), 1e-6 * across);
  const double energy = bar.fs.energy.kinetic + bar.fs.energy.strain +
                        bar.de->energies().kinetic() + bar.de->energies().elastic();
  const double residual = bar.fs.energy.balance_residual() + bar.de->energy_balance_residual();
  EXPECT_LT(std::abs(residual), 5e-3 * energy);
}

TEST(CoupledStep, ConstraintMomentumAndCouplingWork) {
  CoupledBar bar;
  // Incompatible initial velocities on purpose: the first coupled step makes them agree.
  for (Index i = 0; i < bar.fe.num_nodes(); ++i)
    if (bar.fs.node_active[i])
      bar.fs.v.row(i) = Vec3(0.1 * std::sin(300 * bar.fe.mesh.nodes(i, 2)), 0.05, -0.2).transpose();
  bar.de->set_velocity_field(select_all(bar.de->num_particles()), [](const Vec3& x) {
    return Vec3(-0.1, 0.2 * std::cos(400 * x.z()), 0.3);
  });
  initialize_state(bar.fe, bar.fs);
  bar.start();
  const Vec3 p0 = bar.momentum_total();
  double mismatch = 0;
  for (int s = 0; s < 300; ++s) {
    bar.step();
    mismatch = std::max(mismatch, bar.coupling.max_velocity_mismatch(bar.fs, *bar.de, false));
  }
  EXPECT_LT(mismatch, 1e-11);
  EXPECT_LT((bar.momentum_total() - p0).norm(), 1e-12 * (1.0 + p0.norm()));
}

// A vibration that starts compatible across the interface: the coupling forces of the two
// sides cancel in work, and the energy of the whole system is conserved.
TEST(CoupledStep, CouplingDoesNoNetWorkAndEnergyBalances) {
  CoupledBar bar;
  start_compatible_vibration(bar);
  double across = 0;
  for (int s = 0; s < 600; ++s) {
    bar.step();
    across = std::max(across, std::abs(bar.work.fe));
  }
  ASSERT_GT(across, 0.0);
  EXPECT_LT(std::abs(bar.work.total(*bar.de)), 1e-6 * across);
  const double energy = bar.fs.energy.kinetic + bar.fs.energy.strain +
                        bar.de->energies().kinetic() + bar.de->energies().elastic();
  const double residual = bar.fs.energy.balance_residual() + bar.de->energy_balance_residual();
  std::printf("coupling work %.3g J of %.3g J across; energy residual %.3g of %.3g J\n",
              bar.work.total(*bar.de), across, residual, energy);
  EXPECT_LT(std::abs(residual), 5e-3 * energy);
}

// Four elements stacked in z, the lower three DE: a DE of the second 1.05 below the
// coupling face z = 3 is within its 2 r of reach, but that face lies beyond the third
// element and does not touch its own: told which element holds it, it is not coupled. The
// DE of the third element couples to the same face either way.
TEST(CouplingInterface, DeCouplesOnlyToAFaceThatTouchesItsElement) {
  const VolumeMesh mesh = make_box(Vec3(0, 0, 0), Vec3(4, 4, 4), {1, 1, 4});
  const FaceAdjacency adjacency = build_face_adjacency(mesh);
  std::vector<Index> region;
  for (Index e = 0; e < mesh.num_elements(); ++e)
    if (element_centroid(mesh, e).z() < 3) region.push_back(e);
  ASSERT_EQ(region.size(), 3u);
  std::vector<std::uint8_t> active(static_cast<std::size_t>(mesh.num_elements()), 1);
  for (const Index e : region) active[static_cast<std::size_t>(e)] = 0;
  MatX3d x(2, 3);
  x << 2.0, 2.0, 1.95, 2.0, 2.0, 2.5;
  const Eigen::VectorXd r = Eigen::VectorXd::Constant(2, 0.6);
  const std::vector<std::uint8_t> flagged{1, 1};
  std::vector<Index> holder(2);
  for (Index p = 0; p < 2; ++p)
    for (const Index e : region)
      if (std::abs(element_centroid(mesh, e).z() - x(p, 2)) < 0.5 + 1e-12)
        holder[static_cast<std::size_t>(p)] = e;
  ASSERT_NE(holder[0], holder[1]);
  const CouplingInterface any =
      find_coupling_interface(mesh, adjacency, region, active, x, r, flagged, false);
  const CouplingInterface own =
      find_coupling_interface(mesh, adjacency, region, active, x, r, flagged, false, holder);
  ASSERT_EQ(any.points.size(), 2u);
  EXPECT_NEAR(any.points[0].point.z(), 3.0, 1e-12);
  ASSERT_EQ(own.points.size(), 1u);
  EXPECT_EQ(own.points[0].particle, 1);
  EXPECT_NEAR(own.points[0].point.z(), 3.0, 1e-12);
  EXPECT_EQ(own.unmatched_particles, 1);
  const std::vector<Index> wrong{0};
  EXPECT_THROW(
      find_coupling_interface(mesh, adjacency, region, active, x, r, flagged, false, wrong),
      InputError);
}

TEST(CouplingInterface, RegionWithoutCoupledDEIsAnError) {
  // Packing the wrong elements: the DEs fill the upper half while the interface is
  // expected on the lower half's faces.
  VolumeMesh mesh = make_box(Vec3(0, 0, 0), Vec3(kSide, kSide, kLength), {4, 4, 12});
  FemModel fe = make_fem_model(mesh, ElasticMaterial{kE, kNu, kRho});
  FemState fs = make_state(fe);
  std::vector<Index> lower, upper;
  for (Index e = 0; e < fe.num_elements(); ++e)
    (element_centroid(mesh, e).z() < kMid ? lower : upper).push_back(e);
  const FaceAdjacency adjacency = build_face_adjacency(mesh);
  CookConfig cook;
  cook.radii.mean = 0.6e-3;
  cook.radii.spread = 0.25;
  const PackedRegion wrong = pack_region(mesh, adjacency, upper, cook, kRho, "upper");
  deactivate_elements(fe, fs, lower);
  EXPECT_THROW(find_coupling_interface(mesh, adjacency, lower, fs.element_active,
                                       wrong.packing.position, wrong.packing.radius,
                                       wrong.packing.on_boundary),
               InputError);
}

// A DE with two points (the rows of another DE's face point read against it) is refused:
// its block of D would be singular, its rows differing by ω × (d₁ − d₂).
TEST(LagrangeCoupling, ADeWithTwoPointsIsRefused) {
  CoupledBar bar;
  CouplingInterface iface = bar.coupling.interface();
  ASSERT_GT(iface.points.size(), 4u);
  CouplingPoint extra = iface.points[3];
  extra.particle = iface.points[0].particle;
  iface.points.push_back(extra);
  EXPECT_THROW(LagrangeCoupling(iface, bar.fe, bar.fs, *bar.de, true), InputError);
}

// A coupled DE whose translation along x a condition holds: its x row is the condition's
// (inert, Λ_x = 0), the other rows still hold. Pulling the face to the DE through the FE
// nodes and the DE's rotation, the row fought the condition: on the Kalthoff symmetry
// plane a DE centred 2 % of its radius off its face got Λ = 1.4e7 N there.
TEST(CoupledStep, RowOfAComponentAConditionHoldsIsLeftToIt) {
  CoupledBar bar;
  CouplingInterface iface = bar.coupling.interface();
  ASSERT_GT(iface.points.size(), 4u);
  const Index held = iface.points[2].particle;
  bar.de->add_boundary_condition(
      KinematicBC("hold x", {held}).velocity(0, TimeFunction::constant(0.0)));
  const Index inert_before = bar.coupling.num_inert_rows();
  bar.coupling = LagrangeCoupling(iface, bar.fe, bar.fs, *bar.de, true);
  EXPECT_EQ(bar.coupling.num_inert_rows(), inert_before + 1);
  for (Index i = 0; i < bar.fe.num_nodes(); ++i)
    if (bar.fs.node_active[i])
      bar.fs.v.row(i) = Vec3(0.1 * std::sin(300 * bar.fe.mesh.nodes(i, 2)), 0.05, -0.2).transpose();
  initialize_state(bar.fe, bar.fs);
  bar.start();
  double lambda_x = 0, others = 0;
  for (int s = 0; s < 200; ++s) {
    bar.step();
    const MatX3d& vf = bar.fs.v;
    const ParticleState& ps = bar.de->particles();
    for (std::size_t k = 0; k < iface.points.size(); ++k) {
      const CouplingPoint& cp = iface.points[k];
      const Vec3 d = cp.point - ps.reference.row(cp.particle).transpose();
      Vec3 r = -ps.velocity.row(cp.particle).transpose() -
               ps.angular_velocity.row(cp.particle).transpose().cross(d);
      for (int a = 0; a < cp.num_nodes; ++a) r += cp.shape[a] * vf.row(cp.nodes[a]).transpose();
      if (cp.particle == held) {
        lambda_x = std::max(lambda_x, std::abs(bar.coupling.multipliers()(Index(k), 0)));
        r[0] = 0.0;
      }
      others = std::max(others, r.cwiseAbs().maxCoeff());
    }
  }
  EXPECT_EQ(lambda_x, 0.0);
  EXPECT_LT(others, 1e-11);
  EXPECT_EQ(bar.de->particles().velocity(held, 0), 0.0);
}
