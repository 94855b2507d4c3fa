#include "solver/fem/element_kernels.hpp"

#include "shared/mesh/volume_mesh.hpp"
#include "solver/fem/shape_functions.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

// The force kernels are the hot loop: on x86-64 Linux they are also compiled
// for x86-64-v3 (AVX2) and the best version is picked at load time (ifunc).
// Measured 1.5–1.9× faster than the x86-64-v2 baseline, with bitwise the same
// results (no FMA contraction in ISO C++ mode, no reassociation).
#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__)
#define FDEM_KERNEL_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define FDEM_KERNEL_CLONES
#endif

namespace fdem {

namespace {

constexpr double gauss_coordinate = 0.57735026918962576451; // 1/√3

struct H8Tables {
  std::array<std::array<double, 8>, 8> shape{};                 // [a][g]
  std::array<std::array<std::array<double, 8>, 3>, 8> dshape{}; // [a][k][g]
  H8Tables() {
    for (int g = 0; g < 8; ++g) {
      std::array<double, 3> p;
      for (int k = 0; k < 3; ++k) p[k] = gauss_coordinate * h8_reference_nodes[g][k];
      std::array<double, 8> n;
      std::array<std::array<double, 3>, 8> dn;
      h8_shape(p, n);
      h8_shape_derivatives(p, dn);
      for (int a = 0; a < 8; ++a) {
        shape[a][g] = n[a];
        for (int k = 0; k < 3; ++k) dshape[a][k][g] = dn[a][k];
      }
    }
  }
};

const H8Tables& h8_tables() {
  static const H8Tables tables;
  return tables;
}

// Inverse and determinant of a 3×3 matrix m[i][k].
double invert3(const double m[3][3], double inv[3][3]) {
  const double c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
  const double c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
  const double c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
  const double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
  const double r = 1.0 / det;
  inv[0][0] = c00 * r;
  inv[1][0] = c01 * r;
  inv[2][0] = c02 * r;
  inv[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * r;
  inv[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * r;
  inv[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * r;
  inv[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * r;
  inv[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * r;
  inv[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * r;
  return det;
}

// Displacement gradient H[i][j][g] = ∂u_i/∂x_j at the 8 Gauss points.
inline void h8_displacement_gradient(const H8Geometry& geo, const double u[8][3],
                                     double H[3][3][8]) {
  const auto& D = h8_tables().dshape;
  double G[3][3][8] = {}; // ∂u_i/∂ξ_k
  for (int a = 0; a < 8; ++a)
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k)
        for (int g = 0; g < 8; ++g) G[i][k][g] += u[a][i] * D[a][k][g];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int g = 0; g < 8; ++g)
        H[i][j][g] = G[i][0][g] * geo.inv_jacobian[0][j][g] +
                     G[i][1][g] * geo.inv_jacobian[1][j][g] +
                     G[i][2][g] * geo.inv_jacobian[2][j][g];
}

// Face area |½ d₁ × d₂| of the quad (or triangle when c = d) a-b-c-d.
double quad_area(const double x[][3], int a, int b, int c, int d) {
  double d1[3], d2[3];
  for (int i = 0; i < 3; ++i) {
    d1[i] = x[c][i] - x[a][i];
    d2[i] = x[d][i] - x[b][i];
  }
  const double n0 = d1[1] * d2[2] - d1[2] * d2[1];
  const double n1 = d1[2] * d2[0] - d1[0] * d2[2];
  const double n2 = d1[0] * d2[1] - d1[1] * d2[0];
  return 0.5 * std::sqrt(n0 * n0 + n1 * n1 + n2 * n2);
}

} // namespace

const std::array<std::array<double, 8>, 8>& h8_shape_at_gauss() {
  return h8_tables().shape;
}
const std::array<std::array<std::array<double, 8>, 3>, 8>& h8_dshape_at_gauss() {
  return h8_tables().dshape;
}

double h8_geometry(const double x[8][3], H8Geometry& geo) {
  const auto& D = h8_tables().dshape;
  double min_det = INFINITY;
  for (int g = 0; g < 8; ++g) {
    double J[3][3] = {}; // ∂x_i/∂ξ_k
    for (int a = 0; a < 8; ++a)
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) J[i][k] += x[a][i] * D[a][k][g];
    double inv[3][3];
    const double det = invert3(J, inv);
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) geo.inv_jacobian[k][j][g] = inv[k][j];
    geo.weight[g] = det;
    min_det = std::min(min_det, det);
  }
  return min_det;
}

double t4_geometry(const double x[4][3], T4Geometry& geo) {
  double J[3][3]; // ∂x_i/∂ξ_k, columns x_k+1 − x_0
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) J[i][k] = x[k + 1][i] - x[0][i];
  double inv[3][3];
  const double det = invert3(J, inv);
  // ∂N_a/∂x_j = Σ_k ∂N_a/∂ξ_k ∂ξ_k/∂x_j with the constant ∂N_a/∂ξ of t4_shape_derivatives,
  // ∂N_0/∂ξ = (−1,−1,−1), ∂N_a/∂ξ_k = δ_(a−1)k, contracted by hand: the general sum would add
  // 0 · ∂ξ_k/∂x_j terms, which turn a −0 into +0 and an infinite entry of a degenerate
  // element's inverse into NaN.
  for (int j = 0; j < 3; ++j) {
    geo.grad[1][j] = inv[0][j];
    geo.grad[2][j] = inv[1][j];
    geo.grad[3][j] = inv[2][j];
    geo.grad[0][j] = -(inv[0][j] + inv[1][j] + inv[2][j]);
  }
  geo.volume = det / 6.0;
  return geo.volume;
}

FDEM_KERNEL_CLONES void h8_internal_force(const H8Geometry& geo, const double u[8][3],
                                          double lambda, double mu, double f[8][3]) {
  const auto& D = h8_tables().dshape;
  double H[3][3][8];
  h8_displacement_gradient(geo, u, H);
  // P = w det J · σ J⁻ᵀ, so that f_a = Σ_g P dN_a/dξ.
  double P[3][3][8];
  for (int g = 0; g < 8; ++g) {
    const double tr = H[0][0][g] + H[1][1][g] + H[2][2][g];
    double s[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) s[i][j] = mu * (H[i][j][g] + H[j][i][g]);
    for (int i = 0; i < 3; ++i) s[i][i] += lambda * tr;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k)
        P[i][k][g] = geo.weight[g] *
                     (s[i][0] * geo.inv_jacobian[k][0][g] + s[i][1] * geo.inv_jacobian[k][1][g] +
                      s[i][2] * geo.inv_jacobian[k][2][g]);
  }
  for (int a = 0; a < 8; ++a)
    for (int i = 0; i < 3; ++i) {
      double acc = 0.0;
      for (int k = 0; k < 3; ++k)
        for (int g = 0; g < 8; ++g) acc += P[i][k][g] * D[a][k][g];
      f[a][i] = acc;
    }
}

FDEM_KERNEL_CLONES void t4_internal_force(const T4Geometry& geo, const double u[4][3],
                                          double lambda, double mu, double f[4][3]) {
  double H[3][3] = {};
  for (int a = 0; a < 4; ++a)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) H[i][j] += u[a][i] * geo.grad[a][j];
  const double tr = H[0][0] + H[1][1] + H[2][2];
  double s[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s[i][j] = geo.volume * mu * (H[i][j] + H[j][i]);
  for (int i = 0; i < 3; ++i) s[i][i] += geo.volume * lambda * tr;
  for (int a = 0; a < 4; ++a)
    for (int i = 0; i < 3; ++i)
      f[a][i] = s[i][0] * geo.grad[a][0] + s[i][1] * geo.grad[a][1] + s[i][2] * geo.grad[a][2];
}

namespace {
void strain_stress_from_gradient(const double H[3][3], double lambda, double mu, double e[6],
                                 double s[6]) {
  e[0] = H[0][0];
  e[1] = H[1][1];
  e[2] = H[2][2];
  e[3] = 0.5 * (H[1][2] + H[2][1]);
  e[4] = 0.5 * (H[0][2] + H[2][0]);
  e[5] = 0.5 * (H[0][1] + H[1][0]);
  const double tr = e[0] + e[1] + e[2];
  for (int c = 0; c < 6; ++c) s[c] = 2.0 * mu * e[c];
  for (int c = 0; c < 3; ++c) s[c] += lambda * tr;
}
} // namespace

void h8_gauss_strain_stress(const H8Geometry& geo, const double u[8][3], double lambda, double mu,
                            double strain[8][6], double stress[8][6]) {
  double H[3][3][8];
  h8_displacement_gradient(geo, u, H);
  for (int g = 0; g < 8; ++g) {
    double Hg[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Hg[i][j] = H[i][j][g];
    strain_stress_from_gradient(Hg, lambda, mu, strain[g], stress[g]);
  }
}

void t4_strain_stress(const T4Geometry& geo, const double u[4][3], double lambda, double mu,
                      double strain[6], double stress[6]) {
  double H[3][3] = {};
  for (int a = 0; a < 4; ++a)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) H[i][j] += u[a][i] * geo.grad[a][j];
  strain_stress_from_gradient(H, lambda, mu, strain, stress);
}

void h8_lumped_mass(const H8Geometry& geo, double density, double m[8]) {
  const auto& N = h8_tables().shape;
  for (int a = 0; a < 8; ++a) {
    double acc = 0.0;
    for (int g = 0; g < 8; ++g) acc += N[a][g] * geo.weight[g];
    m[a] = density * acc;
  }
}

void t4_lumped_mass(const T4Geometry& geo, double density, double m[4]) {
  for (int a = 0; a < 4; ++a) m[a] = 0.25 * density * geo.volume;
}

double h8_volume(const H8Geometry& geo) {
  double v = 0.0;
  for (int g = 0; g < 8; ++g) v += geo.weight[g];
  return v;
}

double h8_characteristic_length(const double x[8][3], double volume) {
  double a_max = 0.0;
  for (const auto& f : h8_faces) a_max = std::max(a_max, quad_area(x, f[0], f[1], f[2], f[3]));
  return volume / a_max;
}

double t4_characteristic_length(const double x[4][3], double volume) {
  double a_max = 0.0;
  for (const auto& f : t4_faces) a_max = std::max(a_max, quad_area(x, f[0], f[1], f[2], f[0]));
  return 3.0 * volume / a_max;
}

namespace {
template <int NPE, class Geometry, class Kernel>
double max_frequency(const Geometry& g, const double m[NPE], double lambda, double mu,
                     const Kernel& kernel) {
  constexpr int nd = 3 * NPE;
  Eigen::Matrix<double, nd, nd> k;
  for (int j = 0; j < nd; ++j) {
    double u[NPE][3] = {};
    double f[NPE][3];
    u[j / 3][j % 3] = 1.0;
    kernel(g, u, lambda, mu, f);
    for (int i = 0; i < nd; ++i) k(i, j) = f[i / 3][i % 3] / std::sqrt(m[i / 3] * m[j / 3]);
  }
  const Eigen::Matrix<double, nd, nd> sym = 0.5 * (k + k.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, nd, nd>> es(sym, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, es.eigenvalues().maxCoeff()));
}
} // namespace

double h8_max_frequency(const H8Geometry& g, const double m[8], double lambda, double mu) {
  return max_frequency<8>(g, m, lambda, mu, h8_internal_force);
}

double t4_max_frequency(const T4Geometry& g, const double m[4], double lambda, double mu) {
  return max_frequency<4>(g, m, lambda, mu, t4_internal_force);
}

double max_principal(const double v[6]) {
  Eigen::Matrix3d t;
  t << v[0], v[5], v[4], v[5], v[1], v[3], v[4], v[3], v[2];
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(t, Eigen::EigenvaluesOnly);
  return es.eigenvalues().maxCoeff();
}

double energy_density(const double e[6], const double s[6]) {
  return 0.5 * (e[0] * s[0] + e[1] * s[1] + e[2] * s[2]) +
         (e[3] * s[3] + e[4] * s[4] + e[5] * s[5]);
}

} // namespace fdem
