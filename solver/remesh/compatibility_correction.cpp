#include "solver/remesh/compatibility_correction.hpp"

#include "shared/dem/beam_assembly.hpp"
#include "shared/util/error.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <algorithm>

namespace fdem {

namespace {

std::size_t sz(Index i) {
  return static_cast<std::size_t>(i);
}

// How the dofs enter the solve, and the prescribed changes ΔU_p, ΔV_p.
struct DofSplit {
  std::vector<int> cls;                 // per dof: 0 solved (r), 1 prescribed (p), 2 fixed
  Eigen::VectorXd du_p, dv_p;           // prescribed change per dof
  std::vector<std::uint8_t> prescribed; // per coupled DE: its target is prescribed
  std::vector<Index> arm_of;            // per DE: its row in pin_arm when pinned, else −1
  std::vector<Index> r_index;           // per dof: its unknown, −1 unless solved
  Index nr = 0;
};

// Only beams with a movable end enter (the rest of the network is neither solved for nor
// loaded by the change; docs/remeshing.md).
Eigen::SparseMatrix<double> tangent_of_movable(const CompatibilityInput& in) {
  std::vector<std::uint8_t> left_out(in.beams->broken);
  left_out.resize(static_cast<std::size_t>(in.beams->size()), 0);
  for (Index b = 0; b < in.beams->size(); ++b)
    if (!in.movable[sz(in.beams->pairs(b, 0))] && !in.movable[sz(in.beams->pairs(b, 1))])
      left_out[sz(b)] = 1;
  return assemble_beam_tangent(*in.reference, *in.orientation0, in.beams->pairs,
                               in.beams->stiffness, in.beams->ends, left_out);
}

// Dof classes: r (solved), p (prescribed change: the coupled DEs), and fixed (the DEs
// outside `movable`, unchanged): only r and p enter.
DofSplit split_dofs(const CompatibilityInput& in, const MatX3d& displacement,
                    const MatX3d& velocity, CompatibilityResult& out) {
  const Index n = in.reference->rows();
  DofSplit s;
  s.cls.assign(sz(6 * n), 2);
  FDEM_ASSERT(in.held.empty() || static_cast<Index>(in.held.size()) == 6 * n);
  for (Index p = 0; p < n; ++p)
    if (in.movable[sz(p)])
      for (int a = 0; a < 6; ++a)
        if (in.held.empty() || !in.held[sz(6 * p + a)]) s.cls[sz(6 * p + a)] = 0;
  s.du_p = Eigen::VectorXd::Zero(6 * n);
  s.dv_p = Eigen::VectorXd::Zero(6 * n);
  FDEM_ASSERT(in.target_reach.empty() || in.target_reach.size() == in.coupled.size());
  s.prescribed.assign(in.coupled.size(), 1);
  for (std::size_t k2 = 0; k2 < in.coupled.size(); ++k2) {
    const Index p = in.coupled[k2];
    const Index row = static_cast<Index>(k2);
    if (!in.target_reach.empty() &&
        (displacement.row(p) - in.target_displacement.row(row)).norm() > in.target_reach[k2]) {
      s.prescribed[k2] = 0;
      ++out.left_free;
      continue;
    }
    for (int a = 0; a < 3; ++a) {
      s.cls[sz(6 * p + a)] = 1;
      s.du_p[6 * p + a] = in.target_displacement(row, a) - displacement(p, a);
      s.dv_p[6 * p + a] = in.target_velocity(row, a) - velocity(p, a);
    }
    const bool pinned = in.pin_arm.rows() > 0 && (in.pinned.empty() || in.pinned[k2]);
    if (in.hold_coupled_rotations || (in.pin_arm.rows() > 0 && !pinned))
      for (int a = 3; a < 6; ++a) s.cls[sz(6 * p + a)] = 1;
    out.max_coupled_change = std::max(
        out.max_coupled_change, (displacement.row(p) - in.target_displacement.row(row)).norm());
  }
  const bool pin = in.pin_arm.rows() > 0;
  FDEM_ASSERT(!pin || (!in.hold_coupled_rotations &&
                       in.pin_arm.rows() == static_cast<Index>(in.coupled.size()) &&
                       (in.pinned.empty() || in.pinned.size() == in.coupled.size())));
  s.arm_of.assign(sz(n), -1);
  if (pin)
    for (std::size_t k2 = 0; k2 < in.coupled.size(); ++k2)
      if (s.prescribed[k2] && (in.pinned.empty() || in.pinned[k2]))
        s.arm_of[sz(in.coupled[k2])] = static_cast<Index>(k2);
  s.r_index.assign(sz(6 * n), -1);
  for (Index d = 0; d < 6 * n; ++d)
    if (s.cls[sz(d)] == 0) s.r_index[sz(d)] = s.nr++;
  return s;
}

// T maps the solved unknowns to dof changes: Δ = T q + ΔU_p. Coupled DEs pinned at their
// points: the rotation is solved for and the translation follows it, ΔU = ΔU_c + d × Δθ
// (and ΔV = ΔV_c + d × Δω), so the point stays on its target.
Eigen::SparseMatrix<double> unknowns_to_dofs(const CompatibilityInput& in, const DofSplit& s) {
  const Index n = in.reference->rows();
  std::vector<Eigen::Triplet<double>> tt;
  for (Index d = 0; d < 6 * n; ++d) {
    if (s.r_index[sz(d)] >= 0) tt.emplace_back(d, s.r_index[sz(d)], 1.0);
    const Index p = d / 6;
    const int a = static_cast<int>(d % 6);
    if (s.cls[sz(d)] != 1 || a >= 3 || s.arm_of[sz(p)] < 0) continue;
    const Vec3 arm = in.pin_arm.row(s.arm_of[sz(p)]).transpose();
    for (int b = 0; b < 3; ++b) {
      // (d × Δθ)_a = Σ_b ε_{a c b} d_c Δθ_b
      const Vec3 e = Vec3::Unit(b);
      const double coef = arm.cross(e)[a];
      const Index q = s.r_index[sz(6 * p + 3 + b)];
      if (coef != 0.0 && q >= 0) tt.emplace_back(d, q, coef);
    }
  }
  Eigen::SparseMatrix<double> tmap(6 * n, s.nr);
  tmap.setFromTriplets(tt.begin(), tt.end());
  return tmap;
}

// The displacement side's forces: −K ΔU_p, and with the relaxation the forces the DEs are
// under (given, or the linear −K U^t).
Eigen::VectorXd displacement_forces(const CompatibilityInput& in,
                                    const Eigen::SparseMatrix<double>& k, const DofSplit& s,
                                    const MatX3d& displacement, const MatX3d& rotation) {
  const Index n = in.reference->rows();
  Eigen::VectorXd force_u = -(k * s.du_p);
  if (in.relax && in.residual_force.size() == 6 * n) {
    force_u += in.residual_force;
  } else if (in.relax) {
    Eigen::VectorXd u_t(6 * n);
    for (Index p = 0; p < n; ++p)
      for (int a = 0; a < 3; ++a) {
        u_t[6 * p + a] = displacement(p, a);
        u_t[6 * p + 3 + a] = rotation(p, a);
      }
    force_u -= k * u_t;
  }
  return force_u;
}

// Tᵀ K T with the shift that pins what nothing prescribed holds (see the header); a dof
// without any stiffness (a sphere without beams) gets the mean diagonal of its kind.
// `diag`: the diagonal before the shift.
Eigen::SparseMatrix<double> shifted_operator(const Eigen::SparseMatrix<double>& kq,
                                             const DofSplit& s, Eigen::VectorXd& diag) {
  std::vector<Eigen::Triplet<double>> t;
  diag = Eigen::VectorXd::Zero(s.nr);
  for (Index col = 0; col < kq.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(kq, col); it; ++it) {
      t.emplace_back(it.row(), it.col(), it.value());
      if (it.row() == it.col()) diag[it.row()] += it.value();
    }
  const Index n6 = static_cast<Index>(s.r_index.size());
  double mean_t = 0, mean_r = 0;
  Index count_t = 0, count_r = 0;
  for (Index d = 0; d < n6; ++d) {
    const Index ri = s.r_index[sz(d)];
    if (ri < 0 || !(diag[ri] > 0)) continue;
    (d % 6 < 3 ? mean_t : mean_r) += diag[ri];
    ++(d % 6 < 3 ? count_t : count_r);
  }
  mean_t = count_t ? mean_t / static_cast<double>(count_t) : 1.0;
  mean_r = count_r ? mean_r / static_cast<double>(count_r) : 1.0;
  for (Index d = 0; d < n6; ++d) {
    const Index ri = s.r_index[sz(d)];
    if (ri < 0) continue;
    const double base = diag[ri] > 0 ? diag[ri] : (d % 6 < 3 ? mean_t : mean_r);
    t.emplace_back(ri, ri, 1e-10 * base);
  }
  Eigen::SparseMatrix<double> krr(s.nr, s.nr);
  krr.setFromTriplets(t.begin(), t.end());
  return krr;
}

// The size of change to expect: the prescribed changes, with the relaxation also what the
// DEs' own unbalanced forces ask, |f| / k per dof (a Jacobi estimate: against the
// prescribed changes alone, a part whose coupled DEs already sat on their targets had its
// relaxation refused), and a floor that keeps a correction of round-off size from counting.
double expected_change(const CompatibilityInput& in, const DofSplit& s,
                       const Eigen::VectorXd& rhs_u, const Eigen::VectorXd& diag, double extent) {
  double relax_scale = 0.0;
  if (in.relax)
    for (Index d = 0; d < static_cast<Index>(s.r_index.size()); ++d) {
      const Index q = s.r_index[sz(d)];
      if (q >= 0 && d % 6 < 3 && diag[q] > 0.0)
        relax_scale = std::max(relax_scale, std::abs(rhs_u[q]) / diag[q]);
    }
  return std::max({s.du_p.cwiseAbs().maxCoeff(), relax_scale, 1e-12 * extent});
}

// A runaway solution (an ill-posed system despite the shift) is refused: translations
// against the expected change, rotations against it over the mean beam length (a rotation
// of 1e-3 rad is no runaway, whatever the metres say). Empty when the solution is fine.
std::string runaway(const CompatibilityInput& in, const DofSplit& s, const Eigen::VectorXd& dur,
                    double scale, double extent, double& max_t) {
  double length = 0.0;
  for (const BeamSection& sec : in.beams->section) length += sec.length;
  length =
      in.beams->section.empty() ? extent : length / static_cast<double>(in.beams->section.size());
  double max_r = 0.0;
  max_t = 0.0;
  for (Index d = 0; d < static_cast<Index>(s.r_index.size()); ++d) {
    const Index ri = s.r_index[sz(d)];
    if (ri < 0) continue;
    double& largest = d % 6 < 3 ? max_t : max_r;
    largest = std::max(largest, std::abs(dur[ri]));
  }
  if (max_t > 1e3 * scale || max_r * length > 1e3 * scale)
    return "the correction ran away (translations up to " + std::to_string(max_t) +
           " m, rotations up to " + std::to_string(max_r) +
           " rad, against expected changes up to " + std::to_string(scale) + " m)";
  return {};
}

// Δ = T q onto the solved dofs and the translations of pinned DEs.
void add_solved_changes(const DofSplit& s, const Eigen::VectorXd& du, const Eigen::VectorXd& dv,
                        MatX3d& displacement, MatX3d& rotation, MatX3d& velocity,
                        MatX3d& angular_velocity) {
  for (Index d = 0; d < static_cast<Index>(s.cls.size()); ++d) {
    if (s.cls[sz(d)] != 0 && !(s.cls[sz(d)] == 1 && s.arm_of[sz(d / 6)] >= 0 && d % 6 < 3))
      continue;
    const Index p = d / 6;
    const int a = static_cast<int>(d % 6);
    if (a < 3) {
      displacement(p, a) += du[d];
      velocity(p, a) += dv[d];
    } else {
      rotation(p, a - 3) += du[d];
      angular_velocity(p, a - 3) += dv[d];
    }
  }
}

// The prescribed part last: the targets themselves, plus d × Δθ when pinned (added by
// add_solved_changes onto the transferred values, which the targets replace here).
void set_prescribed(const CompatibilityInput& in, const DofSplit& s, MatX3d& displacement,
                    MatX3d& velocity) {
  for (std::size_t k2 = 0; k2 < in.coupled.size(); ++k2) {
    if (!s.prescribed[k2]) continue;
    const Index p = in.coupled[k2];
    if (s.arm_of[sz(p)] < 0) {
      displacement.row(p) = in.target_displacement.row(static_cast<Index>(k2));
      velocity.row(p) = in.target_velocity.row(static_cast<Index>(k2));
      continue;
    }
    for (int a = 0; a < 3; ++a) {
      displacement(p, a) += s.du_p[6 * p + a];
      velocity(p, a) += s.dv_p[6 * p + a];
    }
  }
}

// K_rr q = f for both right-hand sides. Conjugate gradients with the diagonal as
// preconditioner first: scaled by its diagonal the tangent of a correction is well
// conditioned (a condition number of ~10² on the Kalthoff events), and its cost grows with
// the part, where a Cholesky factor of a 3D network fills in as the square of it. A system
// the iteration does not bring to the tolerance (a near-mechanism held only by the shift)
// is factorised instead. Empty when solved, else why not.
std::string solve_relaxation(const Eigen::SparseMatrix<double>& krr, const Eigen::VectorXd& rhs_u,
                             const Eigen::VectorXd& rhs_v, Eigen::VectorXd& dur,
                             Eigen::VectorXd& dvr) {
  constexpr double kTolerance = 1e-9; // |K q − f| / |f|
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
  cg.setTolerance(kTolerance);
  cg.setMaxIterations(std::max<Index>(500, krr.rows() / 10));
  cg.compute(krr);
  bool converged = cg.info() == Eigen::Success;
  if (converged) {
    dur = cg.solve(rhs_u);
    converged = cg.info() == Eigen::Success;
  }
  if (converged) {
    dvr = cg.solve(rhs_v);
    converged = cg.info() == Eigen::Success;
  }
  if (converged && dur.allFinite() && dvr.allFinite()) return {};
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(krr);
  if (ldlt.info() != Eigen::Success) return "the factorisation of K_rr failed";
  dur = ldlt.solve(rhs_u);
  dvr = ldlt.solve(rhs_v);
  if (ldlt.info() != Eigen::Success || !dur.allFinite() || !dvr.allFinite())
    return "the solve gave non-finite values";
  return {};
}

} // namespace

CompatibilityResult correct_compatibility(const CompatibilityInput& in, MatX3d& displacement,
                                          MatX3d& rotation, MatX3d& velocity,
                                          MatX3d& angular_velocity) {
  CompatibilityResult out;
  if (in.coupled.empty()) return out;
  FDEM_ASSERT(in.target_displacement.rows() == static_cast<Index>(in.coupled.size()));
  const Eigen::SparseMatrix<double> k = tangent_of_movable(in);
  const DofSplit s = split_dofs(in, displacement, velocity, out);
  const Eigen::SparseMatrix<double> tmap = unknowns_to_dofs(in, s);
  const Eigen::VectorXd force_u = displacement_forces(in, k, s, displacement, rotation),
                        force_v = -(k * s.dv_p);
  const Eigen::VectorXd rhs_u = tmap.transpose() * force_u, rhs_v = tmap.transpose() * force_v;
  const Eigen::SparseMatrix<double> kq = tmap.transpose() * k * tmap;
  Eigen::VectorXd diag;
  const Eigen::SparseMatrix<double> krr = shifted_operator(kq, s, diag);
  const double extent =
      (in.reference->colwise().maxCoeff() - in.reference->colwise().minCoeff()).norm();
  const double scale = expected_change(in, s, rhs_u, diag, extent);
  if (s.nr > 0) {
    Eigen::VectorXd dur, dvr;
    out.failure = solve_relaxation(krr, rhs_u, rhs_v, dur, dvr);
    if (!out.failure.empty()) return out;
    double max_t = 0.0;
    out.failure = runaway(in, s, dur, scale, extent, max_t);
    if (!out.failure.empty()) return out;
    out.max_change = max_t;
    add_solved_changes(s, tmap * dur, tmap * dvr, displacement, rotation, velocity,
                       angular_velocity);
  }
  out.solved = true;
  set_prescribed(in, s, displacement, velocity);
  return out;
}

} // namespace fdem
