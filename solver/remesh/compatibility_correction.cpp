#include "solver/remesh/compatibility_correction.hpp"

#include "shared/dem/beam_assembly.hpp"
#include "shared/util/error.hpp"

#include <Eigen/SparseCholesky>
#include <algorithm>

namespace fdem {

CompatibilityResult correct_compatibility(const CompatibilityInput& in, MatX3d& displacement,
                                          MatX3d& rotation, MatX3d& velocity,
                                          MatX3d& angular_velocity) {
  CompatibilityResult out;
  const Index n = in.reference->rows();
  const auto sz = [](Index i) { return static_cast<std::size_t>(i); };
  if (in.coupled.empty()) return out;
  FDEM_ASSERT(in.target_displacement.rows() == static_cast<Index>(in.coupled.size()));
  // Only beams with a movable end enter: the rest of the network is neither solved for nor
  // loaded by the change, and its tangent would make the cost of an event grow with the
  // whole DE network rather than with the movable DEs (docs/remeshing.md).
  std::vector<std::uint8_t> left_out(in.beams->broken);
  left_out.resize(static_cast<std::size_t>(in.beams->size()), 0);
  for (Index b = 0; b < in.beams->size(); ++b)
    if (!in.movable[sz(in.beams->pairs(b, 0))] && !in.movable[sz(in.beams->pairs(b, 1))])
      left_out[sz(b)] = 1;
  const Eigen::SparseMatrix<double> k =
      assemble_beam_tangent(*in.reference, *in.orientation0, in.beams->pairs, in.beams->stiffness,
                            in.beams->ends, left_out);
  // Dof classes: r (solved), p (prescribed change: the coupled DEs), and fixed (the DEs
  // outside `movable`, unchanged): only r and p enter.
  std::vector<int> cls(sz(6 * n), 2); // 0 r, 1 p, 2 fixed
  FDEM_ASSERT(in.held.empty() || static_cast<Index>(in.held.size()) == 6 * n);
  for (Index p = 0; p < n; ++p)
    if (in.movable[sz(p)])
      for (int a = 0; a < 6; ++a)
        if (in.held.empty() || !in.held[sz(6 * p + a)]) cls[sz(6 * p + a)] = 0;
  // ΔU_p (the prescribed change) per dof, displacements and velocities.
  Eigen::VectorXd du_p = Eigen::VectorXd::Zero(6 * n), dv_p = Eigen::VectorXd::Zero(6 * n);
  FDEM_ASSERT(in.target_reach.empty() || in.target_reach.size() == in.coupled.size());
  std::vector<std::uint8_t> prescribed(in.coupled.size(), 1);
  for (std::size_t k2 = 0; k2 < in.coupled.size(); ++k2) {
    const Index p = in.coupled[k2];
    const Index row = static_cast<Index>(k2);
    if (!in.target_reach.empty() &&
        (displacement.row(p) - in.target_displacement.row(row)).norm() > in.target_reach[k2]) {
      prescribed[k2] = 0;
      ++out.left_free;
      continue;
    }
    for (int a = 0; a < 3; ++a) {
      cls[sz(6 * p + a)] = 1;
      du_p[6 * p + a] = in.target_displacement(row, a) - displacement(p, a);
      dv_p[6 * p + a] = in.target_velocity(row, a) - velocity(p, a);
    }
    const bool pinned = in.pin_arm.rows() > 0 && (in.pinned.empty() || in.pinned[k2]);
    if (in.hold_coupled_rotations || (in.pin_arm.rows() > 0 && !pinned))
      for (int a = 3; a < 6; ++a) cls[sz(6 * p + a)] = 1;
    out.max_coupled_change = std::max(
        out.max_coupled_change, (displacement.row(p) - in.target_displacement.row(row)).norm());
  }
  // Coupled DEs pinned at their points: the rotation is solved for and the translation
  // follows it, ΔU = ΔU_c + d × Δθ (and ΔV = ΔV_c + d × Δω), so the point stays on its target.
  const bool pin = in.pin_arm.rows() > 0;
  FDEM_ASSERT(!pin || (!in.hold_coupled_rotations &&
                       in.pin_arm.rows() == static_cast<Index>(in.coupled.size()) &&
                       (in.pinned.empty() || in.pinned.size() == in.coupled.size())));
  std::vector<Index> arm_of(sz(n), -1);
  if (pin)
    for (std::size_t k2 = 0; k2 < in.coupled.size(); ++k2)
      if (prescribed[k2] && (in.pinned.empty() || in.pinned[k2]))
        arm_of[sz(in.coupled[k2])] = static_cast<Index>(k2);
  std::vector<Index> r_index(sz(6 * n), -1);
  Index nr = 0;
  for (Index d = 0; d < 6 * n; ++d)
    if (cls[sz(d)] == 0) r_index[sz(d)] = nr++;
  // T maps the solved unknowns to dof changes: Δ = T q + ΔU_p.
  std::vector<Eigen::Triplet<double>> tt;
  for (Index d = 0; d < 6 * n; ++d) {
    if (r_index[sz(d)] >= 0) tt.emplace_back(d, r_index[sz(d)], 1.0);
    const Index p = d / 6;
    const int a = static_cast<int>(d % 6);
    if (cls[sz(d)] != 1 || a >= 3 || arm_of[sz(p)] < 0) continue;
    const Vec3 arm = in.pin_arm.row(arm_of[sz(p)]).transpose();
    for (int b = 0; b < 3; ++b) {
      // (d × Δθ)_a = Σ_b ε_{a c b} d_c Δθ_b
      const Vec3 e = Vec3::Unit(b);
      const double coef = arm.cross(e)[a];
      const Index q = r_index[sz(6 * p + 3 + b)];
      if (coef != 0.0 && q >= 0) tt.emplace_back(d, q, coef);
    }
  }
  Eigen::SparseMatrix<double> tmap(6 * n, nr);
  tmap.setFromTriplets(tt.begin(), tt.end());
  Eigen::VectorXd force_u = -(k * du_p), force_v = -(k * dv_p);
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
  const Eigen::VectorXd rhs_u = tmap.transpose() * force_u, rhs_v = tmap.transpose() * force_v;
  const Eigen::SparseMatrix<double> kq = tmap.transpose() * k * tmap;
  std::vector<Eigen::Triplet<double>> t;
  Eigen::VectorXd diag = Eigen::VectorXd::Zero(nr);
  for (Index col = 0; col < kq.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(kq, col); it; ++it) {
      t.emplace_back(it.row(), it.col(), it.value());
      if (it.row() == it.col()) diag[it.row()] += it.value();
    }
  // A runaway solution (an ill-posed system despite the shift) is refused; the floor keeps a
  // correction of round-off size (a state that needs none) from counting as one.
  const double extent =
      (in.reference->colwise().maxCoeff() - in.reference->colwise().minCoeff()).norm();
  // With the relaxation the solve also moves the DEs by what their own unbalanced forces
  // ask, |f| / k per dof (a Jacobi estimate): against the prescribed changes alone, a part
  // whose coupled DEs already sit on their targets would have its relaxation refused.
  double relax_scale = 0.0;
  if (in.relax)
    for (Index d = 0; d < 6 * n; ++d) {
      const Index q = r_index[sz(d)];
      if (q >= 0 && d % 6 < 3 && diag[q] > 0.0)
        relax_scale = std::max(relax_scale, std::abs(rhs_u[q]) / diag[q]);
    }
  const double scale = std::max({du_p.cwiseAbs().maxCoeff(), relax_scale, 1e-12 * extent});
  if (nr > 0) {
    // The shift that pins what nothing prescribed holds (see the header); a dof without any
    // stiffness (a sphere without beams) gets the mean diagonal of its kind.
    double mean_t = 0, mean_r = 0;
    Index count_t = 0, count_r = 0;
    for (Index d = 0; d < 6 * n; ++d) {
      const Index ri = r_index[sz(d)];
      if (ri < 0 || !(diag[ri] > 0)) continue;
      (d % 6 < 3 ? mean_t : mean_r) += diag[ri];
      ++(d % 6 < 3 ? count_t : count_r);
    }
    mean_t = count_t ? mean_t / static_cast<double>(count_t) : 1.0;
    mean_r = count_r ? mean_r / static_cast<double>(count_r) : 1.0;
    for (Index d = 0; d < 6 * n; ++d) {
      const Index ri = r_index[sz(d)];
      if (ri < 0) continue;
      const double base = diag[ri] > 0 ? diag[ri] : (d % 6 < 3 ? mean_t : mean_r);
      t.emplace_back(ri, ri, 1e-10 * base);
    }
    Eigen::SparseMatrix<double> krr(nr, nr);
    krr.setFromTriplets(t.begin(), t.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(krr);
    if (ldlt.info() != Eigen::Success) {
      out.failure = "the factorisation of K_rr failed";
      return out;
    }
    const Eigen::VectorXd dur = ldlt.solve(rhs_u), dvr = ldlt.solve(rhs_v);
    if (ldlt.info() != Eigen::Success || !dur.allFinite() || !dvr.allFinite()) {
      out.failure = "the solve gave non-finite values";
      return out;
    }
    // Translations against the prescribed changes, rotations against them over the mean
    // beam length (a rotation of 1e-3 rad is no runaway, whatever the metres say).
    double length = 0.0;
    for (const BeamSection& sec : in.beams->section) length += sec.length;
    length =
        in.beams->section.empty() ? extent : length / static_cast<double>(in.beams->section.size());
    double max_t = 0.0, max_r = 0.0;
    for (Index d = 0; d < 6 * n; ++d) {
      const Index ri = r_index[sz(d)];
      if (ri < 0) continue;
      double& largest = d % 6 < 3 ? max_t : max_r;
      largest = std::max(largest, std::abs(dur[ri]));
    }
    if (max_t > 1e3 * scale || max_r * length > 1e3 * scale) {
      out.failure = "the correction ran away (translations up to " + std::to_string(max_t) +
                    " m, rotations up to " + std::to_string(max_r) +
                    " rad, against expected changes up to " + std::to_string(scale) + " m)";
      return out;
    }
    out.max_change = max_t;
    const Eigen::VectorXd du = tmap * dur, dv = tmap * dvr;
    for (Index d = 0; d < 6 * n; ++d) {
      if (cls[sz(d)] != 0 && !(cls[sz(d)] == 1 && arm_of[sz(d / 6)] >= 0 && d % 6 < 3)) continue;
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
  out.solved = true;
  // The prescribed part last: the targets themselves, plus d × Δθ when pinned (added above
  // onto the transferred values, which the targets replace here).
  for (std::size_t k2 = 0; k2 < in.coupled.size(); ++k2) {
    if (!prescribed[k2]) continue;
    const Index p = in.coupled[k2];
    if (arm_of[sz(p)] < 0) {
      displacement.row(p) = in.target_displacement.row(static_cast<Index>(k2));
      velocity.row(p) = in.target_velocity.row(static_cast<Index>(k2));
      continue;
    }
    for (int a = 0; a < 3; ++a) {
      displacement(p, a) += du_p[6 * p + a];
      velocity(p, a) += dv_p[6 * p + a];
    }
  }
  return out;
}

} // namespace fdem
