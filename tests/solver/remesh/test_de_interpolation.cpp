// DE → DE transfer through a Delaunay tetrahedralisation (sec. 5.2): T4 interpolation is
// exact for fields linear in the reference position, a partition of unity, interpolating at
// the old centres, and falls back to the nearest old centre outside the convex hull.
#include "solver/remesh/de_interpolation.hpp"

#include "shared/util/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>

namespace fdem {
namespace {

// n random points in the box [lo, lo + size]³ plus its 8 corners (rows 0–7), so that the
// convex hull is exactly the box.
MatX3d points_in_box(Index n, const Vec3& lo, double size, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  MatX3d p(n + 8, 3);
  for (int c = 0; c < 8; ++c) p.row(c) = lo + size * Vec3(c & 1, (c >> 1) & 1, (c >> 2) & 1);
  for (Index i = 8; i < n + 8; ++i) p.row(i) = lo + size * Vec3(u(rng), u(rng), u(rng));
  return p;
}

MatX3d random_in_box(Index n, const Vec3& lo, double size, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  MatX3d p(n, 3);
  for (Index i = 0; i < n; ++i) p.row(i) = lo + size * Vec3(u(rng), u(rng), u(rng));
  return p;
}

// f(x) = a + G x, three components, random a and G of order one.
struct LinearField {
  Eigen::Vector3d a;
  Eigen::Matrix3d g;
  explicit LinearField(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 3; ++i) {
      a(i) = u(rng);
      for (int j = 0; j < 3; ++j) g(i, j) = u(rng);
    }
  }
  Eigen::MatrixXd at(const MatX3d& x) const {
    Eigen::MatrixXd f(x.rows(), 3);
    for (Index i = 0; i < x.rows(); ++i) f.row(i) = (a + g * x.row(i).transpose()).transpose();
    return f;
  }
};

void expect_linear_reproduced(const MatX3d& old_points, const MatX3d& query, std::mt19937_64& rng) {
  const LinearField field(rng);
  const DeInterpolator interpolator(old_points);
  const auto w = interpolator.weights(query);
  EXPECT_EQ(interpolator.num_outside_last(), 0);
  const Eigen::MatrixXd exact = field.at(query);
  const Eigen::MatrixXd got = interpolate(w, field.at(old_points));
  const double scale = exact.cwiseAbs().maxCoeff();
  double worst = 0.0;
  for (Index q = 0; q < query.rows(); ++q) {
    EXPECT_TRUE(w[q].inside) << "query " << q;
    worst = std::max(worst, (got.row(q) - exact.row(q)).cwiseAbs().maxCoeff() / scale);
  }
  EXPECT_LE(worst, 1e-12);
  std::cout << "linear field: worst relative error " << worst << " over " << query.rows()
            << " queries\n";
}

TEST(DeInterpolation, LinearFieldIsReproducedInsideTheHull) {
  std::mt19937_64 rng(11);
  const MatX3d old_points = points_in_box(2000, Vec3::Zero(), 1.0, rng);
  expect_linear_reproduced(old_points, random_in_box(5000, Vec3::Zero(), 1.0, rng), rng);
}

// A millimetre region far from the origin: the coordinates are computed relative to the
// query, so cancellation of the large offset must not show.
TEST(DeInterpolation, LinearFieldIsReproducedInASmallRegionFarFromTheOrigin) {
  std::mt19937_64 rng(12);
  const Vec3 lo(12.5, -7.25, 3.0);
  const MatX3d old_points = points_in_box(1000, lo, 1e-3, rng);
  expect_linear_reproduced(old_points, random_in_box(3000, lo, 1e-3, rng), rng);
}

// A cubic lattice: every cube's 8 corners are cospherical (degenerate Delaunay), and the
// queries sit on lattice planes, edges and random interior points.
TEST(DeInterpolation, LinearFieldIsReproducedOnALatticeAndOnItsFacesAndEdges) {
  std::mt19937_64 rng(13);
  const int m = 5;
  MatX3d old_points(m * m * m, 3);
  for (int i = 0, r = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k, ++r) old_points.row(r) = Vec3(i, j, k) * 0.1;
  std::uniform_real_distribution<double> u(0.0, 0.4);
  std::uniform_int_distribution<int> node(0, m - 1);
  MatX3d query(600, 3);
  for (Index q = 0; q < query.rows(); ++q) {
    Vec3 p(u(rng), u(rng), u(rng));
    // A third on a lattice plane, a third on a lattice line, a third anywhere.
    if (q % 3 != 2) p.x() = 0.1 * node(rng);
    if (q % 3 == 1) p.y() = 0.1 * node(rng);
    query.row(q) = p;
  }
  expect_linear_reproduced(old_points, query, rng);
}

// Queries inside a sliver of height 1e-14: its barycentric coordinates would be noise
// (errors ~1e-4 here), so a well-shaped neighbour that contains the query (to rounding)
// interpolates instead. The configuration is rotated so the sliver is not axis-aligned,
// which would make its coordinates exact by accident.
TEST(DeInterpolation, QueriesInANearlyFlatTetrahedronUseAProperNeighbour) {
  std::mt19937_64 rng(14);
  MatX3d old_points(5, 3);
  old_points << 0, 0, 0,       //
      1, 0, 0,                 //
      0, 1, 0,                 //
      1.0 / 3, 1.0 / 3, 1e-14, //
      0.2, 0.3, 1;
  MatX3d query(3, 3);
  query << 0.3, 0.3, 0.5e-14, //
      0.35, 0.3, 0.2e-14,     //
      0.3, 0.35, 0.8e-14;
  const Mat3 rotation = quat_from_rotation_vector(Vec3(0.3, -0.7, 0.5)).toRotationMatrix();
  expect_linear_reproduced(old_points * rotation.transpose(), query * rotation.transpose(), rng);
}

TEST(DeInterpolation, WeightsAreAPartitionOfUnityOfNonNegativeT4ShapeFunctions) {
  std::mt19937_64 rng(21);
  const MatX3d old_points = points_in_box(3000, Vec3::Zero(), 1.0, rng);
  const MatX3d query = random_in_box(5000, Vec3::Zero(), 1.0, rng);
  const DeInterpolator interpolator(old_points);
  const auto w = interpolator.weights(query);
  ASSERT_EQ(w.size(), static_cast<std::size_t>(query.rows()));
  double worst_sum = 0.0;
  double most_negative = 0.0;
  double worst_position = 0.0;
  for (Index q = 0; q < query.rows(); ++q) {
    double sum = 0.0;
    Vec3 x = Vec3::Zero();
    for (int a = 0; a < 4; ++a) {
      ASSERT_GE(w[q].index[a], 0);
      ASSERT_LT(w[q].index[a], old_points.rows());
      sum += w[q].weight[a];
      most_negative = std::min(most_negative, w[q].weight[a]);
      x += w[q].weight[a] * old_points.row(w[q].index[a]).transpose();
    }
    worst_sum = std::max(worst_sum, std::abs(sum - 1.0));
    // The weights are the query's barycentric coordinates: Σ N_a x_a = p.
    worst_position = std::max(worst_position, (x - query.row(q).transpose()).norm());
  }
  std::cout << "weights: most negative " << most_negative << ", worst |sum - 1| " << worst_sum
            << ", worst |sum N_a x_a - p| " << worst_position << "\n";
  EXPECT_GE(most_negative, -1e-12);
  EXPECT_LE(worst_sum, 1e-14);
  EXPECT_LE(worst_position, 1e-12);
}

TEST(DeInterpolation, QueriesAtOldCentresGiveTheOldValuesExactly) {
  std::mt19937_64 rng(31);
  const MatX3d old_points = points_in_box(1500, Vec3::Zero(), 1.0, rng);
  // A field that is not linear, so only the stencil "weight 1 on that centre" matches.
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd values(old_points.rows(), 4);
  for (Index i = 0; i < values.rows(); ++i)
    for (int c = 0; c < 4; ++c) values(i, c) = n(rng);
  // The old centres in reverse order, so query q is old centre N − 1 − q.
  const MatX3d query = old_points.colwise().reverse();
  const DeInterpolator interpolator(old_points);
  const auto w = interpolator.weights(query);
  EXPECT_EQ(interpolator.num_outside_last(), 0);
  const Eigen::MatrixXd got = interpolate(w, values);
  for (Index q = 0; q < query.rows(); ++q) {
    EXPECT_TRUE(w[q].inside);
    EXPECT_EQ(got.row(q), values.row(old_points.rows() - 1 - q)) << "query " << q;
  }
}

Index brute_force_nearest(const MatX3d& points, const Vec3& p) {
  Index best = 0;
  for (Index i = 1; i < points.rows(); ++i)
    if ((points.row(i).transpose() - p).squaredNorm() <
        (points.row(best).transpose() - p).squaredNorm())
      best = i;
  return best;
}

TEST(DeInterpolation, QueriesOutsideTheHullAreCountedAndTakeTheNearestValue) {
  std::mt19937_64 rng(41);
  const MatX3d old_points = points_in_box(800, Vec3::Zero(), 1.0, rng);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd values(old_points.rows(), 2);
  for (Index i = 0; i < values.rows(); ++i) values.row(i) << n(rng), n(rng);
  // Queries in [−0.5, 1.5]³: those with a coordinate outside [0, 1] are outside the hull.
  const MatX3d query = random_in_box(2000, Vec3::Constant(-0.5), 2.0, rng);
  Index expected_outside = 0;
  for (Index q = 0; q < query.rows(); ++q)
    if ((query.row(q).array() < 0.0).any() || (query.row(q).array() > 1.0).any())
      ++expected_outside;
  ASSERT_GT(expected_outside, 1000);

  const DeInterpolator interpolator(old_points);
  const auto w = interpolator.weights(query);
  EXPECT_EQ(interpolator.num_outside_last(), expected_outside);
  const Eigen::MatrixXd got = interpolate(w, values);
  for (Index q = 0; q < query.rows(); ++q) {
    const bool outside = (query.row(q).array() < 0.0).any() || (query.row(q).array() > 1.0).any();
    EXPECT_EQ(w[q].inside, !outside) << "query " << q;
    if (!outside) continue;
    const Vec3 p = query.row(q).transpose();
    const Index nearest = brute_force_nearest(old_points, p);
    // Compare distances, not indices, in case of a tie.
    EXPECT_DOUBLE_EQ((old_points.row(w[q].index[0]).transpose() - p).norm(),
                     (old_points.row(nearest).transpose() - p).norm())
        << "query " << q;
    EXPECT_EQ(got.row(q), values.row(w[q].index[0]));
  }
}

TEST(DeInterpolation, CoplanarOrTooFewCentresFallBackToTheNearest) {
  std::mt19937_64 rng(51);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  MatX3d planar(50, 3);
  for (Index i = 0; i < planar.rows(); ++i) planar.row(i) << u(rng), u(rng), 0.25;
  MatX3d three(3, 3);
  three << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  const MatX3d query = random_in_box(200, Vec3::Zero(), 1.0, rng);
  for (const MatX3d* old_points : {&planar, &three}) {
    const DeInterpolator interpolator(*old_points);
    EXPECT_LT(interpolator.dimension(), 3);
    const auto w = interpolator.weights(query);
    EXPECT_EQ(interpolator.num_outside_last(), query.rows());
    for (Index q = 0; q < query.rows(); ++q) {
      const Vec3 p = query.row(q).transpose();
      EXPECT_FALSE(w[q].inside);
      EXPECT_EQ(w[q].weight[0], 1.0);
      EXPECT_DOUBLE_EQ(
          (old_points->row(w[q].index[0]).transpose() - p).norm(),
          (old_points->row(brute_force_nearest(*old_points, p)).transpose() - p).norm());
    }
  }
}

bool same(const std::vector<DeInterpolator::Weights>& a,
          const std::vector<DeInterpolator::Weights>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t q = 0; q < a.size(); ++q)
    if (a[q].index != b[q].index || a[q].weight != b[q].weight || a[q].inside != b[q].inside)
      return false;
  return true;
}

