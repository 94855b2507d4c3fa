#include "solver/remesh/compatibility_correction.hpp"

#include "shared/dem/beam_assembly.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>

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

// T maps the solved unknowns to dof changes, Δ = T q + ΔU_p, row by row: the unknowns a
// dof moves with. Coupled DEs pinned at their points: the rotation is solved for and the
// translation follows it, ΔU = ΔU_c + d × Δθ (and ΔV = ΔV_c + d × Δω), so the point stays on
// its target.
struct DofTerms {
  std::array<std::pair<Index, double>, 3> term;
  int count = 0;
};

DofTerms dof_terms(const CompatibilityInput& in, const DofSplit& s, Index d) {
  DofTerms t;
  if (s.r_index[sz(d)] >= 0) {
    t.term[0] = {s.r_index[sz(d)], 1.0};
    t.count = 1;
    return t;
  }
  const Index p = d / 6;
  const int a = static_cast<int>(d % 6);
  if (s.cls[sz(d)] != 1 || a >= 3 || s.arm_of[sz(p)] < 0) return t;
  const Vec3 arm = in.pin_arm.row(s.arm_of[sz(p)]).transpose();
  for (int b = 0; b < 3; ++b) {
    // (d × Δθ)_a = Σ_b ε_{a c b} d_c Δθ_b
    const double coef = arm.cross(Vec3::Unit(b))[a];
    const Index q = s.r_index[sz(6 * p + 3 + b)];
    if (coef != 0.0 && q >= 0) t.term[static_cast<std::size_t>(t.count++)] = {q, coef};
  }
  return t;
}

// Tᵀ K T and the right-hand sides Tᵀ f, beam by beam over the beams with a movable end (the
// rest of the network is neither solved for nor loaded by the change; docs/remeshing.md):
// f = −K ΔU_p (−K ΔV_p for the velocities), with the relaxation also the forces the DEs are
// under (given, or the linear −K U^t). K is the beam network's tangent at the reference
// configuration (beam_tangent_at); neither K nor T is formed.
struct ReducedSystem {
  Eigen::SparseMatrix<double> kq;
  Eigen::VectorXd rhs_u, rhs_v;
};

ReducedSystem reduced_system(const CompatibilityInput& in, const DofSplit& s,
                             const MatX3d& displacement, const MatX3d& rotation) {
  const Index n = in.reference->rows();
  const BeamSet& beams = *in.beams;
  const bool given = in.relax && in.residual_force.size() == 6 * n;
  const bool linear = in.relax && !given;
  ReducedSystem out;
  out.rhs_u = Eigen::VectorXd::Zero(s.nr);
  out.rhs_v = Eigen::VectorXd::Zero(s.nr);
  std::vector<Eigen::Triplet<double>> t;
  std::array<DofTerms, 12> terms;
  for (Index b = 0; b < beams.size(); ++b) {
    const Index i = beams.pairs(b, 0), j = beams.pairs(b, 1);
    if ((b < static_cast<Index>(beams.broken.size()) && beams.broken[sz(b)]) ||
        !(in.movable[sz(i)] || in.movable[sz(j)]))
      continue;
    const Matrix12d k = beam_tangent_at(
        beams.stiffness[sz(b)], beams.ends[sz(b)], in.reference->row(i).transpose(),
        (*in.orientation0)[sz(i)], in.reference->row(j).transpose(), (*in.orientation0)[sz(j)]);
    Eigen::Matrix<double, 12, 1> du, dv;
    for (int a = 0; a < 12; ++a) {
      const Index d = 6 * (a < 6 ? i : j) + a % 6;
      terms[sz(a)] = dof_terms(in, s, d);
      du[a] = s.du_p[d];
      dv[a] = s.dv_p[d];
      if (linear) {
        const Index p = d / 6;
        du[a] += a % 6 < 3 ? displacement(p, a % 6) : rotation(p, a % 6 - 3);
      }
    }
    const Eigen::Matrix<double, 12, 1> fu = -(k * du), fv = -(k * dv);
    for (int a = 0; a < 12; ++a)
      for (int x = 0; x < terms[sz(a)].count; ++x) {
        const auto [qa, ca] = terms[sz(a)].term[sz(x)];
        out.rhs_u[qa] += ca * fu[a];
        out.rhs_v[qa] += ca * fv[a];
        for (int c = 0; c < 12; ++c)
          for (int y = 0; y < terms[sz(c)].count; ++y) {
            const auto [qc, cc] = terms[sz(c)].term[sz(y)];
            const double v = ca * k(a, c) * cc;
            if (v != 0.0) t.emplace_back(qa, qc, v);
          }
      }
  }
  if (given)
    for (Index d = 0; d < 6 * n; ++d) {
      if (!in.movable[sz(d / 6)]) continue;
      const DofTerms dt = dof_terms(in, s, d);
      for (int x = 0; x < dt.count; ++x)
        out.rhs_u[dt.term[sz(x)].first] += dt.term[sz(x)].second * in.residual_force[d];
    }
  out.kq.resize(s.nr, s.nr);
  out.kq.setFromTriplets(t.begin(), t.end());
  return out;
}

