// The static stiffness is the dynamics' stiffness: K(E_μ, r_μ) = E_μ r_μ² (A + r_μ² B)
// against the shared assembly and against the DEM solver's forces; and the macroscopic
// response's exact scalings (E linear in E_μ, ν independent of it, size independence).

#include "calibrate/network_stiffness.hpp"
#include "calibrate/tension_test.hpp"
#include "calibrate/verification.hpp"
#include "shared/dem/beam_assembly.hpp"
#include "shared/util/log.hpp"
#include "solver/dem/dem_model.hpp"
#include "tests/calibrate/lattices.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace fdem::calibration {
namespace {

const BeamMaterial material{4e12, 0.3, 0.35};

TEST(NetworkStiffness, SplitEqualsTheSharedAssemblyOfTheKernelTangent) {
  const test::Lattice l = test::jittered_lattice(3, 5, 1e-3, 0.15);
  const NetworkStiffness k =
      assemble_network_stiffness(l.position, l.radius, l.pairs, material.poisson);
  const Eigen::SparseMatrix<double> mine = k.matrix(material.young, material.radius_ratio);

  const std::vector<Quat> identity(static_cast<std::size_t>(l.position.rows()), Quat::Identity());
  std::vector<BeamStiffness> stiffness;
  std::vector<BeamEnds> ends;
  for (Index b = 0; b < l.pairs.rows(); ++b) {
    const Index i = l.pairs(b, 0), j = l.pairs(b, 1);
    const Vec3 xi = l.position.row(i), xj = l.position.row(j);
    stiffness.push_back(
        beam_stiffness(make_beam_section(material, l.radius[i], l.radius[j], (xj - xi).norm())));
    ends.push_back(bond_beam(xi, Quat::Identity(), xj, Quat::Identity()));
  }
  const Eigen::SparseMatrix<double> shared =
      assemble_beam_tangent(l.position, identity, l.pairs, stiffness, ends);
  EXPECT_LT((Eigen::MatrixXd(mine) - Eigen::MatrixXd(shared)).norm(),
            1e-12 * Eigen::MatrixXd(shared).norm());
}

// Small displacements and rotations a of every sphere: the DEM solver's forces and torques
// must be −K a up to second order in a. With |a| ~ 1e-7 of the sphere size the quadratic
// remainder is ~1e-7 of the linear part; a sign or factor error in either would be O(1).
TEST(NetworkStiffness, StaticStiffnessGivesTheDynamicForces) {
  const test::Lattice l = test::jittered_lattice(3, 4, 1e-3, 0.15);
  const Index n = l.position.rows();
  const NetworkStiffness k =
      assemble_network_stiffness(l.position, l.radius, l.pairs, material.poisson);
  const Eigen::SparseMatrix<double> K = k.matrix(material.young, material.radius_ratio);

  DemParameters p;
  p.density = 7800.0;
  p.beam = material;
  p.contact = false;
  DemModel model(l.position, l.radius, l.pairs, p);

  const double h = 1e-7 * 1e-3;
  Eigen::VectorXd a = Eigen::VectorXd::Random(6 * n);
  for (Index q = 0; q < n; ++q) {
    a.segment<3>(6 * q) *= h;
    a.segment<3>(6 * q + 3) *= h / l.radius[q];
  }
  MatX3d x = l.position;
  std::vector<Quat> q(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) {
    x.row(i) += a.segment<3>(6 * i).transpose();
    q[i] = quat_from_rotation_vector(a.segment<3>(6 * i + 3));
  }
  model.set_configuration(x, q);
  model.compute_forces();
  const Eigen::VectorXd expected = -(K * a);
  Eigen::VectorXd dynamic(6 * n);
  for (Index i = 0; i < n; ++i) {
    dynamic.segment<3>(6 * i) = model.particles().force.row(i).transpose();
    dynamic.segment<3>(6 * i + 3) = model.particles().torque.row(i).transpose();
  }
  // Forces and torques separately: they have different units.
  for (int part = 0; part < 2; ++part) {
    double err = 0.0, ref = 0.0;
    for (Index i = 0; i < n; ++i) {
      err += (dynamic.segment<3>(6 * i + 3 * part) - expected.segment<3>(6 * i + 3 * part))
                 .squaredNorm();
      ref += expected.segment<3>(6 * i + 3 * part).squaredNorm();
    }
    EXPECT_LT(std::sqrt(err), 1e-5 * std::sqrt(ref)) << (part ? "torques" : "forces");
  }
}

TensionTestOptions exact_options() {
  TensionTestOptions o;
  o.solver = LinearSolver::cholesky; // direct: the scalings hold to round-off
  return o;
}

TEST(TensionTest, YoungIsLinearInEmuAndPoissonDoesNotDependOnIt) {
  const test::Lattice l = test::jittered_lattice(4, 8, 1e-3, 0.15);
  TensionTest t(assemble_network_stiffness(l.position, l.radius, l.pairs, 0.3), l.position,
                l.radius, l.box, exact_options());
  const ElasticResponse a = t.measure(1e12, 0.4);
  const ElasticResponse b = t.measure(3.7e12, 0.4);
  EXPECT_NEAR(b.young / a.young, 3.7, 3.7e-12);
  EXPECT_NEAR(b.poisson, a.poisson, 1e-12);
  // ...while r_μ changes both.
  const ElasticResponse c = t.measure(1e12, 0.6);
  EXPECT_GT(std::abs(c.poisson - a.poisson), 1e-3);
  EXPECT_GT(c.young / a.young, 1.5);
}

// An entry serves any absolute size: the same network scaled by 10 (positions, radii, box)
// with the same E_μ and r_μ (relative beam radius) has the same E and ν.
TEST(TensionTest, ResponseIsScaleFree) {
  const test::Lattice l = test::jittered_lattice(4, 8, 1e-3, 0.15);
  test::Lattice big = l;
  big.position *= 10.0;
  big.radius *= 10.0;
  big.box.lo *= 10.0;
  big.box.hi *= 10.0;
  TensionTest small_test(assemble_network_stiffness(l.position, l.radius, l.pairs, 0.3), l.position,
                         l.radius, l.box, exact_options());
  TensionTest big_test(assemble_network_stiffness(big.position, big.radius, big.pairs, 0.3),
                       big.position, big.radius, big.box, exact_options());
  const ElasticResponse a = small_test.measure(5e12, 0.33);
  const ElasticResponse b = big_test.measure(5e12, 0.33);
  EXPECT_NEAR(b.young / a.young, 1.0, 1e-9);
  EXPECT_NEAR(b.poisson, a.poisson, 1e-9);
}

// The two solvers agree on a disordered network (CG at a tight tolerance).
TEST(TensionTest, ConjugateGradientAgreesWithCholesky) {
  const test::Lattice l = test::jittered_lattice(4, 8, 1e-3, 0.15);
  const NetworkStiffness k = assemble_network_stiffness(l.position, l.radius, l.pairs, 0.3);
  TensionTestOptions cg;
  cg.solver = LinearSolver::conjugate_gradient;
  cg.cg_tolerance = 1e-12;
  TensionTest direct(k, l.position, l.radius, l.box, exact_options());
  TensionTest iterative(k, l.position, l.radius, l.box, cg);
  const ElasticResponse a = direct.measure(5e12, 0.3), b = iterative.measure(5e12, 0.3);
  EXPECT_NEAR(b.young / a.young, 1.0, 1e-8);
  EXPECT_NEAR(b.poisson, a.poisson, 1e-8);
  EXPECT_LT(a.support_reaction, 1e-8);
}

} // namespace
} // namespace fdem::calibration

