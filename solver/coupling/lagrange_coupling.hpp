#pragma once
// Velocity coupling of the FE and DE parts by Lagrange multipliers (sec. 4, Casadei &
// Leconte 2011), edge to edge on the interface found by coupling_interface.hpp.
//
// Each coupled DE p, projected at X* on an FE face with nodes a and shape values N_a,
// gives three rows (one per Cartesian component) of the constraint (eq. 14–16, 24):
// the FE velocity at X* equals the velocity of the DE's material point at X*,
//   C v = Σ_a N_a v_a − (v_p + ω_p × d_p) = 0,   d_p = X* − x_p (reference).
// The paper's eq. 24 is the case d_p = 0 (`lever_arm = false`): the DE centre, which sits
// one radius inside the DE region, then has to move like the face point, so a rigid
// rotation ω does not pass the interface (error |ω| r in the interface DEs' velocities,
// measured in tests/solver/coupling). With the lever arm the constraint holds exactly for
// any translation and infinitesimal rotation, at the price of coupling the DE rotations
// too (the coupling force acts at X*, so it also gives the DE a torque d_p × f).
//
// With the lumped masses and inertias M the multipliers solve (eq. 20–23)
//   L Λ = W,   L = C M⁻¹ Cᵀ,
//   W = (b − C v_known)/h − C M⁻¹ f,   b = 0,
// where v_known are the half-step velocities v^{n+½} and h = (Δt^n + Δt^{n+1})/2 (eq. 23),
// or at the start v⁰ and h = Δt⁰/2; f are the forces and torques at t^{n+1} without the
// coupling (FE: f_ext − f_int; DE: beams, contacts, loads). The coupling forces
// f_c = Cᵀ Λ (eq. 17) make the next half-step velocities satisfy C v^{n+3/2} = 0 to the
// solver's round-off, so they do no net work over a step.
//
// A dof that follows a boundary condition has M⁻¹ = 0: it is moved by its condition and
// the coupling force on it becomes part of that condition's reaction. A row whose DE
// translation follows a condition is left to the condition and gets Λ = 0 (counted in
// num_inert_rows()).
// L (3P × 3P, SPD) is never factorised. With the DEs' lumped masses and inertias it splits
// into L = D + B W Bᵀ: D = C_DE M_DE⁻¹ C_DEᵀ is block diagonal (one 3×3 block per coupled
// DE: one point per DE, as the interface finds them), and B W Bᵀ = C_FE M_FE⁻¹ C_FEᵀ has the rank
// of the FE interface dofs, far fewer than the rows where the cost matters (tens of DEs per FE
// face; with a few DEs per face the two are of a size and both cost little). The
// Sherman–Morrison–Woodbury identity
//   L⁻¹ = D⁻¹ − D⁻¹ B S⁻¹ Bᵀ D⁻¹,   S = M_FE + Bᵀ D⁻¹ B,
// leaves the sparse Cholesky to S, one row per free FE interface dof, whose pattern is
// that of the interface faces (S is the FE interface mass with the DEs' masses condensed
// onto it). Building the coupling costs O(points) and a factorisation of S; L itself, whose
// rows couple every DE on the faces around a node and whose factor fills in, is assembled
// only on request (operator_matrix()). docs/remeshing.md, "Event cost by stage", has the
// measurements. Build one coupling per interface (after each remeshing event) and call
// apply() every step.
#include "solver/coupling/coupling_interface.hpp"
#include "solver/dem/dem_model.hpp"
#include "solver/fem/fem_model.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <array>
#include <memory>

namespace fdem {

class LagrangeCoupling {
public:
  LagrangeCoupling() = default; // no interface: apply() does nothing
  // Uses fs.mass and de.particles().mass as they are now. InputError if a point refers to a
  // node or particle that does not exist or an inactive FE node, or if a DE has two points.
  LagrangeCoupling(CouplingInterface interface, const FemModel& fe, const FemState& fs,
                   const DemModel& de, bool lever_arm = true);

  const CouplingInterface& interface() const { return interface_; }
  Index num_points() const { return static_cast<Index>(interface_.points.size()); }
  Index num_constraints() const { return 3 * num_points(); }
  Index num_inert_rows() const { return inert_rows_; }

  bool lever_arm() const { return lever_arm_; }
  // C over [FE dofs 3i+c (3 n_nodes) | DE translations 3 n_nodes + 3p+c | DE rotations
  // 3 n_nodes + 3 N + 3p+c], row 3k+c for point k.
  Eigen::SparseMatrix<double> constraint_matrix(Index fe_nodes, Index de_particles) const;
  // L = C M⁻¹ Cᵀ (3P × 3P) as apply() inverts it, inert rows as unit pivots; assembled on
  // each call (for checks: apply() never forms it).
  Eigen::SparseMatrix<double> operator_matrix(const FemModel& fe, const FemState& fs,
                                              const DemModel& de) const;
  // Λ = L⁻¹ w for a right-hand side of 3P rows (row 3k+c; inert rows must be 0).
  Eigen::VectorXd solve(const Eigen::VectorXd& w) const;
  // Free FE interface dofs, the order of the condensed system S.
  Index num_condensed_dofs() const { return num_condensed_; }

  // Computes Λ from the velocities in the states (FE: fs.v_half if `half_step`, else
  // fs.v; DE: its velocity) and the current forces, adds Cᵀ Λ to fs.f_ext and to the DEs
  // (DemModel::add_coupling_force). The caller then computes the FE accelerations.
  void apply(const FemModel& fe, FemState& fs, DemModel& de, double h, bool half_step);

  // max over the enforced (not inert) rows of |C v| with the same velocity choice as apply().
  double max_velocity_mismatch(const FemState& fs, const DemModel& de, bool half_step) const;

  // Λ of the last apply(), (P, 3): the force the FE face receives at each point
  // (the DE receives its opposite).
  const MatX3d& multipliers() const { return lambda_; }
  // Σ Cᵀ Λ over the FE nodes of the last apply(): the force the FE side gets, per node.
  // Nodes not on the interface are zero.
  const MatX3d& fe_force() const { return fe_force_; }
  // The FE nodes the coupling acts on, ascending.
  const std::vector<Index>& fe_nodes() const { return touched_nodes_; }
  // Checkpoints: puts back Λ and the FE forces of the last apply() (the next step's coupling
  // work reads them). InputError if the shapes differ from this interface's.
  void restore_last_forces(const MatX3d& lambda, const MatX3d& fe_force);

private:
  double fe_inv_mass(const FemModel& fe, const FemState& fs, Index node, int c) const;
  void invert_de_blocks(const DemModel& de);
  void factorise_condensed(const FemModel& fe, const FemState& fs);
  // D⁻¹ x, point by point, in place.
  void apply_de_inverse(Eigen::VectorXd& x) const;
  CouplingInterface interface_;
  bool lever_arm_ = true;
  std::vector<Vec3> arm_;        // d_k (zero without the lever arm)
  std::vector<Mat3> de_inverse_; // per point, its block of D inverted
  // Per point and node a, the condensed dof of component c (−1: constrained or inert).
  std::vector<std::array<Index, 24>> dof_;
  Index num_condensed_ = 0;
  std::shared_ptr<Eigen::SimplicialLLT<Eigen::SparseMatrix<double>>> condensed_;
  std::vector<std::uint8_t> inert_; // per row 3k+c
  Index inert_rows_ = 0;
  MatX3d lambda_;
  MatX3d fe_force_;
  std::vector<Index> touched_nodes_; // FE nodes with a coupling force, ascending
};

} // namespace fdem
