#include "solver/dem/contact_law.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <cmath>

namespace fdem {

ContactLaw ContactLaw::linear(double stiffness, double restitution, double friction) {
  ContactLaw law;
  law.normal = Normal::linear;
  law.stiffness = stiffness;
  law.restitution = restitution;
  law.friction = friction;
  law.validate();
  return law;
}

ContactLaw ContactLaw::hertz(double young, double poisson, double restitution, double friction) {
  ContactLaw law;
  law.normal = Normal::hertz;
  law.young = young;
  law.poisson = poisson;
  law.restitution = restitution;
  law.friction = friction;
  law.validate();
  return law;
}

ContactLaw::Normal ContactLaw::normal_from_name(std::string_view name) {
  if (name == "linear") return Normal::linear;
  if (name == "hertz") return Normal::hertz;
  throw_input("unknown contact law '", name, "' (allowed: linear, hertz)");
}

void ContactLaw::validate() const {
  if (normal == Normal::linear && (!(stiffness > 0.0) || !std::isfinite(stiffness)))
    throw_input("contact stiffness ", stiffness, " N/m: allowed > 0");
  if (normal == Normal::hertz) {
    if (!(young > 0.0) || !std::isfinite(young))
      throw_input("contact Young's modulus ", young, " Pa: allowed > 0");
    if (!(poisson > -1.0 && poisson < 0.5))
      throw_input("contact Poisson's ratio ", poisson, ": allowed in (-1, 0.5)");
  }
  if (!(restitution >= 0.01 && restitution <= 1.0))
    throw_input("contact restitution ", restitution, ": allowed in [0.01, 1]");
  if (!(friction >= 0.0) || !std::isfinite(friction))
    throw_input("contact friction coefficient ", friction, ": allowed >= 0");
}

std::string ContactLaw::describe() const {
  if (normal == Normal::linear)
    return cat("linear k = ", stiffness, " N/m, e = ", restitution, ", mu = ", friction);
  return cat("hertz E = ", young, " Pa, nu = ", poisson, ", e = ", restitution,
             ", mu = ", friction);
}

namespace {

// s'' = −max(0, s^p + 2ζ s^q s'), s(0) = 0, s'(0) = 1; returns −s' when s returns to 0.
double dimensionless_rebound(ContactLaw::Normal normal, double zeta) {
  const bool hertz = normal == ContactLaw::Normal::hertz;
  auto accel = [&](double s, double v) {
    if (s <= 0.0) return 0.0;
    const double spring = hertz ? s * std::sqrt(s) : s;
    const double damp = 2.0 * zeta * (hertz ? std::sqrt(std::sqrt(s)) : 1.0) * v;
    return -std::max(0.0, spring + damp);
  };
  // The undamped contact lasts π (linear) or ≈ 3.2 (Hertz) time units; RK4 with h = 1e-4
  // resolves e to ~1e-6 despite the kink of the clamp and the δ^{1/4} of Hertz damping.
  const double h = 1e-4;
  double s = 0.0, v = 1.0;
  for (long k = 0; k < 100'000'000; ++k) {
    const double k1s = v, k1v = accel(s, v);
    const double k2s = v + 0.5 * h * k1v, k2v = accel(s + 0.5 * h * k1s, v + 0.5 * h * k1v);
    const double k3s = v + 0.5 * h * k2v, k3v = accel(s + 0.5 * h * k2s, v + 0.5 * h * k2v);
    const double k4s = v + h * k3v, k4v = accel(s + h * k3s, v + h * k3v);
    const double s_new = s + h / 6.0 * (k1s + 2 * k2s + 2 * k3s + k4s);
    const double v_new = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (s_new < 0.0) {
      // Linear interpolation to s = 0 within the last step.
      const double frac = s / (s - s_new);
      return -(v + frac * (v_new - v));
    }
    s = s_new;
    v = v_new;
  }
  return 0.0;
}

} // namespace

double restitution_for_damping_ratio(ContactLaw::Normal normal, double zeta) {
  if (!(zeta >= 0.0)) throw_input("contact damping ratio ", zeta, ": allowed >= 0");
  if (zeta == 0.0) return 1.0;
  return dimensionless_rebound(normal, zeta);
}

double damping_ratio_for_restitution(ContactLaw::Normal normal, double restitution) {
  if (!(restitution >= 0.01 && restitution <= 1.0))
    throw_input("contact restitution ", restitution, ": allowed in [0.01, 1]");
  if (restitution == 1.0) return 0.0;
  // e(ζ) is smooth and decreasing: bracket, then Illinois (regula falsi) until e is met to
  // 1e-9, well inside the accuracy of the integration itself.
  auto excess = [&](double zeta) {
    return restitution_for_damping_ratio(normal, zeta) - restitution;
  };
  double lo = 0.0, f_lo = 1.0 - restitution, hi = 0.5, f_hi = excess(hi);
  while (f_hi > 0.0) {
    lo = hi;
    f_lo = f_hi;
    hi *= 2.0;
    if (hi > 1e4) throw_runtime("contact damping for restitution ", restitution, " not found");
    f_hi = excess(hi);
  }
  double zeta = hi;
  for (int it = 0; it < 100 && hi - lo > 1e-12 * hi; ++it) {
    zeta = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
    const double f = excess(zeta);
    if (f == 0.0) break;
    if ((f > 0.0) == (f_lo > 0.0)) {
      lo = zeta;
      f_lo = f;
      f_hi *= 0.5;
    } else {
      hi = zeta;
      f_hi = f;
      f_lo *= 0.5;
    }
    if (std::abs(f) < 1e-9) break;
  }
  return zeta;
}

ContactModel::ContactModel(const ContactLaw& law) : law_(law) {
  law_.validate();
  zeta_ = damping_ratio_for_restitution(law_.normal, law_.restitution);
  if (law_.normal == ContactLaw::Normal::hertz)
    e_star_ = law_.young / (2.0 * (1.0 - law_.poisson * law_.poisson));
}

double ContactModel::normal_stiffness(double r_eff, double overlap) const {
  if (law_.normal == ContactLaw::Normal::linear) return law_.stiffness;
  const double k_h = 4.0 / 3.0 * e_star_ * std::sqrt(r_eff);
  return 1.5 * k_h * std::sqrt(std::max(overlap, 0.0));
}

ContactPairResult ContactModel::pair(const ContactPairInput& in) const {
  ContactPairResult out;
  const Vec3 d = in.x_j - in.x_i;
  const double dist2 = d.squaredNorm();
  if (dist2 >= in.touch_distance * in.touch_distance) return out;
  const double dist = std::sqrt(dist2);
  if (!(dist > 0.0)) return out; // coincident centres: no direction to push along
  const double delta = in.touch_distance - dist;
  const Vec3 n = d / dist;
  const double a_i = dist * in.r_i / (in.r_i + in.r_j), a_j = dist - a_i;
  const double m_eff = in.m_i * in.m_j / (in.m_i + in.m_j);
  const Vec3 v_c = (in.v_j + in.w_j.cross(-a_j * n)) - (in.v_i + in.w_i.cross(a_i * n));
  const double vn = v_c.dot(n);
  const double delta_rate = -vn;

  double f_el = 0.0, c = 0.0;
  if (law_.normal == ContactLaw::Normal::linear) {
    f_el = law_.stiffness * delta;
    c = 2.0 * zeta_ * std::sqrt(law_.stiffness * m_eff);
    out.energy = 0.5 * law_.stiffness * delta * delta;
  } else {
    const double r_eff = in.r_i * in.r_j / (in.r_i + in.r_j);
    const double k_h = 4.0 / 3.0 * e_star_ * std::sqrt(r_eff);
    const double sqrt_delta = std::sqrt(delta);
    f_el = k_h * delta * sqrt_delta;
    c = 2.0 * zeta_ * std::sqrt(k_h * m_eff) * std::sqrt(sqrt_delta);
    out.energy = 0.4 * k_h * delta * delta * sqrt_delta;
  }
  double f_d = c * delta_rate;
  if (f_el + f_d < 0.0) f_d = -f_el; // no attraction: the clamp is dissipative too
  const double f_n = f_el + f_d;

  out.touching = true;
  out.overlap = delta;
  out.normal_force = f_n;
  out.force_i = -f_n * n;
  out.dissipative_force_i = -f_d * n;

  if (law_.friction > 0.0 && f_n > 0.0) {
    const Vec3 v_t = v_c - vn * n;
    const double slip = v_t.norm();
    if (slip > 0.0) {
      const double compliance =
          1.0 / in.m_i + a_i * a_i / in.inertia_i + 1.0 / in.m_j + a_j * a_j / in.inertia_j;
      const double coulomb = law_.friction * f_n;
      const double v_reg = coulomb * in.dt * compliance;
      const double magnitude = v_reg > 0.0 ? coulomb * std::min(1.0, slip / v_reg) : coulomb;
      const Vec3 f_t = magnitude / slip * v_t; // on i: dragged along with j's slip
      out.force_i += f_t;
      out.dissipative_force_i += f_t;
      out.torque_i = (a_i * n).cross(f_t);
      out.torque_j = (a_j * n).cross(f_t);
    }
  }
  return out;
}

} // namespace fdem