// Δ = T q over every dof.
Eigen::VectorXd unknowns_to_dofs(const CompatibilityInput& in, const DofSplit& s,
                                 const Eigen::VectorXd& q) {
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(static_cast<Index>(s.cls.size()));
  for (Index d = 0; d < delta.size(); ++d) {
    if (!in.movable[sz(d / 6)]) continue;
    const DofTerms dt = dof_terms(in, s, d);
    for (int x = 0; x < dt.count; ++x) delta[d] += dt.term[sz(x)].second * q[dt.term[sz(x)].first];
  }
  return delta;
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

// The inverse of the diagonal blocks of K_rr, one block per DE (its solved unknowns are
// consecutive): a DE's translations and rotations couple through its beams' u–θ terms,
// which a diagonal preconditioner does not see.
class DeBlockPreconditioner {
public:
  // Block k holds the unknowns [starts[k], starts[k + 1]). False if a block is not
  // positive definite.
  bool factorize(const Eigen::SparseMatrix<double>& m, std::vector<Index> starts) {
    starts_ = std::move(starts);
    const std::size_t nb = starts_.empty() ? 0 : starts_.size() - 1;
    inverse_.assign(nb, Eigen::Matrix<double, 6, 6>::Zero());
    for (std::size_t k = 0; k < nb; ++k) {
      const Index first = starts_[k], size = starts_[k + 1] - first;
      Eigen::Matrix<double, 6, 6> block = Eigen::Matrix<double, 6, 6>::Identity();
      for (Index c = 0; c < size; ++c)
        for (Eigen::SparseMatrix<double>::InnerIterator it(m, first + c); it; ++it)
          if (it.row() >= first && it.row() < first + size) block(it.row() - first, c) = it.value();
      const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(block);
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
      inverse_[k] = ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
    }
    return true;
  }
  void apply(const Eigen::Ref<const Eigen::VectorXd>& b, Eigen::Ref<Eigen::VectorXd> x) const {
    for (std::size_t k = 0; k + 1 < starts_.size(); ++k) {
      const Index first = starts_[k], size = starts_[k + 1] - first;
      x.segment(first, size) = inverse_[k].topLeftCorner(size, size) * b.segment(first, size);
    }
  }

private:
  std::vector<Index> starts_;
  std::vector<Eigen::Matrix<double, 6, 6>> inverse_;
};

// The DE blocks of the solved unknowns, as DeBlockPreconditioner takes them.
std::vector<Index> de_blocks(const DofSplit& s) {
  std::vector<Index> starts;
  Index last_de = -1;
  for (Index d = 0; d < static_cast<Index>(s.r_index.size()); ++d) {
    if (s.r_index[sz(d)] < 0 || d / 6 == last_de) continue;
    last_de = d / 6;
    starts.push_back(s.r_index[sz(d)]);
  }
  starts.push_back(s.nr);
  return starts;
}

// Preconditioned conjugate gradients on the two right-hand sides (displacements and
// velocities) at once: two independent iterations that share each product with K, one
// pass over the matrix for both. True when both reach |K x − b| ≤ tolerance |b|.
bool two_column_pcg(const Eigen::SparseMatrix<double>& k, const DeBlockPreconditioner& m,
                    const Eigen::MatrixX2d& b, Eigen::MatrixX2d& x, double tolerance,
                    Index max_iterations) {
  const Index n = k.rows();
  x = Eigen::MatrixX2d::Zero(n, 2);
  Eigen::MatrixX2d r = b, z(n, 2), p(n, 2), q(n, 2);
  std::array<double, 2> rz{}, limit{};
  std::array<bool, 2> active{};
  for (int c = 0; c < 2; ++c) {
    limit[static_cast<std::size_t>(c)] = tolerance * b.col(c).norm();
    active[static_cast<std::size_t>(c)] = r.col(c).norm() > limit[static_cast<std::size_t>(c)];
    m.apply(r.col(c), z.col(c));
    rz[static_cast<std::size_t>(c)] = r.col(c).dot(z.col(c));
  }
  p = z;
  // Row-major so the product splits over threads by rows, each row summed in its own fixed
  // order: the same bits for any thread count. A typical event's system (a few thousand
  // rows, ~80 entries each) is worth splitting.
  const Eigen::SparseMatrix<double, Eigen::RowMajor> rows = k;
  for (Index it = 0; it < max_iterations && (active[0] || active[1]); ++it) {
#pragma omp parallel for schedule(static) if (n >= 1024)
    for (Index row = 0; row < n; ++row) {
      double q0 = 0.0, q1 = 0.0;
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator e(rows, row); e; ++e) {
        q0 += e.value() * p(e.col(), 0);
        q1 += e.value() * p(e.col(), 1);
      }
      q(row, 0) = q0;
      q(row, 1) = q1;
    }
    for (int c = 0; c < 2; ++c) {
      const std::size_t cc = static_cast<std::size_t>(c);
      if (!active[cc]) continue;
      const double alpha = rz[cc] / p.col(c).dot(q.col(c));
      x.col(c) += alpha * p.col(c);
      r.col(c) -= alpha * q.col(c);
      if (r.col(c).norm() <= limit[cc]) {
        active[cc] = false;
        p.col(c).setZero(); // no more work in the shared product
        continue;
      }
      m.apply(r.col(c), z.col(c));
      const double rz_next = r.col(c).dot(z.col(c));
      p.col(c) = z.col(c) + (rz_next / rz[cc]) * p.col(c);
      rz[cc] = rz_next;
    }
  }
  return !active[0] && !active[1];
}