TEST(DeInterpolation, SameInputGivesBitwiseTheSameWeights) {
  std::mt19937_64 rng(61);
  // Queries at old centres (a vertex of many tetrahedra: which cell the walk ends in is
  // not unique) and outside the hull, besides random ones inside.
  MatX3d old_points = points_in_box(500, Vec3::Zero(), 1.0, rng);
  MatX3d query = random_in_box(3000, Vec3::Constant(-0.1), 1.2, rng);
  for (Index q = 0; q < 300; ++q) query.row(q) = old_points.row(q);
  const DeInterpolator first(old_points);
  const DeInterpolator second(old_points);
  const auto a = first.weights(query);
  const auto b = second.weights(query);
  const auto c = first.weights(query);
  EXPECT_TRUE(same(a, b));
  EXPECT_TRUE(same(a, c));
  EXPECT_EQ(first.num_outside_last(), second.num_outside_last());
}

TEST(DeInterpolation, RotationVectorsLinearInPositionAreReproduced) {
  std::mt19937_64 rng(71);
  const MatX3d old_points = points_in_box(1000, Vec3::Zero(), 1.0, rng);
  // θ(x) = a + G x with |θ| ≤ ~0.6 rad over the box: well inside the log map's branch.
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  Vec3 a;
  Mat3 g;
  for (int i = 0; i < 3; ++i) {
    a(i) = u(rng);
    for (int j = 0; j < 3; ++j) g(i, j) = u(rng);
  }
  auto theta = [&](const Vec3& x) -> Vec3 { return a + g * x; };
  std::vector<Quat> old_orientation;
  for (Index i = 0; i < old_points.rows(); ++i)
    old_orientation.push_back(quat_from_rotation_vector(theta(old_points.row(i).transpose())));
  MatX3d query = random_in_box(2000, Vec3::Zero(), 1.0, rng);
  query.row(0) = old_points.row(17);

  const DeInterpolator interpolator(old_points);
  const auto got = interpolate_rotations(interpolator.weights(query), old_orientation);
  ASSERT_EQ(got.size(), static_cast<std::size_t>(query.rows()));
  double worst = 0.0;
  for (Index q = 0; q < query.rows(); ++q) {
    const Quat exact = quat_from_rotation_vector(theta(query.row(q).transpose()));
    worst = std::max(worst, exact.angularDistance(got[q]));
  }
  EXPECT_LE(worst, 1e-12);
  EXPECT_LE(got[0].angularDistance(old_orientation[17]), 1e-14);
}

