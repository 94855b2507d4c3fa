#pragma once
// Element kernels of the linear-elastic FE part: reference geometry, internal
// forces (eq. 9, f_int = ∫ Bᵀσ dV), Gauss-point strain and stress, lumped mass
// and the characteristic length of the critical step. They know nothing of the
// mesh, the assembly or the integrator (fem_model.hpp, central_difference.hpp).
//
// Small strain: ε = ½(∇u + ∇uᵀ), σ = λ tr(ε) I + 2μ ε, integrated over the
// reference volume (the paper's current V_e equals it to first order).
//
// DATA LAYOUT (every array is plain row-major C):
//   x[a][i], u[a][i], f[a][i]   node a (Gmsh/VTK order, volume_mesh.hpp), component i
//   strain[g][6], stress[g][6]  Voigt order xx, yy, zz, yz, xz, xy with *tensor*
//                               shear components (ε_yz, not γ_yz = 2ε_yz)
// H8: 2×2×2 Gauss rule, points (ξ,η,ζ)_g = h8_reference_nodes[g] / √3 (so
//     Gauss point g is the one nearest node g), weights 1.
// T4: constant strain, one point (the centroid), weight V.

#include <array>

namespace fdem {

inline constexpr int h8_gauss_points = 8;
inline constexpr int t4_gauss_points = 1;

// Reference geometry of one H8, computed once (small strain: it never changes).
// Gauss point innermost so that the kernels vectorise over the 8 points.
struct H8Geometry {
  double inv_jacobian[3][3][8]; // [k][j][g] = ∂ξ_k/∂x_j at Gauss point g
  double weight[8];             // w_g · det J_g
};

struct T4Geometry {
  double grad[4][3]; // ∂N_a/∂x_j (constant)
  double volume;
};

// Shape functions and their reference derivatives at the H8 Gauss points:
// h8_shape_at_gauss()[a][g] = N_a(ξ_g), h8_dshape_at_gauss()[a][k][g] = ∂N_a/∂ξ_k(ξ_g).
const std::array<std::array<double, 8>, 8>& h8_shape_at_gauss();
const std::array<std::array<std::array<double, 8>, 3>, 8>& h8_dshape_at_gauss();

// Fills g from node coordinates and returns the smallest det J over the Gauss
// points (≤ 0 means inverted or degenerate; the caller decides what to throw).
double h8_geometry(const double x[8][3], H8Geometry& g);
double t4_geometry(const double x[4][3], T4Geometry& g); // returns the signed volume

// Internal nodal forces f = Σ_g w_g det J_g Bᵀσ (eq. 9); overwrites f.
void h8_internal_force(const H8Geometry& g, const double u[8][3], double lambda, double mu,
                       double f[8][3]);
void t4_internal_force(const T4Geometry& g, const double u[4][3], double lambda, double mu,
                       double f[4][3]);

// Strain and stress at each Gauss point.
void h8_gauss_strain_stress(const H8Geometry& g, const double u[8][3], double lambda, double mu,
                            double strain[8][6], double stress[8][6]);
void t4_strain_stress(const T4Geometry& g, const double u[4][3], double lambda, double mu,
                      double strain[6], double stress[6]);

// Row-sum lumped mass m_a = ρ ∫ N_a dV (T4: ρV/4); sums to ρV exactly.
void h8_lumped_mass(const H8Geometry& g, double density, double m[8]);
void t4_lumped_mass(const T4Geometry& g, double density, double m[4]);

double h8_volume(const H8Geometry& g);

// Characteristic length L_e of the classic step estimate L_e / c_d
// (wave_speed_time_step in fem_model.hpp; not a stability bound for these
// fully integrated elements, see there):
// H8: V / (largest face area), the distance between opposite faces of a brick;
// T4: the smallest altitude, 3V / (largest face area).
// Face areas: |½ d₁ × d₂| with d the face diagonals (exact for planar quads).
double h8_characteristic_length(const double x[8][3], double volume);
double t4_characteristic_length(const double x[4][3], double volume);

// Highest natural frequency ω_e [rad/s] of the free element with its lumped
// masses m: √λ_max(K_e, M_e), from the 24×24 (12×12) element stiffness built
// column by column with the force kernel. By the element eigenvalue inequality
// (uᵀKu = Σ u_eᵀK_e u_e ≤ max_e λ_e Σ u_eᵀM_e u_e) the assembled lumped-mass
// mesh, with any subset of elements and any constraints, has ω_max ≤ max_e ω_e,
// so Δt = 2 / max_e ω_e is a guaranteed central-difference stability limit.
double h8_max_frequency(const H8Geometry& g, const double m[8], double lambda, double mu);
double t4_max_frequency(const T4Geometry& g, const double m[4], double lambda, double mu);

// Largest eigenvalue of a symmetric tensor in the Voigt order above.
double max_principal(const double voigt[6]);

// ½ σ:ε for tensors in the Voigt order above (shear terms counted twice).
double energy_density(const double strain[6], const double stress[6]);

} // namespace fdem
