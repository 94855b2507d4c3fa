#include "shared/dem/beam_assembly.hpp"

#include "shared/util/error.hpp"

namespace fdem {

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
  triplets.reserve(static_cast<std::size_t>(144 * nb));
  for (Index b = 0; b < nb; ++b) {
    if (!broken.empty() && broken[b]) continue;
    const Index i = pairs(b, 0), j = pairs(b, 1);
    if (i < 0 || j < 0 || i >= np || j >= np)
      throw_input("assemble_beam_tangent: beam ", b, " = (", i, ", ", j, ") out of range");
    const Matrix12d k = beam_tangent(stiffness[b], ends[b], position.row(i).transpose(),
                                     orientation[i], position.row(j).transpose(), orientation[j]);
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