TEST(DeInterpolation, BadInputIsRejected) {
  EXPECT_THROW(DeInterpolator(MatX3d(0, 3)), InputError);
  MatX3d bad(5, 3);
  bad.setRandom();
  bad(3, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(DeInterpolator{bad}, InputError);
  MatX3d good = bad;
  good(3, 1) = 0.5;
  const DeInterpolator interpolator(good);
  EXPECT_THROW(interpolator.weights(bad), InputError);
  const auto w = interpolator.weights(good);
  EXPECT_THROW(interpolate(w, Eigen::MatrixXd::Zero(2, 1)), InputError);
  EXPECT_TRUE(interpolator.weights(MatX3d(0, 3)).empty());
  EXPECT_EQ(interpolator.num_outside_last(), 0);
}

// Rate for the record (sec. 5.2 runs this once per coalescence); no assertion on time.
TEST(DeInterpolation, TimingOfTenThousandPointsAndQueries) {
  std::mt19937_64 rng(81);
  const MatX3d old_points = points_in_box(10000 - 8, Vec3::Zero(), 1.0, rng);
  const MatX3d query = random_in_box(10000, Vec3::Zero(), 1.0, rng);
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const DeInterpolator interpolator(old_points);
  const auto t1 = Clock::now();
  const auto w = interpolator.weights(query);
  const auto t2 = Clock::now();
  EXPECT_EQ(interpolator.num_outside_last(), 0);
  const double build = std::chrono::duration<double>(t1 - t0).count();
  const double locate = std::chrono::duration<double>(t2 - t1).count();
  std::cout << "Delaunay of " << old_points.rows() << " centres: " << build * 1e3 << " ms; "
            << query.rows() << " queries: " << locate * 1e3 << " ms ("
            << locate / static_cast<double>(query.rows()) * 1e6 << " us each)\n";
}

} // namespace
} // namespace fdem
