#pragma once
// Regular lattices with known macroscopic stiffness, for the calibrator's tests.

#include "shared/geometry/types.hpp"

#include <Eigen/Core>

#include <vector>

namespace fdem::test {

struct Lattice {
  MatX3d position;
  Eigen::VectorXd radius;
  MatX2i pairs;
  Box3 box;
};

// Sites (i, j, k)·s, 0 ≤ i, j < n, 0 ≤ k < m, spheres of radius s/2, box [−s/2, (n − ½)s]
// laterally and [−s/2, (m − ½)s] along z. Bonds along the cube axes, and with
// `diagonals` also the face diagonals (±1, 0, 1) and (0, ±1, 1) of the xz and yz planes.
inline Lattice cubic_lattice(int n, int m, double s, bool diagonals) {
  Lattice l;
  const auto id = [&](int i, int j, int k) { return Index((k * n + j) * n + i); };
  const Index np = Index(n) * n * m;
  l.position.resize(np, 3);
  l.radius = Eigen::VectorXd::Constant(np, 0.5 * s);
  std::vector<Index> pairs;
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        l.position.row(id(i, j, k)) = Vec3(i, j, k).transpose() * s;
        const auto bond = [&](int di, int dj, int dk) {
          const int a = i + di, b = j + dj, c = k + dk;
          if (a < 0 || a >= n || b < 0 || b >= n || c < 0 || c >= m) return;
          pairs.push_back(std::min(id(i, j, k), id(a, b, c)));
          pairs.push_back(std::max(id(i, j, k), id(a, b, c)));
        };
        bond(1, 0, 0), bond(0, 1, 0), bond(0, 0, 1);
        if (diagonals) bond(1, 0, 1), bond(-1, 0, 1), bond(0, 1, 1), bond(0, -1, 1);
      }
  l.pairs.resize(Index(pairs.size() / 2), 2);
  for (Index b = 0; b < l.pairs.rows(); ++b) l.pairs.row(b) << pairs[2 * b], pairs[2 * b + 1];
  l.box.lo = Vec3::Constant(-0.5 * s);
  l.box.hi = Vec3(n - 0.5, n - 0.5, m - 0.5) * s;
  return l;
}

} // namespace fdem::test

namespace fdem::test {

// The cubic lattice with diagonals, every site moved by up to `jitter`·s in each direction
// (deterministic): bonds in all directions and of all lengths, a disordered network that
// is still small and regular enough for fast tests.
inline Lattice jittered_lattice(int n, int m, double s, double jitter, unsigned seed = 1) {
  Lattice l = cubic_lattice(n, m, s, true);
  unsigned state = seed * 2654435761u + 1u;
  const auto uniform = [&state] { // LCG: reproducible on every platform
    state = state * 1664525u + 1013904223u;
    return double(state >> 8) / double(1u << 24) * 2.0 - 1.0;
  };
  for (Index p = 0; p < l.position.rows(); ++p)
    for (int c = 0; c < 3; ++c) l.position(p, c) += jitter * s * uniform();
  for (Index p = 0; p < l.radius.size(); ++p) l.radius[p] *= 1.0 + 0.2 * uniform();
  return l;
}

} // namespace fdem::test
