#include "shared/geometry/types.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace fdem;

TEST(RotationVector, RoundTripAtAllAngles) {
  const Vec3 axis = Vec3(1.0, -2.0, 0.5).normalized();
  for (double angle : {0.0, 1e-12, 1e-6, 1e-3, 0.5, 2.0, 3.0, std::numbers::pi - 1e-9}) {
    const Vec3 theta = angle * axis;
    const Vec3 back = rotation_vector_from_quat(quat_from_rotation_vector(theta));
    EXPECT_LT((back - theta).norm(), 1e-12 * (1.0 + angle)) << "angle " << angle;
  }
}

TEST(RotationVector, MatchesEigenAngleAxis) {
  const Vec3 axis = Vec3(0.3, 0.4, -0.5).normalized();
  const double angle = 1.234;
  const Quat expected(Eigen::AngleAxisd(angle, axis));
  const Quat q = quat_from_rotation_vector(angle * axis);
  EXPECT_NEAR(std::abs(q.dot(expected)), 1.0, 1e-14);
  // Active rotation convention: x rotated by +90° about z lands on y.
  const Vec3 y = quat_from_rotation_vector(Vec3(0, 0, std::numbers::pi / 2)) * Vec3::UnitX();
  EXPECT_LT((y - Vec3::UnitY()).norm(), 1e-15);
}

TEST(AxialVector, IsHalfCurlOfRigidRotationGradient) {
  // u = w × x has ∇u = skew(w); its infinitesimal rotation must be w itself, not
  // 2w (the paper's eq. 37 doubles it).
  const Vec3 w(0.01, -0.02, 0.03);
  EXPECT_LT((axial_vector(skew(w)) - w).norm(), 1e-16);
  // A symmetric gradient (pure strain) carries no rotation.
  Mat3 sym;
  sym << 1, 2, 3, 2, 4, 5, 3, 5, 6;
  EXPECT_EQ(axial_vector(sym).norm(), 0.0);
}

TEST(Box3, ExtendAndContain) {
  Box3 b;
  EXPECT_TRUE(b.empty());
  b.extend(Vec3(0, 0, 0));
  b.extend(Vec3(1, 2, 3));
  EXPECT_FALSE(b.empty());
  EXPECT_TRUE(b.contains(Vec3(0.5, 1, 1)));
  EXPECT_FALSE(b.contains(Vec3(1.5, 1, 1)));
  EXPECT_EQ(b.size(), Vec3(1, 2, 3));
}
