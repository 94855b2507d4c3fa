#include "solver/coupling/lagrange_coupling.hpp"

#include "shared/util/error.hpp"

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
  // Rows sharing an FE node couple in L; gather, per node, the points that use it.
  std::vector<std::vector<std::pair<Index, double>>> node_points(static_cast<std::size_t>(n_nodes));
  for (Index k = 0; k < p_count; ++k) {
    const CouplingPoint& cp = interface_.points[static_cast<std::size_t>(k)];
    for (int a = 0; a < cp.num_nodes; ++a)
      if (cp.shape[a] != 0.0)
        node_points[static_cast<std::size_t>(cp.nodes[a])].emplace_back(k, cp.shape[a]);
  }
  for (Index i = 0; i < n_nodes; ++i)
    if (!node_points[static_cast<std::size_t>(i)].empty()) touched_nodes_.push_back(i);

  std::vector<Eigen::Triplet<double>> t;
  std::vector<double> diag(static_cast<std::size_t>(3 * p_count), 0.0);
  auto add = [&](Index r, Index c, double v) {
    t.emplace_back(r, c, v);
    if (r == c) diag[static_cast<std::size_t>(r)] += v;
  };
  for (const Index i : touched_nodes_)
    for (int c = 0; c < 3; ++c) {
      const double w = fe_inv_mass(fe, fs, i, c);
      if (w == 0.0) continue;
      for (const auto& [k, nk] : node_points[static_cast<std::size_t>(i)])
        for (const auto& [l, nl] : node_points[static_cast<std::size_t>(i)])
          add(3 * k + c, 3 * l + c, nk * nl * w);
    }
  for (Index k = 0; k < p_count; ++k) {
    const Index p = interface_.points[static_cast<std::size_t>(k)].particle;
    for (int c = 0; c < 3; ++c)
      if (!de.translation_prescribed(p, c)) add(3 * k + c, 3 * k + c, 1.0 / ps.mass[p]);
    if (lever_arm_ && !de.rotation_prescribed(p)) {
      // [d]× I⁻¹ [d]×ᵀ
      const Mat3 s = skew(arm_[static_cast<std::size_t>(k)]);
      const Mat3 block = s * s.transpose() / ps.inertia[p];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          if (block(r, c) != 0.0) t.emplace_back(3 * k + r, 3 * k + c, block(r, c));
    }
  }
  // A row is inert (a unit pivot, decoupled from the others, with W = 0 gives Λ = 0) when
  // nothing can meet it, or when the DE's own translation along it follows a condition:
  // the condition holds it, and the coupling could only pull the face to it, through the
  // FE nodes off the condition's plane and the DE's rotation, with a large multiplier of
  // alternating sign and spurious work (docs/remeshing.md, "Parts cut from one packing").
  inert_.assign(static_cast<std::size_t>(3 * p_count), 0);
  for (Index k = 0; k < p_count; ++k)
    for (int c = 0; c < 3; ++c) {
      const Index r = 3 * k + c;
      const Index p = interface_.points[static_cast<std::size_t>(k)].particle;
      if (!(diag[static_cast<std::size_t>(r)] > 0.0) || de.translation_prescribed(p, c)) {
        inert_[static_cast<std::size_t>(r)] = 1;
        ++inert_rows_;
      }
    }
  std::erase_if(t, [&](const Eigen::Triplet<double>& e) {
    return inert_[static_cast<std::size_t>(e.row())] || inert_[static_cast<std::size_t>(e.col())];
  });
  for (Index r = 0; r < 3 * p_count; ++r)
    if (inert_[static_cast<std::size_t>(r)]) t.emplace_back(r, r, 1.0);
  l_.resize(3 * p_count, 3 * p_count);
  l_.setFromTriplets(t.begin(), t.end());
  factor_ = std::make_shared<Eigen::SimplicialLLT<Eigen::SparseMatrix<double>>>();
  factor_->compute(l_);
  if (factor_->info() != Eigen::Success)
    throw_runtime("coupling: L = C M^-1 C^T (", p_count,
                  " points) is not positive definite; check the interface masses");
  lambda_ = MatX3d::Zero(p_count, 3);
  fe_force_ = MatX3d::Zero(n_nodes, 3);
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
  const Eigen::VectorXd lambda = factor_->solve(w); // eq. 20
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
