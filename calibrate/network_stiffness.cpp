#include "calibrate/network_stiffness.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace fdem::calibration {

Eigen::SparseMatrix<double> NetworkStiffness::matrix(double E_mu, double r_mu) const {
  const double r2 = r_mu * r_mu;
  return combine_same_pattern(E_mu * r2, axial, E_mu * r2 * r2, flexural);
}

Eigen::SparseMatrix<double> combine_same_pattern(double a, const Eigen::SparseMatrix<double>& x,
                                                 double b, const Eigen::SparseMatrix<double>& y) {
  FDEM_ASSERT(x.isCompressed() && y.isCompressed());
  if (x.rows() != y.rows() || x.cols() != y.cols() || x.nonZeros() != y.nonZeros())
    throw_runtime("combine_same_pattern: matrices of different shape or pattern");
  Eigen::SparseMatrix<double> out = x;
  const double* xv = x.valuePtr();
  const double* yv = y.valuePtr();
  double* ov = out.valuePtr();
  for (Index k = 0; k < x.nonZeros(); ++k) ov[k] = a * xv[k] + b * yv[k];
  return out;
}

UnitBeamTangents unit_beam_tangents(const Vec3& x_i, const Vec3& x_j, double radius_i,
                                    double radius_j, double nu_mu) {
  const Vec3 d = x_j - x_i;
  const BeamStiffness k = beam_stiffness(
      make_beam_section(BeamMaterial{1.0, nu_mu, 1.0}, radius_i, radius_j, d.norm()));
  return {beam_reference_tangent(BeamStiffness{k.length, k.axial, 0.0, 0.0}, d),
          beam_reference_tangent(BeamStiffness{k.length, 0.0, k.bending, k.torsion}, d)};
}

NetworkStiffness assemble_network_stiffness(const MatX3d& position, const Eigen::VectorXd& radius,
                                            const MatX2i& pairs, double nu_mu) {
  const Index np = position.rows(), nb = pairs.rows();
  if (radius.size() != np)
    throw_input("network stiffness: ", np, " positions but ", radius.size(), " radii");
  for (Index b = 0; b < nb; ++b) {
    const Index i = pairs(b, 0), j = pairs(b, 1);
    if (i < 0 || j < 0 || i >= np || j >= np || i == j)
      throw_input("network stiffness: bond ", b, " = (", i, ", ", j,
                  ") is not a pair of two of the ", np, " particles");
  }
  // The block pattern: sphere p's column block holds the 6×6 blocks of itself and its bonded
  // neighbours, in ascending order. Compressed storage is written directly from it (no
  // triplets to sort: they would be 144 per beam).
  std::vector<std::vector<Index>> neighbours(static_cast<std::size_t>(np));
  for (Index p = 0; p < np; ++p) neighbours[p].push_back(p);
  for (Index b = 0; b < nb; ++b) {
    neighbours[pairs(b, 0)].push_back(pairs(b, 1));
    neighbours[pairs(b, 1)].push_back(pairs(b, 0));
  }
  for (auto& n : neighbours) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  // Written straight into the matrix's compressed storage: on this machine every page of a
  // fresh allocation costs a fault, so no intermediate copies.
  NetworkStiffness out;
  out.nu_mu = nu_mu;
  Eigen::SparseMatrix<double>& A = out.axial;
  A.resize(6 * np, 6 * np);
  int* outer = A.outerIndexPtr();
  outer[0] = 0;
  for (Index p = 0; p < np; ++p)
    for (int a = 0; a < 6; ++a)
      outer[6 * p + a + 1] = outer[6 * p + a] + 6 * static_cast<int>(neighbours[p].size());
  const Index nnz = outer[6 * np];
  A.resizeNonZeros(nnz);
  int* inner = A.innerIndexPtr();
  for (Index p = 0; p < np; ++p)
    for (int a = 0; a < 6; ++a) {
      int k = outer[6 * p + a];
      for (const Index q : neighbours[p])
        for (int r = 0; r < 6; ++r) inner[k++] = static_cast<int>(6 * q + r);
    }
  double* va = A.valuePtr();
  std::fill(va, va + nnz, 0.0);
  out.flexural = A; // same pattern, zeros
  double* vb = out.flexural.valuePtr();
  // Position of block (row sphere q, column sphere p) in p's column block.
  const auto slot = [&](Index p, Index q) {
    const auto& n = neighbours[p];
    return static_cast<int>(std::lower_bound(n.begin(), n.end(), q) - n.begin());
  };

  // Tangents in parallel (the kernel's automatic differentiation is the cost), in chunks
  // scattered serially in beam order: the sums are the same for any thread count.
  constexpr Index chunk = 2048;
  std::vector<UnitBeamTangents> tangents(static_cast<std::size_t>(std::min(chunk, nb)));
  std::string error;
  for (Index first = 0; first < nb; first += chunk) {
    const Index count = std::min(chunk, nb - first);
#pragma omp parallel for schedule(static)
    for (Index k = 0; k < count; ++k) {
      const Index b = first + k, i = pairs(b, 0), j = pairs(b, 1);
      try {
        tangents[k] = unit_beam_tangents(position.row(i).transpose(), position.row(j).transpose(),
                                         radius[i], radius[j], nu_mu);
      } catch (const InputError& e) {
#pragma omp critical(fdem_network_stiffness_error)
        if (error.empty())
          error = cat("network stiffness: bond ", b, " = (", i, ", ", j, "): ", e.what());
      }
    }
    if (!error.empty()) throw InputError(error);
    for (Index k = 0; k < count; ++k) {
      const Index b = first + k;
      const Index ends[2] = {pairs(b, 0), pairs(b, 1)};
      for (int cb = 0; cb < 2; ++cb) {
        const Index p = ends[cb];
        for (int rb = 0; rb < 2; ++rb) {
          const int offset = 6 * slot(p, ends[rb]);
          for (int c = 0; c < 6; ++c) {
            const int start = outer[6 * p + c] + offset;
            for (int r = 0; r < 6; ++r) {
              va[start + r] += tangents[k].axial(6 * rb + r, 6 * cb + c);
              vb[start + r] += tangents[k].flexural(6 * rb + r, 6 * cb + c);
            }
          }
        }
      }
    }
  }
  return out;
}

} // namespace fdem::calibration
