#pragma once
// Small bonded DE sets built in code for the DEM tests: a straight chain and a (jittered)
// simple-cubic lattice with face bonds and, optionally, random face-diagonal bonds.

#include "shared/geometry/types.hpp"
#include "solver/dem/dem_model.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cstdint>
#include <random>
#include <vector>

namespace fdem::test {

// Steel-like micro parameters on millimetre spheres; contact and breakage off unless a
// test asks for them.
inline DemParameters default_parameters() {
  DemParameters p;
  p.density = 7800.0;
  p.beam = BeamMaterial{2.0e11, 0.3, 0.5};
  p.contact = false;
  return p;
}

struct Lattice {
  MatX3d position;
  Eigen::VectorXd radius;
  MatX2i pairs;
  std::vector<std::uint8_t> on_boundary;
};

// n+1 spheres of radius r along +x, touching (spacing 2r), bonded in sequence.
inline Lattice chain(Index num_beams, double r) {
  Lattice l;
  const Index n = num_beams + 1;
  l.position = MatX3d::Zero(n, 3);
  l.radius = Eigen::VectorXd::Constant(n, r);
  l.pairs.resize(num_beams, 2);
  for (Index k = 0; k < n; ++k) l.position(k, 0) = 2.0 * r * static_cast<double>(k);
  for (Index k = 0; k < num_beams; ++k) l.pairs.row(k) << k, k + 1;
  l.on_boundary.assign(n, 0);
  l.on_boundary.front() = l.on_boundary.back() = 1;
  return l;
}

// nx × ny × nz spheres of radius a/2 on a cubic grid of spacing a, each coordinate
// jittered uniformly by ±jitter·a; face neighbours bonded, and each face diagonal bonded
// with probability diagonal_probability.
inline Lattice cubic(Index nx, Index ny, Index nz, double a, double jitter,
                     double diagonal_probability, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), coin(0.0, 1.0);
  Lattice l;
  const Index n = nx * ny * nz;
  auto id = [&](Index i, Index j, Index k) { return (k * ny + j) * nx + i; };
  l.position.resize(n, 3);
  l.radius = Eigen::VectorXd::Constant(n, 0.5 * a * (1.0 - 2.0 * jitter));
  l.on_boundary.assign(n, 0);
  for (Index k = 0; k < nz; ++k)
    for (Index j = 0; j < ny; ++j)
      for (Index i = 0; i < nx; ++i) {
        const Index p = id(i, j, k);
        l.position.row(p) << a * (static_cast<double>(i) + jitter * u(rng)),
            a * (static_cast<double>(j) + jitter * u(rng)),
            a * (static_cast<double>(k) + jitter * u(rng));
        l.on_boundary[p] =
            (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) ? 1 : 0;
      }
  std::vector<std::array<Index, 2>> bonds;
  auto bond = [&](Index p, Index q) { bonds.push_back({std::min(p, q), std::max(p, q)}); };
  for (Index k = 0; k < nz; ++k)
    for (Index j = 0; j < ny; ++j)
      for (Index i = 0; i < nx; ++i) {
        const Index p = id(i, j, k);
        if (i + 1 < nx) bond(p, id(i + 1, j, k));
        if (j + 1 < ny) bond(p, id(i, j + 1, k));
        if (k + 1 < nz) bond(p, id(i, j, k + 1));
        if (i + 1 < nx && j + 1 < ny && coin(rng) < diagonal_probability)
          bond(p, id(i + 1, j + 1, k));
        if (i + 1 < nx && k + 1 < nz && coin(rng) < diagonal_probability)
          bond(p, id(i + 1, j, k + 1));
        if (j + 1 < ny && k + 1 < nz && coin(rng) < diagonal_probability)
          bond(p, id(i, j + 1, k + 1));
      }
  l.pairs.resize(static_cast<Index>(bonds.size()), 2);
  for (Index b = 0; b < l.pairs.rows(); ++b) l.pairs.row(b) << bonds[b][0], bonds[b][1];
  return l;
}

// A lattice's beams as a remeshing event lists them when DEs first_new… are added: the
// beams among the old DEs first (`old_pairs`, in order), then the others (`all_pairs` holds
// both).
struct GrownPairs {
  MatX2i old_pairs, all_pairs;
};

inline GrownPairs old_beams_first(const MatX2i& pairs, Index first_new) {
  std::vector<std::array<Index, 2>> old_beams, new_beams;
  for (Index b = 0; b < pairs.rows(); ++b)
    (pairs(b, 1) < first_new ? old_beams : new_beams).push_back({pairs(b, 0), pairs(b, 1)});
  GrownPairs g{MatX2i(static_cast<Index>(old_beams.size()), 2), MatX2i(pairs.rows(), 2)};
  for (std::size_t b = 0; b < old_beams.size(); ++b) {
    g.all_pairs.row(static_cast<Index>(b)) << old_beams[b][0], old_beams[b][1];
    g.old_pairs.row(static_cast<Index>(b)) << old_beams[b][0], old_beams[b][1];
  }
  for (std::size_t b = 0; b < new_beams.size(); ++b)
    g.all_pairs.row(static_cast<Index>(old_beams.size() + b)) << new_beams[b][0], new_beams[b][1];
  return g;
}

} // namespace fdem::test
