#include "solver/coupling/lagrange_coupling.hpp"

#include "shared/util/error.hpp"

#include <Eigen/Dense>
#include <algorithm>

namespace fdem {

double LagrangeCoupling::fe_inv_mass(const FemModel& fe, const FemState& fs, Index node,
                                     int c) const {
  if (fe.dof_constrained[static_cast<std::size_t>(3 * node + c)]) return 0.0;
  return 1.0 / fs.mass[node];
}

LagrangeCoupling::LagrangeCoupling(CouplingInterface interface, const FemModel& fe,
                                   const FemState& fs, const DemModel& de, bool lever_arm)
    : interface_(std::move(interface)), lever_arm_(lever_arm) {
  const Index p_count = num_points();
  const Index n_nodes = fe.num_nodes();
  const ParticleState& ps = de.particles();
  for (const CouplingPoint& cp : interface_.points) {
    if (cp.particle < 0 || cp.particle >= de.num_particles())
      throw_input("coupling: point refers to DE ", cp.particle, " (allowed 0 to ",
                  de.num_particles() - 1, ")");
    for (int a = 0; a < cp.num_nodes; ++a) {
      const Index node = cp.nodes[a];
      if (node < 0 || node >= n_nodes)
        throw_input("coupling: DE ", cp.particle, " refers to FE node ", node, " (allowed 0 to ",
                    n_nodes - 1, ")");
      if (!fs.node_active[static_cast<std::size_t>(node)] || !(fs.mass[node] > 0.0))
        throw_input("coupling: DE ", cp.particle, " is coupled to FE node ", node,
                    " which belongs to no active element");
    }
    arm_.push_back(lever_arm_ ? Vec3(cp.point - ps.reference.row(cp.particle).transpose())
                              : Vec3::Zero());
  }
  for (Index k = 0; k < p_count; ++k) {
    const CouplingPoint& cp = interface_.points[static_cast<std::size_t>(k)];
    for (int a = 0; a < cp.num_nodes; ++a)
      if (cp.shape[a] != 0.0) touched_nodes_.push_back(cp.nodes[a]);
  }
  std::sort(touched_nodes_.begin(), touched_nodes_.end());
  touched_nodes_.erase(std::unique(touched_nodes_.begin(), touched_nodes_.end()),
                       touched_nodes_.end());
  // A row is inert (a unit pivot, decoupled from the others, with W = 0 gives Λ = 0) when
  // the DE's own translation along it follows a condition: the condition holds it, and the
  // coupling could only pull the face to it, through the FE nodes off the condition's plane
  // and the DE's rotation, with a large multiplier of alternating sign and spurious work
  // (docs/remeshing.md, "Parts cut from one packing"). Every other row has the DE's 1/m > 0
  // on its diagonal.
  inert_.assign(static_cast<std::size_t>(3 * p_count), 0);
  for (Index k = 0; k < p_count; ++k)
    for (int c = 0; c < 3; ++c)
      if (de.translation_prescribed(interface_.points[static_cast<std::size_t>(k)].particle, c)) {
        inert_[static_cast<std::size_t>(3 * k + c)] = 1;
        ++inert_rows_;
      }
  invert_de_blocks(de);
  factorise_condensed(fe, fs);
  lambda_ = MatX3d::Zero(p_count, 3);
  fe_force_ = MatX3d::Zero(n_nodes, 3);
}

void LagrangeCoupling::invert_de_blocks(const DemModel& de) {
  const ParticleState& ps = de.particles();
  const Index p_count = num_points();
  // One point per DE: two points on one DE make its block of D singular (the rows
  // −(v + ω × d₁) and −(v + ω × d₂) differ by ω × (d₁ − d₂), of rank 2).
  std::vector<Index> particles;
  for (const CouplingPoint& cp : interface_.points) particles.push_back(cp.particle);
  std::sort(particles.begin(), particles.end());
  if (const auto twice = std::adjacent_find(particles.begin(), particles.end());
      twice != particles.end())
    throw_input("coupling: DE ", *twice, " has more than one coupling point (allowed: one)");
  de_inverse_.resize(static_cast<std::size_t>(p_count));
  for (Index k = 0; k < p_count; ++k) {
    const Index p = interface_.points[static_cast<std::size_t>(k)].particle;
    // D_k = C_DE M_DE⁻¹ C_DEᵀ on this point's rows: (1/m) I on free translations plus
    // [d]× I⁻¹ [d]×ᵀ through the rotation; inert rows as unit pivots.
    Mat3 d = Mat3::Zero();
    for (int c = 0; c < 3; ++c)
      if (!de.translation_prescribed(p, c)) d(c, c) = 1.0 / ps.mass[p];
    if (lever_arm_ && !de.rotation_prescribed(p)) {
      const Mat3 s = skew(arm_[static_cast<std::size_t>(k)]);
      d += s * s.transpose() / ps.inertia[p];
    }
    for (int c = 0; c < 3; ++c) {
      if (!inert_[static_cast<std::size_t>(3 * k + c)]) continue;
      d.row(c).setZero();
      d.col(c).setZero();
      d(c, c) = 1.0;
    }
    const Eigen::LLT<Mat3> llt(d);
    if (llt.info() != Eigen::Success)
      throw_runtime("coupling: the DE block of L = C M^-1 C^T at DE ", p,
                    " is not positive definite; check the DE masses and inertias");
    de_inverse_[static_cast<std::size_t>(k)] = llt.solve(Mat3::Identity());
  }
}

void LagrangeCoupling::factorise_condensed(const FemModel& fe, const FemState& fs) {
  const Index p_count = num_points();
  const auto& points = interface_.points;
  // Condensed dofs: the free components of the touched nodes, in node order.
  std::vector<Index> node_dof(touched_nodes_.size() * 3, -1);
  std::vector<double> dof_mass;
  for (std::size_t s = 0; s < touched_nodes_.size(); ++s)
    for (int c = 0; c < 3; ++c)
      if (!fe.dof_constrained[static_cast<std::size_t>(3 * touched_nodes_[s] + c)]) {
        node_dof[3 * s + static_cast<std::size_t>(c)] = num_condensed_++;
        dof_mass.push_back(fs.mass[touched_nodes_[s]]);
      }
  dof_.assign(static_cast<std::size_t>(p_count), {});
  for (Index k = 0; k < p_count; ++k) {
    const CouplingPoint& cp = points[static_cast<std::size_t>(k)];
    std::array<Index, 24>& dk = dof_[static_cast<std::size_t>(k)];
    dk.fill(-1);
    for (int a = 0; a < cp.num_nodes; ++a) {
      if (cp.shape[a] == 0.0) continue;
      const std::size_t s = static_cast<std::size_t>(
          std::lower_bound(touched_nodes_.begin(), touched_nodes_.end(), cp.nodes[a]) -
          touched_nodes_.begin());
      for (int c = 0; c < 3; ++c)
        if (!inert_[static_cast<std::size_t>(3 * k + c)])
          dk[static_cast<std::size_t>(3 * a + c)] = node_dof[3 * s + static_cast<std::size_t>(c)];
    }
  }
  // S = M_FE + Bᵀ D⁻¹ B, B_(k c),(node a, c) = N_a.
  std::vector<Eigen::Triplet<double>> t;
  for (Index i = 0; i < num_condensed_; ++i)
    t.emplace_back(i, i, dof_mass[static_cast<std::size_t>(i)]);
  for (Index k = 0; k < p_count; ++k) {
    const Mat3& inv = de_inverse_[static_cast<std::size_t>(k)];
    const CouplingPoint& pk = points[static_cast<std::size_t>(k)];
    const auto& dk = dof_[static_cast<std::size_t>(k)];
    for (int c = 0; c < 3; ++c)
      for (int e = 0; e < 3; ++e) {
        if (inv(c, e) == 0.0) continue;
        for (int a = 0; a < pk.num_nodes; ++a) {
          const Index i = dk[static_cast<std::size_t>(3 * a + c)];
          if (i < 0) continue;
          for (int b = 0; b < pk.num_nodes; ++b) {
            const Index j = dk[static_cast<std::size_t>(3 * b + e)];
            if (j >= 0) t.emplace_back(i, j, pk.shape[a] * inv(c, e) * pk.shape[b]);
          }
        }
      }
  }
  Eigen::SparseMatrix<double> s(num_condensed_, num_condensed_);
  s.setFromTriplets(t.begin(), t.end());
  condensed_ = std::make_shared<Eigen::SimplicialLLT<Eigen::SparseMatrix<double>>>();
  condensed_->compute(s);
  if (condensed_->info() != Eigen::Success)
    throw_runtime("coupling: the condensed interface operator (", num_condensed_, " FE dofs, ",
                  p_count,
                  " points) is not positive definite; check the interface "
                  "masses");
}

void LagrangeCoupling::apply_de_inverse(Eigen::VectorXd& x) const {
  for (Index k = 0; k < num_points(); ++k) {
    const Vec3 v = de_inverse_[static_cast<std::size_t>(k)] * x.segment<3>(3 * k);
    x.segment<3>(3 * k) = v;
  }
}

Eigen::VectorXd LagrangeCoupling::solve(const Eigen::VectorXd& w) const {
  const auto& points = interface_.points;
  Eigen::VectorXd y = w;
  apply_de_inverse(y); // y = D⁻¹ w
  Eigen::VectorXd z = Eigen::VectorXd::Zero(num_condensed_);
  for (std::size_t k = 0; k < points.size(); ++k)
    for (int a = 0; a < points[k].num_nodes; ++a)
      for (int c = 0; c < 3; ++c)
        if (const Index i = dof_[k][static_cast<std::size_t>(3 * a + c)]; i >= 0)
          z[i] += points[k].shape[a] * y[3 * static_cast<Index>(k) + c];
  const Eigen::VectorXd s = num_condensed_ > 0 ? Eigen::VectorXd(condensed_->solve(z)) : z;
  Eigen::VectorXd bs = Eigen::VectorXd::Zero(w.size());
  for (std::size_t k = 0; k < points.size(); ++k)
    for (int a = 0; a < points[k].num_nodes; ++a)
      for (int c = 0; c < 3; ++c)
        if (const Index i = dof_[k][static_cast<std::size_t>(3 * a + c)]; i >= 0)
          bs[3 * static_cast<Index>(k) + c] += points[k].shape[a] * s[i];
  apply_de_inverse(bs);
  return y - bs;
}

namespace {

inline const MatX3d& fe_velocity(const FemState& fs, bool half_step) {
  return half_step ? fs.v_half : fs.v;
}

} // namespace

double LagrangeCoupling::max_velocity_mismatch(const FemState& fs, const DemModel& de,
                                               bool half_step) const {
  const MatX3d& vf = fe_velocity(fs, half_step);
  const ParticleState& ps = de.particles();
  double worst = 0.0;
  for (std::size_t k = 0; k < interface_.points.size(); ++k) {
    const CouplingPoint& cp = interface_.points[k];
    const Vec3 w = ps.angular_velocity.row(cp.particle).transpose();
    Vec3 r = -ps.velocity.row(cp.particle).transpose() - w.cross(arm_[k]);
    for (int a = 0; a < cp.num_nodes; ++a) r += cp.shape[a] * vf.row(cp.nodes[a]).transpose();
    for (int c = 0; c < 3; ++c)
      if (!inert_[3 * k + c]) worst = std::max(worst, std::abs(r[c]));
  }
  return worst;
}

void LagrangeCoupling::apply(const FemModel& fe, FemState& fs, DemModel& de, double h,
                             bool half_step) {
  const Index p_count = num_points();
  for (const Index i : touched_nodes_) fe_force_.row(i).setZero();
  if (p_count == 0) return;
  if (!(h > 0.0)) throw_input("coupling: time interval ", h, " s (allowed > 0)");
  const MatX3d& vf = fe_velocity(fs, half_step);
  const ParticleState& ps = de.particles();
  Eigen::VectorXd w(3 * p_count);
  for (Index k = 0; k < p_count; ++k) {
    const CouplingPoint& cp = interface_.points[static_cast<std::size_t>(k)];
    const Index p = cp.particle;
    const Vec3& d = arm_[static_cast<std::size_t>(k)];
    // DE side: −(v + ω × d) and −M⁻¹ of its forces through the same rows.
    Vec3 cv = -ps.velocity.row(p).transpose() - ps.angular_velocity.row(p).transpose().cross(d);
    Vec3 cmf = Vec3::Zero();
    for (int c = 0; c < 3; ++c)
      if (!de.translation_prescribed(p, c)) cmf[c] = -ps.force(p, c) / ps.mass[p];
    if (!de.rotation_prescribed(p)) cmf -= (ps.torque.row(p).transpose() / ps.inertia[p]).cross(d);
    for (int a = 0; a < cp.num_nodes; ++a) {
      const Index i = cp.nodes[a];
      for (int c = 0; c < 3; ++c) {
        cv[c] += cp.shape[a] * vf(i, c);
        cmf[c] += cp.shape[a] * fe_inv_mass(fe, fs, i, c) * (fs.f_ext(i, c) - fs.f_int(i, c));
      }
    }
    for (int c = 0; c < 3; ++c)
      w[3 * k + c] = inert_[static_cast<std::size_t>(3 * k + c)] ? 0.0 : -cv[c] / h - cmf[c];
  }
  const Eigen::VectorXd lambda = solve(w); // eq. 20
  for (Index k = 0; k < p_count; ++k) {
    const CouplingPoint& cp = interface_.points[static_cast<std::size_t>(k)];
    const Vec3 l = lambda.segment<3>(3 * k);
    lambda_.row(k) = l.transpose();
    for (int a = 0; a < cp.num_nodes; ++a)
      fe_force_.row(cp.nodes[a]) += cp.shape[a] * l.transpose();
    // The DE receives −Λ at X*: force −Λ and torque d × (−Λ) about its centre.
    const Vec3 arm = arm_[static_cast<std::size_t>(k)];
    de.add_coupling_force(cp.particle, -l, -arm.cross(l));
  }
  for (const Index i : touched_nodes_) fs.f_ext.row(i) += fe_force_.row(i);
}

Eigen::SparseMatrix<double> LagrangeCoupling::operator_matrix(const FemModel& fe,
                                                              const FemState& fs,
                                                              const DemModel& de) const {
  const Index n = fe.num_nodes(), np = de.num_particles();
  const Eigen::SparseMatrix<double> c = constraint_matrix(n, np);
  const ParticleState& ps = de.particles();
  Eigen::VectorXd inv_mass = Eigen::VectorXd::Zero(3 * (n + 2 * np));
  for (Index i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k)
      if (fs.node_active[static_cast<std::size_t>(i)] && fs.mass[i] > 0.0)
        inv_mass[3 * i + k] = fe_inv_mass(fe, fs, i, k);
  for (Index p = 0; p < np; ++p)
    for (int k = 0; k < 3; ++k) {
      if (!de.translation_prescribed(p, k)) inv_mass[3 * n + 3 * p + k] = 1.0 / ps.mass[p];
      if (lever_arm_ && !de.rotation_prescribed(p))
        inv_mass[3 * n + 3 * np + 3 * p + k] = 1.0 / ps.inertia[p];
    }
  Eigen::SparseMatrix<double> l = c * inv_mass.asDiagonal() * c.transpose();
  for (Index r = 0; r < l.rows(); ++r)
    if (inert_[static_cast<std::size_t>(r)]) {
      l.row(r) *= 0.0;
      l.col(r) *= 0.0;
      l.coeffRef(r, r) = 1.0;
    }
  l.prune(0.0);
  return l;
}

Eigen::SparseMatrix<double> LagrangeCoupling::constraint_matrix(Index fe_nodes,
                                                                Index de_particles) const {
  std::vector<Eigen::Triplet<double>> t;
  const Index rot0 = 3 * fe_nodes + 3 * de_particles;
  for (Index k = 0; k < num_points(); ++k) {
    const CouplingPoint& cp = interface_.points[static_cast<std::size_t>(k)];
    const Mat3 s = skew(arm_[static_cast<std::size_t>(k)]); // −(ω × d) = d × ω = [d]× ω
    for (int c = 0; c < 3; ++c) {
      for (int a = 0; a < cp.num_nodes; ++a)
        t.emplace_back(3 * k + c, 3 * cp.nodes[a] + c, cp.shape[a]);
      t.emplace_back(3 * k + c, 3 * fe_nodes + 3 * cp.particle + c, -1.0);
      for (int j = 0; j < 3; ++j)
        if (s(c, j) != 0.0) t.emplace_back(3 * k + c, rot0 + 3 * cp.particle + j, s(c, j));
    }
  }
  Eigen::SparseMatrix<double> m(3 * num_points(), 3 * (fe_nodes + 2 * de_particles));
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

void LagrangeCoupling::restore_last_forces(const MatX3d& lambda, const MatX3d& fe_force) {
  if (lambda.rows() != lambda_.rows() || fe_force.rows() != fe_force_.rows())
    throw_input("checkpoint: the coupling has ", lambda.rows(), " points and ", fe_force.rows(),
                " FE nodes; the rebuilt interface has ", lambda_.rows(), " and ", fe_force_.rows());
  lambda_ = lambda;
  fe_force_ = fe_force;
}

} // namespace fdem
