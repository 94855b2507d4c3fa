#pragma once
// The cohesive Euler–Bernoulli beam between two discrete elements (paper sec. 2.2.2,
// eq. 10 and Figure 1; André et al. 2012), co-rotational, as one kernel that gives both
// the dynamic force/torque and the 12×12 tangent stiffness the calibrator assembles.
//
// SECTION: r_b = r_μ (r_i + r_j)/2, S = π r_b², I = π r_b⁴/4, I_O = 2I,
// G = E_μ / (2(1 + ν_μ)); l_μ is the centre distance at bonding.
//
// KINEMATICS. At bonding the beam gets one world triad: the axis X0 = (x_j − x_i)/l_μ and a
// perpendicular Y0. Each DE stores both in its own body frame (BeamEnds), so that at time t
// the DE's orientation q carries them to the current end normal N = q·axis and end
// perpendicular P = q·perp (Figure 1b: N_1, N_2 are the section normals X_1, X_2). With
// the current chord X = d/l, d = x_j − x_i, the deformation measures are
//   u   = l − l_μ                             elongation
//   β_k = X × N_k          (k = i, j)          bending rotation of end k relative to the
//                                              chord, a vector ⊥ X of length sin(X, N_k):
//                                              the rotation that takes X onto N_k
//   τ   = ½ (Q_i·P_j − P_i·Q_j),  Q = N × P    relative twist of the two end triads
//                                              (sin of the twist angle about the end normals)
// All three are built from relative quantities only, so any rigid motion of any size gives
// u = 0, β = 0, τ = 0 and hence exactly zero force and torque. For small rotations β_k is
// the end rotation minus the chord rotation (θ_ky, θ_kz of eq. 10) and τ = θ_jx − θ_ix.
//
// LAW. The beam stores the Euler–Bernoulli end-loaded energy (circular section, I_y = I_z,
// so bending needs no Y/Z axes of its own):
//   E = ½ (ES/l_μ) u² + (2EI/l_μ)(|β_i|² + β_i·β_j + |β_j|²) + ½ (G I_O/l_μ) τ²
// and forces/torques are its exact gradient (δω a spatial rotation increment):
//   F_i = −∂E/∂x_i = N X + (I − X Xᵀ)(N_i × m_i + N_j × m_j)/l,  F_j = −F_i,
//   T_i = −N_i × (m_i × X) − t g,   T_j = −N_j × (m_j × X) + t g,
// with N = (ES/l_μ) u, m_i = (2EI/l_μ)(2β_i + β_j), m_j = (2EI/l_μ)(2β_j + β_i),
// t = (G I_O/l_μ) τ, g = ½(Q_i × P_j − P_i × Q_j). Being a gradient of an objective energy,
// the kernel conserves energy (with the central-difference scheme), and linear and angular
// momentum exactly (F_i + F_j = 0 and T_i + T_j + x_i×F_i + x_j×F_j = 0 identically).
// Cost: cross and dot products, one square root, no trigonometry.
//
// SIGNS OF EQ. 10. Linearised, the kernel is the textbook 12-dof frame element (Przemieniecki;
// Bathe), reaction of the beam on the DEs = −K·d, with right-handed end rotations θ_k about the
// local axes (X, Y, Z):
//   F_i = +ES Δl/l X − (6EI/l²)(θ_iz + θ_jz) Y + (6EI/l²)(θ_iy + θ_jy) Z,    F_j = −F_i,
//   T_i = +(G I_O/l)(θ_jx − θ_ix) X − (2EI/l)(2θ_iy + θ_jy) Y − (2EI/l)(2θ_iz + θ_jz) Z,
//   T_j = −(G I_O/l)(θ_jx − θ_ix) X − (2EI/l)(θ_iy + 2θ_jy) Y − (2EI/l)(θ_iz + 2θ_jz) Z.
// The paper's eq. 10 agrees in all X and Y components and in the Z component of F_B/DE2, but
// prints −(6EI/l²)(θ_2y + θ_1y) Z in F_B/DE1 (then F_B/DE1 + F_B/DE2 ≠ 0: linear momentum is not
// conserved) and +(2EI/l)(..)Z in both torques (then the Z moments do not balance the Y shear
// forces: angular momentum is not conserved). No single sign convention for θ_y or θ_z repairs
// both, so these are misprints; we use the textbook signs above, which the tests check component by
// component, together with the 12×12 matrix (axial ES/l, torsion G I_O/l, bending 12EI/l³, 6EI/l²,
// 4EI/l, 2EI/l). The paper's θ_2 = −(X, X_2) fits an end-2 normal drawn pointing back along
// the beam (Figure 1 is not in our copy of the text); here both normals point from i to j at
// bonding, so θ_j = +(X, N_j) and both ends use the same right-handed convention.
//
// DATA LAYOUT. All vectors are world-frame Eigen 3-vectors except BeamEnds (body frames).
// Dof order of the 12×12 tangent: (u_i, θ_i, u_j, θ_j), each a world 3-vector; θ is a
// spatial rotation increment, q → exp(θ)·q.