// K_rr q = f for both right-hand sides. Conjugate gradients with the DEs' diagonal blocks
// as preconditioner first: so scaled the tangent of a correction is well conditioned
// (docs/remeshing.md, "Event cost by stage"), and its cost grows with the part, where a
// Cholesky factor of a 3D network fills in as the square of it. A system the iteration does
// not bring to the tolerance (a near-mechanism held only by the shift) is factorised
// instead. Empty when solved, else why not.
std::string solve_relaxation(const Eigen::SparseMatrix<double>& krr, std::vector<Index> blocks,
                             const Eigen::VectorXd& rhs_u, const Eigen::VectorXd& rhs_v,
                             Eigen::VectorXd& dur, Eigen::VectorXd& dvr) {
  constexpr double kTolerance = 1e-9; // |K q − f| / |f|
  DeBlockPreconditioner precondition;
  Eigen::MatrixX2d rhs(krr.rows(), 2), x;
  rhs << rhs_u, rhs_v;
  if (precondition.factorize(krr, std::move(blocks)) &&
      two_column_pcg(krr, precondition, rhs, x, kTolerance,
                     std::max<Index>(500, krr.rows() / 10)) &&
      x.allFinite()) {
    dur = x.col(0);
    dvr = x.col(1);
    return {};
  }
  log::info("compatibility correction: conjugate gradients did not reach ", kTolerance, " on ",
            krr.rows(), " unknowns; factorising instead");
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
  const DofSplit s = split_dofs(in, displacement, velocity, out);
  const ReducedSystem sys = reduced_system(in, s, displacement, rotation);
  const Eigen::VectorXd& rhs_u = sys.rhs_u;
  const Eigen::VectorXd& rhs_v = sys.rhs_v;
  Eigen::VectorXd diag;
  const Eigen::SparseMatrix<double> krr = shifted_operator(sys.kq, s, diag);
  const double extent =
      (in.reference->colwise().maxCoeff() - in.reference->colwise().minCoeff()).norm();
  const double scale = expected_change(in, s, rhs_u, diag, extent);
  if (s.nr > 0) {
    Eigen::VectorXd dur, dvr;
    out.failure = solve_relaxation(krr, de_blocks(s), rhs_u, rhs_v, dur, dvr);
    if (!out.failure.empty()) return out;
    double max_t = 0.0;
    out.failure = runaway(in, s, dur, scale, extent, max_t);
    if (!out.failure.empty()) return out;
    out.max_change = max_t;
    add_solved_changes(s, unknowns_to_dofs(in, s, dur), unknowns_to_dofs(in, s, dvr), displacement,
                       rotation, velocity, angular_velocity);
  }
  out.solved = true;
  set_prescribed(in, s, displacement, velocity);
  return out;
}

} // namespace fdem
