#include "solver/model/impactor.hpp"

#include <algorithm>
#include <cmath>

namespace fdem {

double Impactor::gap(const Vec3& x, Vec3& normal) const {
  const Vec3 d = x - position;
  if (shape == Shape::half_space) {
    normal = axis;
    return d.dot(axis);
  }
  if (shape == Shape::sphere) {
    const double l = d.norm();
    normal = l > 0.0 ? Vec3(d / l) : Vec3(Vec3::UnitX());
    return l - radius;
  }
  const double along = d.dot(axis);
  const Vec3 radial = d - along * axis;
  const double l = radial.norm();
  const double side = l - radius;
  const double cap = length > 0.0 ? std::abs(along) - 0.5 * length : -1e300;
  if (cap > side) { // nearer an end cap than the curved side (inside), or beyond it
    normal = along >= 0.0 ? Vec3(axis) : Vec3(-axis);
    return side > 0.0 ? std::hypot(side, cap) : cap;
  }
  normal = l > 0.0 ? Vec3(radial / l) : Vec3(Vec3::UnitX());
  return side;
}

Vec3 Impactor::contact_force(const Vec3& x, double r, double m) const {
  Vec3 n;
  const double g = gap(x, n) - r;
  if (!(g < 0.0) || !(dt > 0.0)) return Vec3::Zero();
  const double k = m * (kappa / dt) * (kappa / dt);
  return (-k * g) * n;
}

void Impactor::predict(double step) {
  if (!(dt > 0.0)) dt = step;
  last_step = step;
  if (!imposed) velocity += (0.5 * step / mass) * force;
  position += step * velocity;
}

void Impactor::correct() {
  if (!imposed) velocity += (0.5 * last_step / mass) * force;
}

} // namespace fdem
