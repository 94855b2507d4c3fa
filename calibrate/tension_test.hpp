#pragma once
// The static uniaxial tension test of a bonded DE block: the macroscopic E and ν
// of a beam network from one linear solve.
//
// LOADING. The block is the box `box`, loaded along `axis`. Spheres whose centres lie within
// `end_slab` mean radii of either end face get the axial displacement of the affine field
// u_a = ε (x_a − x_mid); all their other dofs, and every other sphere, are free. So the ends
// act as frictionless platens: the lateral faces and the end faces contract freely.
//
// RIGID MODES. The axial constraints already remove the axial translation and the two
// rotations about lateral axes. The remaining in-plane rigid modes (two lateral
// translations, rotation about the axis) are removed by a statically determinate support:
// both lateral displacements of one end-slab sphere p near the axis and one lateral
// displacement (along c) of a second end-slab sphere q far from p along b. Because the
// imposed axial loads are self-equilibrated in the lateral directions and about the axis,
// a statically determinate support carries exactly zero reaction: the solution is the
// unconstrained (pseudo-inverse) one plus a rigid motion, and rigid motions do not enter the
// strain (the symmetric part of the fitted gradient). The reaction left on the support is
// reported (support_reaction) and is zero to solver precision.
//
// NETWORK. Only the largest bonded cluster is loaded: a sphere without bonds (a rattler)
// or a cluster not connected to the rest has no stiffness against the block and would make
// K singular; dropped spheres are counted. Clusters are read from the sparsity pattern of
// the assembled stiffness, so they are exactly what the solve sees.
//
// MEASURE. E = σ/ε_a with σ = F/A (F the mean of the axial reactions of the two slabs, A the
// box cross-section) and ε from an affine least-squares fit u ≈ u₀ + G (x − x̄) of the
// displacements of the spheres in the central part of the block (|x_a − x_mid| ≤
// central_fraction · L/2, and at least lateral_margin mean radii from the lateral faces):
// ε = sym(G), ε_a = ε_aa, ν = −(ε_bb + ε_cc)/(2 ε_a). Away from the ends the field is the
// uniaxial-stress one up to the packing's disorder.
//
// K(E_μ, r_μ) = E_μ r_μ² (A + r_μ² B) (network_stiffness.hpp): the displacement field depends
// on r_μ only, so a test is built once per block and measure() solves once per r_μ.

