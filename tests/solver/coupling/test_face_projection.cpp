// Closest points on Q4 and T3 faces (sec. 4.2) against exact answers and brute force.
#include "solver/fem/face_projection.hpp"
#include "solver/fem/shape_functions.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace fdem;

TEST(FaceProjection, PlanarQ4GivesTheBilinearCoordinates) {
  const std::array<Point3, 4> c{Point3(0, 0, 0), Point3(2, 0, 0), Point3(2, 1, 0), Point3(0, 1, 0)};
  const FaceProjection p = project_onto_q4(c, Point3(0.5, 0.25, 0.3));
  EXPECT_TRUE(p.inside);
  EXPECT_NEAR(p.local[0], -0.5, 1e-14);
  EXPECT_NEAR(p.local[1], -0.5, 1e-14);
  EXPECT_NEAR(p.distance, 0.3, 1e-14);
  double sum = 0;
  Point3 x = Point3::Zero();
  for (int a = 0; a < 4; ++a) {
    sum += p.shape[a];
    x += p.shape[a] * c[a];
  }
  EXPECT_NEAR(sum, 1.0, 1e-15);
  EXPECT_NEAR((x - Point3(0.5, 0.25, 0)).norm(), 0.0, 1e-14);
}

TEST(FaceProjection, WarpedQ4MatchesBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int trial = 0; trial < 20; ++trial) {
    const std::array<Point3, 4> c{
        Point3(0 + u(rng), 0 + u(rng), u(rng)), Point3(1 + u(rng), 0 + u(rng), u(rng)),
        Point3(1 + u(rng), 1 + u(rng), u(rng)), Point3(0 + u(rng), 1 + u(rng), u(rng))};
    const Point3 q(0.5 + 2 * u(rng), 0.5 + 2 * u(rng), 3 * u(rng));
    const FaceProjection p = project_onto_q4(c, q);
    double best = 1e300;
    const int n = 600;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j) {
        std::array<double, 4> s;
        q4_shape({-1.0 + 2.0 * i / n, -1.0 + 2.0 * j / n}, s);
        Point3 x = Point3::Zero();
        for (int a = 0; a < 4; ++a) x += s[a] * c[a];
        best = std::min(best, (x - q).norm());
      }
    // The grid can only be farther than the true minimum, by at most ~ (h/2)² curvature
    // terms plus h/2 · slope: ~2e-3 here.
    EXPECT_LE(p.distance, best + 1e-12) << "trial " << trial;
    EXPECT_GE(p.distance, best - 3e-3) << "trial " << trial;
    EXPECT_LE(std::abs(p.local[0]), 1.0);
    EXPECT_LE(std::abs(p.local[1]), 1.0);
  }
}

TEST(FaceProjection, PointBeyondAnEdgeIsClampedToIt) {
  const std::array<Point3, 4> c{Point3(0, 0, 0), Point3(1, 0, 0), Point3(1, 1, 0), Point3(0, 1, 0)};
  const FaceProjection p = project_onto_q4(c, Point3(1.5, 0.5, 0.2));
  EXPECT_FALSE(p.inside);
  EXPECT_NEAR(p.local[0], 1.0, 1e-14);
  EXPECT_NEAR(p.local[1], 0.0, 1e-12);
  EXPECT_NEAR(p.distance, std::hypot(0.5, 0.2), 1e-12);
}

TEST(FaceProjection, T3BarycentricAndClamped) {
  const std::array<Point3, 3> c{Point3(0, 0, 0), Point3(1, 0, 0), Point3(0, 1, 0)};
  FaceProjection p = project_onto_t3(c, Point3(0.2, 0.3, -0.4));
  EXPECT_TRUE(p.inside);
  EXPECT_NEAR(p.shape[0], 0.5, 1e-14);
  EXPECT_NEAR(p.shape[1], 0.2, 1e-14);
  EXPECT_NEAR(p.shape[2], 0.3, 1e-14);
  EXPECT_NEAR(p.distance, 0.4, 1e-14);
  p = project_onto_t3(c, Point3(1, 1, 0));
  EXPECT_FALSE(p.inside);
  EXPECT_NEAR(p.shape[1], 0.5, 1e-14);
  EXPECT_NEAR(p.shape[2], 0.5, 1e-14);
  EXPECT_NEAR(p.distance, std::sqrt(0.5), 1e-14);
}
