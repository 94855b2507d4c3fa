// The static tension test against lattices whose macroscopic stiffness is known in closed
// form, and the split K = E_μ r_μ² (A + r_μ² B) against the shared assembly.

#include "calibrate/network_stiffness.hpp"
#include "calibrate/tension_test.hpp"
#include "shared/dem/beam_assembly.hpp"
#include "tests/calibrate/lattices.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace fdem::calibration {
namespace {

using std::numbers::pi;

// Beam stiffnesses of a bond of length l between spheres of radius R (E_μ, r_μ).
struct Bond {
  double axial, transverse; // E S/l and 12 E I/l³ (shear of a beam with both ends held)
};
Bond bond(double E_mu, double r_mu, double R, double l) {
  const double rb = r_mu * R;
  return {E_mu * pi * rb * rb / l, 12.0 * E_mu * (pi * std::pow(rb, 4) / 4.0) / std::pow(l, 3)};
}

class TensionTestSolvers : public ::testing::TestWithParam<LinearSolver> {};

// Simple cubic, bonds along the axes only: under tension along z only the z chains carry
// load, E = (E S/l)·l/s² = E_μ π r_μ²/4 for touching spheres (l = s = 2R), and ν = 0. The
// affine field is an exact equilibrium everywhere (faces and edges too), so the test must
// reproduce both to round-off.
TEST_P(TensionTestSolvers, SimpleCubicLatticeIsExact) {
  const double s = 2e-3, E_mu = 3e11, r_mu = 0.4;
  const test::Lattice l = test::cubic_lattice(5, 12, s, false);
  const NetworkStiffness k = assemble_network_stiffness(l.position, l.radius, l.pairs, 0.3);
  TensionTestOptions opt;
  opt.solver = GetParam();
  opt.cg_tolerance = 1e-13;
  TensionTest test(k, l.position, l.radius, l.box, opt);
  const ElasticResponse r = test.measure(E_mu, r_mu);
  EXPECT_NEAR(r.young / (E_mu * pi * r_mu * r_mu / 4.0), 1.0, 1e-9);
  EXPECT_NEAR(r.poisson, 0.0, 1e-9);
  EXPECT_NEAR(r.strain_axial, opt.strain, 1e-9 * opt.strain);
  EXPECT_LT(r.support_reaction, 1e-9);
  EXPECT_LT(r.force_imbalance, 1e-9);
  EXPECT_LT(r.fit_residual, 1e-9);
  EXPECT_EQ(test.num_dropped(), 0);
  EXPECT_EQ(test.num_slab_particles(), 2 * 25);
}

// Cubic bonds plus the xz and yz face diagonals: every site is a centre of symmetry, so in
// the bulk the affine field is an equilibrium with zero rotations, each bond taking its
// axial stiffness along n and the held-ends shear stiffness 12EI/l³ across it. With
// ε = diag(e_l, e_l, e_a) and lateral stress zero (k₁ the axis bonds, k₂ the diagonals):
//   ν = (k₂ₐ − k₂ₜ)/(k₁ₐ + k₂ₐ + k₂ₜ),
// and the lateral faces are traction free in that state (their missing bonds carry the
// zero lateral traction), so only the end faces perturb it, with self-equilibrated loads
// that decay exponentially away from the ends (Saint-Venant; measured for n = 4: relative
// error of ν 5e-3 at m = 10, 2e-3 at 15, 6e-6 at 25, 4e-8 at 40). The axial force through a
// section is the bonds crossing it: n² axis bonds and 4n(n−1) diagonals.
TEST(TensionTest, CubicLatticeWithDiagonalsMatchesTheBulkSolution) {
  const double s = 1e-3, E_mu = 1e11, r_mu = 0.5, R = 0.5 * s;
  const int n = 4, m = 40;
  const test::Lattice l = test::cubic_lattice(n, m, s, true);
  const NetworkStiffness k = assemble_network_stiffness(l.position, l.radius, l.pairs, 0.25);
  TensionTestOptions opt;
  opt.solver = LinearSolver::cholesky;
  opt.central_fraction = 0.4;
  TensionTest test(k, l.position, l.radius, l.box, opt);
  const ElasticResponse r = test.measure(E_mu, r_mu);

  const Bond k1 = bond(E_mu, r_mu, R, s), k2 = bond(E_mu, r_mu, R, s * std::sqrt(2.0));
  const double nu = (k2.axial - k2.transverse) / (k1.axial + k2.axial + k2.transverse);
  const double e_a = 1.0, e_l = -nu * e_a;
  const double f_axis = k1.axial * s * e_a;
  const double f_diag = s * ((k2.axial - k2.transverse) * 0.5 * (e_l + e_a) + k2.transverse * e_a);
  const double young = (n * n * f_axis + 4.0 * n * (n - 1) * f_diag) / (n * n * s * s);
  EXPECT_NEAR(r.poisson, nu, 1e-6 * nu);
  EXPECT_NEAR(r.poisson_b, r.poisson_c, 1e-9);
  EXPECT_NEAR(r.young, young, 1e-6 * young);
  EXPECT_LT(r.support_reaction, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(, TensionTestSolvers,
                         ::testing::Values(LinearSolver::cholesky,
                                           LinearSolver::conjugate_gradient),
                         [](const auto& p) { return std::string(to_string(p.param)); });

} // namespace
} // namespace fdem::calibration