#include "shared/geometry/types.hpp"

#include <Eigen/Core>

#include <cmath>

namespace fdem {

// Micro parameters shared by all beams of a DE domain, as `calibrate` fits them
// (docs/calibration.md).
struct BeamMaterial {
  double young = 0.0;        // E_μ (Pa), > 0
  double poisson = 0.0;      // ν_μ, in (−1, 0.5)
  double radius_ratio = 0.0; // r_μ (dimensionless), > 0
};

struct BeamSection {
  double length = 0.0;  // l_μ (m)
  double radius = 0.0;  // r_b = r_μ (r_i + r_j)/2 (m)
  double area = 0.0;    // S = π r_b²
  double inertia = 0.0; // I = π r_b⁴/4, about Y and Z
  double polar = 0.0;   // I_O = 2I
  double young = 0.0;   // E_μ
  double shear = 0.0;   // G = E_μ/(2(1+ν_μ))
};

// Throws InputError for a non-positive length or radius or a material out of range.
BeamSection make_beam_section(const BeamMaterial& material, double radius_i, double radius_j,
                              double length);

// The three stiffnesses the kernel needs, per beam.
struct BeamStiffness {
  double length = 0.0;  // l_μ
  double axial = 0.0;   // E S / l_μ        (N/m)
  double bending = 0.0; // 2 E I / l_μ      (N m/rad)
  double torsion = 0.0; // G I_O / l_μ      (N m/rad)
};

BeamStiffness beam_stiffness(const BeamSection& section);

// The bonding triad (axis X0, perpendicular Y0) in each DE's body frame.
struct BeamEnds {
  Vec3 axis_i, perp_i; // in DE i's body frame
  Vec3 axis_j, perp_j; // in DE j's body frame
};

// Bond two DEs in their current configuration: that configuration is the beam's
// relaxed state. Y0 is X0 × (the coordinate axis least aligned with X0), normalised.
BeamEnds bond_beam(const Vec3& x_i, const Quat& q_i, const Vec3& x_j, const Quat& q_j);

template <class T>
using Vec3T = Eigen::Matrix<T, 3, 1>;

template <class T>
struct BeamResponseT {
  Vec3T<T> force_i;  // force of the beam on DE i; on DE j it is −force_i
  Vec3T<T> torque_i; // torque of the beam on DE i
  Vec3T<T> torque_j; // torque of the beam on DE j
  Vec3T<T> moment_i; // bending moment m_i at end i (⊥ X); |m_i| is what failure reads
  Vec3T<T> moment_j;
  T elongation;   // u = l − l_μ
  T axial_force;  // N = (ES/l_μ) u, tension > 0
  T twist_moment; // t = (G I_O/l_μ) τ
  T energy;       // elastic energy E
};

using BeamResponse = BeamResponseT<double>;

// The kernel, on world-frame inputs: d = x_j − x_i, and the end normals and perpendiculars
// N_i = q_i·axis_i, P_i = q_i·perp_i, N_j, P_j. T is double for dynamics and an automatic
// differentiation scalar for the tangent (beam_kernel.cpp). Forced inline: it is the solver's
// hot loop, and a call returning this struct by value costs ~10 % there.
#if defined(__GNUC__)
#define FDEM_BEAM_INLINE [[gnu::always_inline]] inline
#else
#define FDEM_BEAM_INLINE inline
#endif
template <class T>
FDEM_BEAM_INLINE BeamResponseT<T> beam_response_world(const BeamStiffness& k, const Vec3T<T>& d,
                                                      const Vec3T<T>& n_i, const Vec3T<T>& p_i,
                                                      const Vec3T<T>& n_j, const Vec3T<T>& p_j) {
  using std::sqrt;
  const T half(0.5), two(2.0);
  const T ka(k.axial), kb(k.bending), kt(k.torsion), l0(k.length);

  const T l = sqrt(d.squaredNorm());
  const Vec3T<T> x = d / l;
  const Vec3T<T> q_i = n_i.cross(p_i);
  const Vec3T<T> q_j = n_j.cross(p_j);
  const Vec3T<T> beta_i = x.cross(n_i);
  const Vec3T<T> beta_j = x.cross(n_j);
  const T tau = half * (q_i.dot(p_j) - p_i.dot(q_j));
  const T u = l - l0;

  BeamResponseT<T> r;
  r.elongation = u;
  r.axial_force = ka * u;
  r.moment_i = kb * (two * beta_i + beta_j);
  r.moment_j = kb * (two * beta_j + beta_i);
  r.twist_moment = kt * tau;

  const Vec3T<T> s = n_i.cross(r.moment_i) + n_j.cross(r.moment_j);
  const Vec3T<T> s_perp = s - x * x.dot(s);
  r.force_i = r.axial_force * x + s_perp / l;
  const Vec3T<T> g = half * (q_i.cross(p_j) - p_i.cross(q_j));
  r.torque_i = -n_i.cross(r.moment_i.cross(x)) - r.twist_moment * g;
  r.torque_j = -n_j.cross(r.moment_j.cross(x)) + r.twist_moment * g;
  r.energy = half * (r.axial_force * u + beta_i.dot(r.moment_i) + beta_j.dot(r.moment_j) +
                     r.twist_moment * tau);
  return r;
}

// Convenience form on positions and orientations (v_world = q · v_body).
BeamResponse beam_response(const BeamStiffness& k, const BeamEnds& ends, const Vec3& x_i,
                           const Quat& q_i, const Vec3& x_j, const Quat& q_j);

using Matrix12d = Eigen::Matrix<double, 12, 12>;

// Tangent stiffness K = ∂r/∂a at the given configuration, where r = (−F_i, −T_i, −F_j, −T_j)
// is the beam's internal (resisting) force and a = (u_i, θ_i, u_j, θ_j) the dofs, θ a
// spatial rotation increment. Exact derivative of beam_response_world (forward-mode
// automatic differentiation of the same template), so the calibrator's static stiffness and
// the solver's dynamic forces cannot disagree. Symmetric at the relaxed state, where it is
// the textbook frame element; at a loaded state it includes the geometric terms.
Matrix12d beam_tangent(const BeamStiffness& k, const BeamEnds& ends, const Vec3& x_i,
                       const Quat& q_i, const Vec3& x_j, const Quat& q_j);

// Tangent at a relaxed state (u = 0, β = 0, τ = 0) of a beam along d = x_j − x_i, where
// the geometric terms vanish: the textbook frame element along d, in closed form
// (beam_tangent gives the same to round-off at 20× the cost).
Matrix12d beam_reference_tangent(const BeamStiffness& k, const Vec3& d);

} // namespace fdem
