#include "solver/remesh/compatibility_correction.hpp"

#include "shared/dem/beam_assembly.hpp"
#include "shared/util/error.hpp"

#include <Eigen/SparseCholesky>

namespace fdem {

CompatibilityResult correct_compatibility(const CompatibilityInput& in, MatX3d& displacement,
                                          MatX3d& rotation, MatX3d& velocity,
                                          MatX3d& angular_velocity) {
  CompatibilityResult out;
  const Index n = in.reference->rows();
  const auto sz = [](Index i) { return static_cast<std::size_t>(i); };
  if (in.coupled.empty()) return out;
  FDEM_ASSERT(in.target_displacement.rows() == static_cast<Index>(in.coupled.size()));
  const Eigen::SparseMatrix<double> k =
      assemble_beam_tangent(*in.reference, *in.orientation0, in.beams->pairs, in.beams->stiffness,
                            in.beams->ends, in.beams->broken);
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
    if (in.hold_coupled_rotations)
      for (int a = 3; a < 6; ++a) cls[sz(6 * p + a)] = 1;
    out.max_coupled_change = std::max(
        out.max_coupled_change, (displacement.row(p) - in.target_displacement.row(row)).norm());
  }
  std::vector<Index> r_index(sz(6 * n), -1);
  Index nr = 0;
  for (Index d = 0; d < 6 * n; ++d)
    if (cls[sz(d)] == 0) r_index[sz(d)] = nr++;
  std::vector<Eigen::Triplet<double>> t;
  Eigen::VectorXd rhs_u = Eigen::VectorXd::Zero(nr), rhs_v = Eigen::VectorXd::Zero(nr);
  Eigen::VectorXd u_t;
  if (in.relax) {
    u_t.resize(6 * n);
    for (Index p = 0; p < n; ++p)
      for (int a = 0; a < 3; ++a) {
        u_t[6 * p + a] = displacement(p, a);
        u_t[6 * p + 3 + a] = rotation(p, a);
      }
  }
  Eigen::VectorXd diag = Eigen::VectorXd::Zero(nr);
  for (Index col = 0; col < k.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(k, col); it; ++it) {
      const Index ri = r_index[sz(it.row())];
      if (ri < 0) continue;
      if (in.relax) rhs_u[ri] -= it.value() * u_t[col];
      const int cc = cls[sz(col)];
      if (cc == 0) {
        const Index ci = r_index[sz(col)];
        t.emplace_back(ri, ci, it.value());
        if (ci == ri) diag[ri] += it.value();
      } else if (cc == 1) {
        rhs_u[ri] -= it.value() * du_p[col];
        rhs_v[ri] -= it.value() * dv_p[col];
      }
    }
  // A runaway solution (an ill-posed system despite the shift) is refused; the floor keeps a
  // correction of round-off size (a state that needs none) from counting as one.
  const double extent =
      (in.reference->colwise().maxCoeff() - in.reference->colwise().minCoeff()).norm();
  const double scale = std::max(du_p.cwiseAbs().maxCoeff(), 1e-12 * extent);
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
                    " rad, against prescribed changes up to " + std::to_string(scale) + " m)";
      return out;
    }
    out.max_change = max_t;
    for (Index d = 0; d < 6 * n; ++d) {
      const Index ri = r_index[sz(d)];
      if (ri < 0) continue;
      const Index p = d / 6;
      const int a = static_cast<int>(d % 6);
      if (a < 3) {
        displacement(p, a) += dur[ri];
        velocity(p, a) += dvr[ri];
      } else {
        rotation(p, a - 3) += dur[ri];
        angular_velocity(p, a - 3) += dvr[ri];
      }
    }
  }
  out.solved = true;
  for (std::size_t k2 = 0; k2 < in.coupled.size(); ++k2) {
    if (!prescribed[k2]) continue;
    const Index p = in.coupled[k2];
    displacement.row(p) = in.target_displacement.row(static_cast<Index>(k2));
    velocity.row(p) = in.target_velocity.row(static_cast<Index>(k2));
  }
  return out;
}

} // namespace fdem