#include "calibrate/network_stiffness.hpp"
#include "shared/geometry/types.hpp"

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace fdem::calibration {

// SOLVERS (measured on the default recipe): the direct one is exact but its fill grows fast
// (at 10⁴ spheres, 6×10⁴ dofs, one factorisation did not finish in 5 minutes); CG takes
// ~0.9 s cold there and is the default of the program. CG starts from the affine field and
// keeps a reduced basis of its earlier solutions: K(t) = A + t B is affine in t = r_μ², so
// the Galerkin solution in their span is often within the CG tolerance already (then no CG
// iteration is done; ElasticResponse::reduced_basis) and otherwise is CG's start.
enum class LinearSolver {
  cholesky,          // Eigen SimplicialLDLT, AMD ordering (pattern analysed once per block)
  conjugate_gradient // Eigen ConjugateGradient, Jacobi preconditioner, reduced-basis start
};
const char* to_string(LinearSolver s);
// "cholesky" or "cg"; InputError naming the allowed values.
LinearSolver linear_solver_from_string(const std::string& name);

struct TensionTestOptions {
  int axis = 2;                  // loading axis (0, 1, 2)
  double strain = 1e-4;          // imposed ε (the test is linear: results do not depend on it)
  double end_slab = 1.0;         // slab thickness, in mean radii
  double central_fraction = 0.5; // fitted part of the length
  double lateral_margin = 0.0;   // excluded from the fit near lateral faces, in mean radii
  LinearSolver solver = LinearSolver::cholesky; // exact; small blocks and tests
  double cg_tolerance = 1e-10; // relative residual |K u − f|/|f| of a CG (or reduced) solve

  void validate() const; // InputError naming the option
};

struct ElasticResponse {
  double young = 0.0;     // E = σ/ε_a (Pa)
  double poisson = 0.0;   // ν = −(ε_bb + ε_cc)/(2 ε_a)
  double poisson_b = 0.0; // −ε_bb/ε_a and −ε_cc/ε_a separately: isotropy check
  double poisson_c = 0.0;
  double stress = 0.0;        // σ = F/A
  double strain_axial = 0.0;  // ε_a of the central fit
  Mat3 strain = Mat3::Zero(); // sym(G)
  double fit_residual = 0.0;  // rms of u − (u₀ + G(x − x̄)) over the fitted spheres / (ε L)
  double support_reaction = 0.0; // |reactions on the rigid-mode support| / F
  double force_imbalance = 0.0;  // |F_top + F_bottom| / F
  int iterations = 0;            // CG iterations (0 for Cholesky)
  bool reduced_basis = false;    // CG: answered by the reduced basis, no CG iteration
  int basis_size = 0;            // CG: snapshots in the reduced basis after this solve
  double seconds = 0.0;          // factorisation/iteration and solve
};

class TensionTest {
public:
  // `radius` sets the slab and margin lengths (by its mean). The test keeps the blocks of the
  // stiffness it needs (the free-free part and the rows of the dofs whose reactions it reads),
  // not `stiffness` itself.
  TensionTest(const NetworkStiffness& stiffness, const MatX3d& position,
              const Eigen::VectorXd& radius, const Box3& box, const TensionTestOptions& options);
  ~TensionTest();
  TensionTest(TensionTest&&) noexcept;
  TensionTest& operator=(TensionTest&&) noexcept;

  // One linear solve at r_μ (and the exact E_μ scaling). RuntimeError if the solve fails
  // (a singular network).
  ElasticResponse measure(double E_mu, double r_mu);

  // Takes a beam out of the network (sequentially linear analysis of breakage): subtracts its
  // unit tangents (unit_beam_tangents) from the test's blocks of A and B. Its spheres must stay
  // connected to the loaded cluster through other beams for the next measure() to be regular; a
  // sphere left with no beam at all is held in place (it carries nothing).
  void remove_beam(Index i, Index j, const UnitBeamTangents& tangents);

  // Changes the CG tolerance for the next measure() (a coarse scan, a fine fit).
  void set_cg_tolerance(double tolerance);

  // The full displacement (N, 6): u then θ per sphere (zero for dropped spheres), of the last
  // measure().
  const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>& displacement() const;

  Index num_particles() const;
  Index num_dropped() const;        // spheres outside the largest bonded cluster
  Index num_slab_particles() const; // in both end slabs
  Index num_fitted() const;         // in the central fit
  Index num_free_dofs() const;
  const std::vector<Index>& fitted() const; // the spheres of the central fit

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// 1 for the spheres of the largest cluster connected by `pairs`, 0 for the others.
std::vector<std::uint8_t> largest_bonded_cluster(Index num_particles, const MatX2i& pairs);

// The spheres of the central fit: |x_a − x_mid| ≤ central_fraction · L/2 and at least
// lateral_margin mean radii inside the lateral faces (and `kept`, if not empty).
std::vector<Index> central_particles(const MatX3d& position, const Eigen::VectorXd& radius,
                                     const Box3& box, const TensionTestOptions& options,
                                     const std::vector<std::uint8_t>& kept = {});

// Least-squares affine fit u ≈ u₀ + G (x − x̄) over `which`: returns G (G(c, j) = ∂u_c/∂x_j).
// rms_residual, if given, receives the rms of the misfit.
Mat3 fit_displacement_gradient(const MatX3d& reference, const MatX3d& displacement,
                               const std::vector<Index>& which, double* rms_residual = nullptr);

} // namespace fdem::calibration
