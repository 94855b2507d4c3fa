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
  if (in.coupled.empty()) return out;
  const Eigen::SparseMatrix<double> k =
      assemble_beam_tangent(*in.reference, *in.orientation0, in.beams->pairs, in.beams->stiffness,
                            in.beams->ends, in.beams->broken);
  // Dof classes: r (solved), c (prescribed translations of coupled DEs), and fixed (DEs
  // that are not movable): only r and c enter.
  std::vector<int> cls(static_cast<std::size_t>(6 * n), 2); // 0 r, 1 c, 2 fixed
  for (Index p = 0; p < n; ++p)
    if (in.movable[static_cast<std::size_t>(p)])
      for (int a = 0; a < 6; ++a) cls[static_cast<std::size_t>(6 * p + a)] = 0;
  for (const Index p : in.coupled)
    for (int a = 0; a < 3; ++a) cls[static_cast<std::size_t>(6 * p + a)] = 1;
  std::vector<Index> r_index(static_cast<std::size_t>(6 * n), -1);
  Index nr = 0;
  for (Index d = 0; d < 6 * n; ++d)
    if (cls[static_cast<std::size_t>(d)] == 0) r_index[static_cast<std::size_t>(d)] = nr++;
  // ΔU_c = U_c^t − U_c per coupled dof.
  Eigen::VectorXd du_c = Eigen::VectorXd::Zero(6 * n), dv_c = Eigen::VectorXd::Zero(6 * n);
  for (std::size_t k2 = 0; k2 < in.coupled.size(); ++k2) {
    const Index p = in.coupled[k2];
    for (int a = 0; a < 3; ++a) {
      du_c[6 * p + a] = displacement(p, a) - in.target_displacement(static_cast<Index>(k2), a);
      dv_c[6 * p + a] = velocity(p, a) - in.target_velocity(static_cast<Index>(k2), a);
    }
    out.max_coupled_change =
        std::max(out.max_coupled_change,
                 (displacement.row(p) - in.target_displacement.row(static_cast<Index>(k2))).norm());
  }
  std::vector<Eigen::Triplet<double>> t;
  Eigen::VectorXd rhs_u = Eigen::VectorXd::Zero(nr), rhs_v = Eigen::VectorXd::Zero(nr);
  for (Index col = 0; col < k.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(k, col); it; ++it) {
      const Index row = it.row();
      const Index ri = r_index[static_cast<std::size_t>(row)];
      if (ri < 0) continue;
      const int cc = cls[static_cast<std::size_t>(col)];
      if (cc == 0)
        t.emplace_back(ri, r_index[static_cast<std::size_t>(col)], it.value());
      else if (cc == 1) {
        rhs_u[ri] += it.value() * du_c[col];
        rhs_v[ri] += it.value() * dv_c[col];
      }
    }
  if (nr == 0) {
    out.solved = true;
  } else {
    Eigen::SparseMatrix<double> krr(nr, nr);
    krr.setFromTriplets(t.begin(), t.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(krr);
    if (ldlt.info() != Eigen::Success) return out;
    const Eigen::VectorXd dur = ldlt.solve(rhs_u), dvr = ldlt.solve(rhs_v);
    if (ldlt.info() != Eigen::Success || !dur.allFinite() || !dvr.allFinite()) return out;
    // A free-floating movable cluster makes K_rr singular; LDLT then returns huge values.
    const double scale = std::max(du_c.cwiseAbs().maxCoeff(), 1e-300);
    if (dur.cwiseAbs().maxCoeff() > 1e3 * scale) return out;
    for (Index d = 0; d < 6 * n; ++d) {
      const Index ri = r_index[static_cast<std::size_t>(d)];
      if (ri < 0) continue;
      const Index p = d / 6;
      const int a = static_cast<int>(d % 6);
      if (a < 3) {
        displacement(p, a) += dur[ri];
        velocity(p, a) += dvr[ri];
        out.max_change = std::max(out.max_change, std::abs(dur[ri]));
      } else {
        rotation(p, a - 3) += dur[ri];
        angular_velocity(p, a - 3) += dvr[ri];
      }
    }
    out.solved = true;
  }
  for (std::size_t k2 = 0; k2 < in.coupled.size(); ++k2) {
    const Index p = in.coupled[k2];
    displacement.row(p) = in.target_displacement.row(static_cast<Index>(k2));
    velocity.row(p) = in.target_velocity.row(static_cast<Index>(k2));
  }
  return out;
}

} // namespace fdem
