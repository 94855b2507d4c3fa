// Radius laws (cooker/radius_distribution.hpp): support, moments and the
// sampled distribution against the law's CDF.

#include "cooker/radius_distribution.hpp"
#include "shared/util/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace fdem {
namespace {

RadiusDistribution law(RadiusKind kind, double mean, double spread, double truncation = 2.0) {
  RadiusDistribution d;
  d.kind = kind;
  d.mean = mean;
  d.spread = spread;
  d.truncation = truncation;
  return d;
}

// Kolmogorov–Smirnov distance of n samples to the law's CDF.
double ks_distance(const RadiusDistribution& d, int n, std::uint64_t seed) {
  cooker::Rng rng(seed);
  std::vector<double> r(n);
  for (auto& x : r) x = d.sample(rng);
  std::sort(r.begin(), r.end());
  double ks = 0;
  for (int k = 0; k < n; ++k) {
    const double f = d.cdf(r[k]);
    ks = std::max({ks, f - double(k) / n, double(k + 1) / n - f});
  }
  return ks;
}

TEST(RadiusDistribution, UniformSupportAndMoments) {
  const auto d = law(RadiusKind::uniform, 2e-3, 0.25);
  EXPECT_DOUBLE_EQ(d.r_min(), 1.5e-3);
  EXPECT_DOUBLE_EQ(d.r_max(), 2.5e-3);
  EXPECT_NEAR(d.mean_radius(), 2e-3, 1e-15);
  // E[r³] = (b⁴ − a⁴) / (4 (b − a)).
  const double a = 1.5e-3, b = 2.5e-3;
  EXPECT_NEAR(d.mean_volume(),
              4.0 / 3.0 * std::numbers::pi * (b * b * b * b - a * a * a * a) / (4 * (b - a)),
              1e-12 * d.mean_volume());
}

TEST(RadiusDistribution, SamplesFollowTheLaw) {
  // At the 1 % level the KS distance of n samples stays below 1.63/sqrt(n); a
  // wrong law (e.g. an untruncated normal, or the wrong log-normal mean) is
  // ~0.02 off at this n and fails.
  const int n = 20000;
  for (const auto& d :
       {law(RadiusKind::uniform, 1e-3, 0.25), law(RadiusKind::normal, 1e-3, 0.2, 2.0),
        law(RadiusKind::lognormal, 1e-3, 0.3, 2.5), law(RadiusKind::normal, 1e-3, 0.1, 1.0)}) {
    SCOPED_TRACE(to_string(d));
    EXPECT_LT(ks_distance(d, n, 11), 1.63 / std::sqrt(double(n)));
    cooker::Rng rng(5);
    double sum = 0;
    for (int k = 0; k < n; ++k) {
      const double r = d.sample(rng);
      ASSERT_GE(r, d.r_min());
      ASSERT_LE(r, d.r_max());
      sum += r;
    }
    // Sample mean against the law's (truncated) mean, within 4 standard errors.
    const double sd = (d.r_max() - d.r_min()) / 2;
    EXPECT_NEAR(sum / n, d.mean_radius(), 4 * sd / std::sqrt(double(n)));
  }
}

TEST(RadiusDistribution, LognormalMeanAndSpreadAreOfTheRadius) {
  // Untruncated in practice (6 σ): the mean and CV are those asked for.
  const auto d = law(RadiusKind::lognormal, 1e-3, 0.3, 6.0);
  EXPECT_NEAR(d.mean_radius(), 1e-3, 1e-8);
  cooker::Rng rng(3);
  double s = 0, s2 = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const double r = d.sample(rng);
    s += r;
    s2 += r * r;
  }
  const double mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
  EXPECT_NEAR(mean, 1e-3, 3e-6);
  EXPECT_NEAR(sd / mean, 0.3, 0.005);
}

TEST(RadiusDistribution, MonodisperseIsExact) {
  const auto d = law(RadiusKind::uniform, 1e-3, 0.0);
  cooker::Rng rng(1);
  EXPECT_EQ(d.sample(rng), 1e-3);
  EXPECT_DOUBLE_EQ(d.mean_volume(), 4.0 / 3.0 * std::numbers::pi * 1e-9);
}

TEST(RadiusDistribution, SameSeedSameSequence) {
  const auto d = law(RadiusKind::normal, 1e-3, 0.2);
  cooker::Rng a(42), b(42), c(43);
  bool differs = false;
  for (int k = 0; k < 100; ++k) {
    const double x = d.sample(a), y = d.sample(b), z = d.sample(c);
    EXPECT_EQ(x, y);
    differs |= x != z;
  }
  EXPECT_TRUE(differs);
}

TEST(RadiusDistribution, BadParametersAreInputErrors) {
  EXPECT_THROW(law(RadiusKind::uniform, 1e-3, -0.1).validate(), InputError);
  EXPECT_THROW(law(RadiusKind::uniform, 0.0, 0.1).validate(), InputError);
  EXPECT_THROW(law(RadiusKind::uniform, -1e-3, 0.1).validate(), InputError);
  EXPECT_THROW(law(RadiusKind::uniform, 1e-3, 1.0).validate(), InputError);
  EXPECT_THROW(law(RadiusKind::uniform, std::nan(""), 0.1).validate(), InputError);
  EXPECT_THROW(law(RadiusKind::normal, 1e-3, 0.5, 2.0).validate(), InputError); // r_min ≤ 0
  EXPECT_THROW(law(RadiusKind::normal, 1e-3, 0.1, 0.1).validate(), InputError);
  EXPECT_NO_THROW(law(RadiusKind::lognormal, 1e-3, 0.5, 2.0).validate());
  EXPECT_THROW(radius_kind_from_string("gamma"), InputError);
  EXPECT_EQ(radius_kind_from_string("lognormal"), RadiusKind::lognormal);
}

} // namespace
} // namespace fdem
