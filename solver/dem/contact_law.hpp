#pragma once
// Contact between unbonded spheres (after breakage, or never bonded): a normal spring,
// linear or Hertz, with a dashpot tuned to a chosen coefficient of restitution e, and
// optional Coulomb friction. One documented signature for the pair law:
//   ContactPairResult ContactModel::pair(const ContactPairInput&) const.
//
// NORMAL. Overlap δ = s − |x_j − x_i| with s the touch distance (r_i + r_j, or less for a
// pair whose beam broke, see DemModel). Repulsion only (no attraction at separation):
//   linear: f_n = max(0, k δ + c δ̇),  c = 2ζ √(k m*),                energy ½ k δ²
//   Hertz:  f_n = max(0, k_h δ^{3/2} + c δ̇), c = 2ζ √(k_h m*) δ^{1/4}, energy (2/5) k_h δ^{5/2},
//           k_h = (4/3) E* √R*, E* = E / (2(1 − ν²)), R* = r_i r_j/(r_i + r_j),
// m* = m_i m_j/(m_i + m_j). In both laws e depends on ζ alone (not on the impact speed), and
// ζ(e) is found once by integrating the dimensionless impact s'' = −max(0, s^p + 2ζ s^q s')
// (p = 1, q = 0 linear; p = 3/2, q = 1/4 Hertz) and inverting it (regula falsi), so the clamp to
// repulsion is part of the calibration and the set e is what a collision gives.
//
// FRICTION (μ > 0). Coulomb, regularised without history: the tangential force opposes the
// tangential slip velocity v_t at the contact point, |f_t| = μ f_n min(1, |v_t| / v_reg), with
// v_reg = μ f_n Δt (1/m_i + a_i²/I_i + 1/m_j + a_j²/I_j) the slip speed the full Coulomb force
// removes in one step; this keeps the explicit update from reversing the slip (stable), at
// the cost of no static stick. Friction is purely dissipative.
//
// The contact point sits on the centre line at a_i = |d| r_i/(r_i + r_j) from x_i.

#include "shared/geometry/types.hpp"

#include <string>
#include <string_view>

namespace fdem {

struct ContactLaw {
  enum class Normal { linear, hertz };
  Normal normal = Normal::linear;
  double stiffness = 0.0;   // linear k (N/m), > 0
  double young = 0.0;       // Hertz: E of the spheres (Pa), > 0
  double poisson = 0.3;     // Hertz: ν of the spheres, in (−1, 0.5)
  double restitution = 1.0; // e in [0.01, 1]
  double friction = 0.0;    // Coulomb μ ≥ 0

  static ContactLaw linear(double stiffness, double restitution, double friction = 0.0);
  static ContactLaw hertz(double young, double poisson, double restitution, double friction = 0.0);
  // "linear" or "hertz"; throws InputError otherwise.
  static Normal normal_from_name(std::string_view name);
  // Throws InputError naming the bad parameter and its allowed range.
  void validate() const;
  std::string describe() const;
};

// Restitution of one normal impact for dashpot ratio ζ ≥ 0 (dimensionless integration).
double restitution_for_damping_ratio(ContactLaw::Normal normal, double zeta);
// Its inverse; e in [0.01, 1].
double damping_ratio_for_restitution(ContactLaw::Normal normal, double restitution);

struct ContactPairInput {
  Vec3 x_i, x_j, v_i, v_j, w_i, w_j; // positions, velocities, angular velocities
  double r_i = 0, r_j = 0;           // radii
  double m_i = 0, m_j = 0;           // masses
  double inertia_i = 0, inertia_j = 0;
  double touch_distance = 0; // centre distance at which the spheres start to touch
  double dt = 0;             // time step (friction regularisation)
};

struct ContactPairResult {
  bool touching = false;
  Vec3 force_i = Vec3::Zero();             // total force on i; on j it is −force_i
  Vec3 torque_i = Vec3::Zero();            // on i (friction only)
  Vec3 torque_j = Vec3::Zero();            // on j
  Vec3 dissipative_force_i = Vec3::Zero(); // the damping + friction part of force_i
  double overlap = 0.0;                    // δ
  double normal_force = 0.0;               // f_n ≥ 0
  double energy = 0.0;                     // elastic energy of the overlap
};

// A contact law with its ζ resolved.
class ContactModel {
public:
  ContactModel() = default;
  explicit ContactModel(const ContactLaw& law);
  const ContactLaw& law() const { return law_; }
  double damping_ratio() const { return zeta_; }
  // Normal stiffness used for stability estimates: k (linear), or the Hertz tangent
  // 1.5 k_h √δ at δ = overlap for a pair with effective radius r_eff.
  double normal_stiffness(double r_eff, double overlap) const;
  ContactPairResult pair(const ContactPairInput& in) const;

private:
  ContactLaw law_;
  double zeta_ = 0.0;
  double e_star_ = 0.0; // Hertz E*
};

} // namespace fdem
