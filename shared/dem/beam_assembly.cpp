#include "shared/dem/beam_assembly.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <cmath>

namespace fdem {

namespace {

// At its relaxed state to round-off (elongation, bending and twist measures of
// beam_kernel.hpp below 1e-12), where the geometric terms of the tangent vanish.
bool relaxed(const BeamStiffness& k, const BeamEnds& ends, const Vec3& x_i, const Quat& q_i,
             const Vec3& x_j, const Quat& q_j) {
  const Vec3 d = x_j - x_i;
  const double l = d.norm();
  const Vec3 x = d / l;
  const Vec3 n_i = q_i * ends.axis_i, n_j = q_j * ends.axis_j;
  const Vec3 p_i = q_i * ends.perp_i, p_j = q_j * ends.perp_j;
  const double tau = 0.5 * (n_i.cross(p_i).dot(p_j) - p_i.dot(n_j.cross(p_j)));
  constexpr double tol = 1e-12;
  return std::abs(l - k.length) <= tol * k.length && x.cross(n_i).norm() <= tol &&
         x.cross(n_j).norm() <= tol && std::abs(tau) <= tol;
}

} // namespace

Matrix12d beam_tangent_at(const BeamStiffness& k, const BeamEnds& ends, const Vec3& x_i,
                          const Quat& q_i, const Vec3& x_j, const Quat& q_j) {
  return relaxed(k, ends, x_i, q_i, x_j, q_j) ? beam_reference_tangent(k, x_j - x_i)
                                              : beam_tangent(k, ends, x_i, q_i, x_j, q_j);
}

Eigen::SparseMatrix<double>
assemble_beam_tangent(const MatX3d& position, const std::vector<Quat>& orientation,
                      const MatX2i& pairs, const std::vector<BeamStiffness>& stiffness,
                      const std::vector<BeamEnds>& ends, const std::vector<std::uint8_t>& broken) {
  const Index np = position.rows(), nb = pairs.rows();
  if (static_cast<Index>(orientation.size()) != np || static_cast<Index>(stiffness.size()) != nb ||
      static_cast<Index>(ends.size()) != nb ||
      (!broken.empty() && static_cast<Index>(broken.size()) != nb))
    throw_input("assemble_beam_tangent: ", np, " particles with ", orientation.size(),
                " orientations, ", nb, " beams with ", stiffness.size(), " stiffnesses, ",
                ends.size(), " end frames and ", broken.size(), " broken flags");
  std::vector<Eigen::Triplet<double>> triplets;
  const Index kept =
      broken.empty() ? nb : static_cast<Index>(std::count(broken.begin(), broken.end(), 0));
  triplets.reserve(static_cast<std::size_t>(144 * kept));
  for (Index b = 0; b < nb; ++b) {
    if (!broken.empty() && broken[b]) continue;
    const Index i = pairs(b, 0), j = pairs(b, 1);
    if (i < 0 || j < 0 || i >= np || j >= np)
      throw_input("assemble_beam_tangent: beam ", b, " = (", i, ", ", j, ") out of range");
    const Vec3 x_i = position.row(i).transpose(), x_j = position.row(j).transpose();
    const Matrix12d k =
        beam_tangent_at(stiffness[b], ends[b], x_i, orientation[i], x_j, orientation[j]);
    const Index base[2] = {6 * i, 6 * j};
    for (int r = 0; r < 12; ++r)
      for (int c = 0; c < 12; ++c)
        if (k(r, c) != 0.0)
          triplets.emplace_back(base[r / 6] + r % 6, base[c / 6] + c % 6, k(r, c));
  }
  Eigen::SparseMatrix<double> global(6 * np, 6 * np);
  global.setFromTriplets(triplets.begin(), triplets.end());
  return global;
}

} // namespace fdem
