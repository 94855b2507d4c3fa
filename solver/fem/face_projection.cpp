#include "solver/fem/face_projection.hpp"

#include "solver/fem/shape_functions.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace fdem {

namespace {

struct Q4Surface {
  // x(ξ, η) = c0 + ξ c1 + η c2 + ξη c3
  Vec3 c0, c1, c2, c3;
  explicit Q4Surface(const std::array<Point3, 4>& x) {
    c0 = 0.25 * (x[0] + x[1] + x[2] + x[3]);
    c1 = 0.25 * (-x[0] + x[1] + x[2] - x[3]);
    c2 = 0.25 * (-x[0] - x[1] + x[2] + x[3]);
    c3 = 0.25 * (x[0] - x[1] + x[2] - x[3]);
  }
  Vec3 at(double xi, double eta) const { return c0 + xi * c1 + eta * c2 + xi * eta * c3; }
};

// Closest point of the segment η = const (or ξ = const) by 1-D Newton on a quadratic in the
// free coordinate: the surface is linear along each edge direction, so this is exact.
double closest_on_line(const Vec3& origin, const Vec3& direction, const Point3& p) {
  const double d2 = direction.squaredNorm();
  if (d2 <= 0.0) return 0.0;
  return std::clamp((p - origin).dot(direction) / d2, -1.0, 1.0);
}

} // namespace

FaceProjection project_onto_q4(const std::array<Point3, 4>& corners, const Point3& p,
                               double tolerance) {
  const Q4Surface s(corners);
  double xi = 0.0, eta = 0.0;
  bool converged = false;
  for (int it = 0; it < 30; ++it) {
    const Vec3 x = s.at(xi, eta);
    const Vec3 r = x - p;
    const Vec3 dxi = s.c1 + eta * s.c3, deta = s.c2 + xi * s.c3;
    const Eigen::Vector2d g(r.dot(dxi), r.dot(deta));
    Eigen::Matrix2d h;
    h(0, 0) = dxi.squaredNorm();
    h(1, 1) = deta.squaredNorm();
    h(0, 1) = h(1, 0) = dxi.dot(deta) + r.dot(s.c3);
    // A warped face far from p can make the full Hessian indefinite; the Gauss–Newton
    // part alone is positive definite and still converges there.
    if (h.determinant() <= 1e-12 * h(0, 0) * h(1, 1)) h(0, 1) = h(1, 0) = dxi.dot(deta);
    const Eigen::Vector2d step = h.ldlt().solve(-g);
    xi += step[0];
    eta += step[1];
    if (step.squaredNorm() < 1e-28) {
      converged = true;
      break;
    }
    // Keep the iterate near the face so a far-out minimum of the extended surface cannot
    // attract it; the clamped case is finished on the edges below.
    xi = std::clamp(xi, -2.0, 2.0);
    eta = std::clamp(eta, -2.0, 2.0);
  }
  FaceProjection out;
  const bool within =
      converged && std::abs(xi) <= 1.0 + tolerance && std::abs(eta) <= 1.0 + tolerance;
  if (within) {
    xi = std::clamp(xi, -1.0, 1.0);
    eta = std::clamp(eta, -1.0, 1.0);
  } else {
    // The minimum over the square is on its boundary: best of the four edges.
    double best = std::numeric_limits<double>::infinity();
    double bxi = 0.0, beta = 0.0;
    for (int e = 0; e < 4; ++e) {
      double exi, eeta;
      if (e < 2) { // η = ∓1, free ξ: x = (c0 + η c2) + ξ (c1 + η c3)
        eeta = e == 0 ? -1.0 : 1.0;
        exi = closest_on_line(s.c0 + eeta * s.c2, s.c1 + eeta * s.c3, p);
      } else { // ξ = ∓1, free η
        exi = e == 2 ? -1.0 : 1.0;
        eeta = closest_on_line(s.c0 + exi * s.c1, s.c2 + exi * s.c3, p);
      }
      const double d = (s.at(exi, eeta) - p).squaredNorm();
      if (d < best) {
        best = d;
        bxi = exi;
        beta = eeta;
      }
    }
    xi = bxi;
    eta = beta;
  }
  out.inside = within;
  out.local = {xi, eta};
  q4_shape(out.local, out.shape);
  out.point = s.at(xi, eta);
  out.distance = (out.point - p).norm();
  return out;
}

FaceProjection project_onto_t3(const std::array<Point3, 3>& c, const Point3& p, double tolerance) {
  const Vec3 e1 = c[1] - c[0], e2 = c[2] - c[0], r = p - c[0];
  Eigen::Matrix2d g;
  g << e1.dot(e1), e1.dot(e2), e1.dot(e2), e2.dot(e2);
  const Eigen::Vector2d rhs(r.dot(e1), r.dot(e2));
  Eigen::Vector2d l = g.ldlt().solve(rhs);
  FaceProjection out;
  out.inside = l[0] >= -tolerance && l[1] >= -tolerance && l[0] + l[1] <= 1.0 + tolerance;
  if (!out.inside) {
    // Best of the three edges.
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector2d bl = l;
    const std::array<std::pair<Eigen::Vector2d, Eigen::Vector2d>, 3> edges{
        {{{0.0, 0.0}, {1.0, 0.0}}, {{1.0, 0.0}, {0.0, 1.0}}, {{0.0, 1.0}, {0.0, 0.0}}}};
    for (const auto& [a, b] : edges) {
      const Vec3 xa = c[0] + a[0] * e1 + a[1] * e2, xb = c[0] + b[0] * e1 + b[1] * e2;
      const Vec3 d = xb - xa;
      const double t = std::clamp((p - xa).dot(d) / d.squaredNorm(), 0.0, 1.0);
      const double dist = (xa + t * d - p).squaredNorm();
      if (dist < best) {
        best = dist;
        bl = a + t * (b - a);
      }
    }
    l = bl;
  } else {
    l[0] = std::clamp(l[0], 0.0, 1.0);
    l[1] = std::clamp(l[1], 0.0, 1.0 - l[0]);
  }
  out.local = {l[0], l[1]};
  std::array<double, 3> n;
  t3_shape(out.local, n);
  out.shape = {n[0], n[1], n[2], 0.0};
  out.point = c[0] + l[0] * e1 + l[1] * e2;
  out.distance = (out.point - p).norm();
  return out;
}

} // namespace fdem