namespace fdem::calibration {
namespace {

// The macroscopic check of "one kernel": the explicit DEM solver's quasi-static tension
// (damped, held until settled) and the static solve give the same E and ν on the same block.
// Residual vibration (kinetic/elastic < 1e-5) bounds the dynamic error near √1e-5 ≈ 0.3 %.
TEST(DynamicTension, AgreesWithTheStaticTest) {
  log::Capture quiet(log::Level::error);
  const test::Lattice l = test::jittered_lattice(4, 10, 1e-3, 0.15);
  const BeamMaterial beam{5e12, 0.3, 0.35};
  TensionTest t(assemble_network_stiffness(l.position, l.radius, l.pairs, beam.poisson), l.position,
                l.radius, l.box, exact_options());
  const ElasticResponse s = t.measure(beam.young, beam.radius_ratio);
  Packing p;
  p.position = l.position;
  p.radius = l.radius;
  p.pairs = l.pairs;
  const DynamicTensionResult d =
      dynamic_tension_test(p, l.box, beam, 7800.0, 0.7, 1e-4, s.young, exact_options());
  EXPECT_TRUE(d.settled);
  EXPECT_NEAR(d.young / s.young, 1.0, 5e-3);
  EXPECT_NEAR(d.poisson, s.poisson, 3e-3);
}

} // namespace
} // namespace fdem::calibration
