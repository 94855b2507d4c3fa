#pragma once
// The static stiffness of a bonded DE network at its reference (bonding) state, assembled
// from the beam kernel's reference tangent (shared/dem/beam_kernel.hpp, eq. 10): the same
// kernel the explicit dynamics integrates, so the calibrated block and the simulated one
// are the same structure.
//
// SPLIT BY THE MICRO PARAMETERS. With r_b = r_μ (r_i + r_j)/2 and G = E_μ/(2(1 + ν_μ)),
// a beam's three stiffnesses scale as
//   E S/l      = E_μ r_μ² · π r̄²/l,
//   2 E I/l    = E_μ r_μ⁴ · π r̄⁴/(2l),
//   G I_O/l    = E_μ r_μ⁴ · π r̄⁴/(4(1 + ν_μ) l),
// and at the relaxed state the 12×12 tangent is linear in them (no geometric terms: all
// forces vanish). So the global matrix is exactly
//   K(E_μ, r_μ) = E_μ r_μ² (A + r_μ² B),
// A from the axial terms and B from bending and torsion, both at E_μ = 1, r_μ = 1 and the
// given ν_μ. Assembling A and B once per packing makes every later (E_μ, r_μ) a vector
// operation, and shows directly why the macroscopic E is linear in E_μ and ν does not
// depend on it.
//
// DATA LAYOUT. 6 dofs per sphere, dof 6p + a: a = 0..2 displacement, 3..5 rotation increment
// (world frame), as shared/dem/beam_assembly.hpp. A and B are (6N × 6N), compressed column,
// with the same sparsity pattern (every beam inserts its full 12×12 pattern into both).

#include "shared/dem/beam_kernel.hpp"
#include "shared/geometry/types.hpp"

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <utility>

namespace fdem::calibration {

struct NetworkStiffness {
  NetworkStiffness() = default;
  NetworkStiffness(const NetworkStiffness&) = default;
  NetworkStiffness& operator=(const NetworkStiffness&) = default;
  // Eigen 3.4's SparseMatrix has no move constructor: move by swapping, not copying tens of
  // megabytes.
  NetworkStiffness(NetworkStiffness&& o) noexcept { swap(o); }
  NetworkStiffness& operator=(NetworkStiffness&& o) noexcept {
    swap(o);
    return *this;
  }
  void swap(NetworkStiffness& o) noexcept {
    axial.swap(o.axial);
    flexural.swap(o.flexural);
    std::swap(nu_mu, o.nu_mu);
  }

  Eigen::SparseMatrix<double> axial;    // A: axial terms at E_μ = 1, r_μ = 1
  Eigen::SparseMatrix<double> flexural; // B: bending and torsion at E_μ = 1, r_μ = 1, ν_μ
  double nu_mu = 0.0;

  Index num_dofs() const { return axial.rows(); }
  // E_μ r_μ² (A + r_μ² B).
  Eigen::SparseMatrix<double> matrix(double E_mu, double r_mu) const;
};

// One beam's contributions to A and B: the kernel's reference tangent with only the axial,
// respectively only the bending and torsion, stiffness at E_μ = 1, r_μ = 1.
struct UnitBeamTangents {
  Matrix12d axial, flexural;
};
UnitBeamTangents unit_beam_tangents(const Vec3& x_i, const Vec3& x_j, double radius_i,
                                    double radius_j, double nu_mu);

// Throws InputError for a bond index out of range, coincident centres, a non-positive
// radius or ν_μ outside (−1, 0.5), naming the bond.
NetworkStiffness assemble_network_stiffness(const MatX3d& position, const Eigen::VectorXd& radius,
                                            const MatX2i& pairs, double nu_mu);

// a·X + b·Y for two matrices of identical sparsity pattern (checked), without re-merging
// patterns.
Eigen::SparseMatrix<double> combine_same_pattern(double a, const Eigen::SparseMatrix<double>& x,
                                                 double b, const Eigen::SparseMatrix<double>& y);

} // namespace fdem::calibration
