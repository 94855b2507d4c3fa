#include "shared/geometry/types.hpp"

#include <cmath>

namespace fdem {

Quat quat_from_rotation_vector(const Vec3& theta) {
  const double angle = theta.norm();
  // Below ~1e-4 rad the Taylor series of sin(a/2)/a is exact in double precision
  // to the second term, and it avoids 0/0.
  const double half = 0.5 * angle;
  const double s = angle < 1e-4 ? 0.5 - angle * angle / 48.0 : std::sin(half) / angle;
  Quat q(std::cos(half), s * theta.x(), s * theta.y(), s * theta.z());
  q.normalize();
  return q;
}

Vec3 rotation_vector_from_quat(const Quat& q_in) {
  Quat q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double s = v.norm();
  const double angle = 2.0 * std::atan2(s, q.w());
  // angle/s → 2 as s → 0; the series keeps full precision near zero.
  const double factor = s < 1e-8 ? 2.0 / q.w() : angle / s;
  return factor * v;
}

Vec3 axial_vector(const Mat3& a) {
  return 0.5 * Vec3(a(2, 1) - a(1, 2), a(0, 2) - a(2, 0), a(1, 0) - a(0, 1));
}

Mat3 skew(const Vec3& w) {
  Mat3 m;
  m << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return m;
}

} // namespace fdem
