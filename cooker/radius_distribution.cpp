#include "cooker/radius_distribution.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fdem {

namespace {

double phi(double z) {
  return 0.5 * std::erfc(-z / std::numbers::sqrt2);
}

// Parameters of the log of a log-normal radius whose untruncated mean is
// `mean` and coefficient of variation `cv`.
struct LogParams {
  double mu, sigma;
};
LogParams log_params(double mean, double cv) {
  const double s2 = std::log1p(cv * cv);
  return {std::log(mean) - 0.5 * s2, std::sqrt(s2)};
}

// Composite Simpson over the support: exact enough for smooth truncated laws
// (and exact for the uniform law's polynomial moments).
template <class F>
double integrate_over_support(const RadiusDistribution& d, F&& f) {
  const double a = d.r_min(), b = d.r_max();
  if (b <= a) return f(a);
  const int n = 4000;
  const double h = (b - a) / n;
  double s = f(a) * d.pdf(a) + f(b) * d.pdf(b);
  for (int k = 1; k < n; ++k) {
    const double r = a + k * h;
    s += (k % 2 ? 4.0 : 2.0) * f(r) * d.pdf(r);
  }
  return s * h / 3.0;
}

} // namespace

const char* to_string(RadiusKind kind) {
  switch (kind) {
  case RadiusKind::uniform:
    return "uniform";
  case RadiusKind::normal:
    return "normal";
  case RadiusKind::lognormal:
    return "lognormal";
  }
  return "?";
}

RadiusKind radius_kind_from_string(std::string_view name) {
  if (name == "uniform") return RadiusKind::uniform;
  if (name == "normal") return RadiusKind::normal;
  if (name == "lognormal" || name == "log-normal") return RadiusKind::lognormal;
  throw_input("radius distribution '", name, "' is unknown; allowed: uniform, normal, lognormal");
}

void RadiusDistribution::validate() const {
  if (!(std::isfinite(mean) && mean > 0.0))
    throw_input("radius mean ", mean, " m is invalid; it must be a finite number > 0");
  if (!(std::isfinite(spread) && spread >= 0.0))
    throw_input("radius spread ", spread, " is invalid; it must be a finite relative value >= 0");
  if (kind == RadiusKind::uniform) {
    if (spread > 0.9)
      throw_input(
          "radius spread ", spread,
          " is too large for a uniform law; allowed: 0 <= spread <= 0.9 (relative half-width)");
    return;
  }
  if (!(std::isfinite(truncation) && truncation >= 0.5 && truncation <= 6.0))
    throw_input("radius truncation ", truncation,
                " is invalid; allowed: 0.5 to 6 standard deviations");
  if (spread > 2.0)
    throw_input("radius spread ", spread, " is too large; allowed: 0 <= spread <= 2");
  // The cell list is sized by r_max; a huge size ratio would make it useless.
  if (r_min() <= 0.0 || r_max() > 20.0 * r_min())
    throw_input("radius distribution ", to_string(*this), " gives radii in [", r_min(), ", ",
                r_max(),
                "] m; it must keep r > 0 and r_max <= 20 r_min (lower the spread or "
                "the truncation)");
}

double RadiusDistribution::r_min() const {
  switch (kind) {
  case RadiusKind::uniform:
    return mean * (1.0 - spread);
  case RadiusKind::normal:
    return mean * (1.0 - truncation * spread);
  case RadiusKind::lognormal: {
    const auto [mu, sigma] = log_params(mean, spread);
    return std::exp(mu - truncation * sigma);
  }
  }
  return mean;
}

double RadiusDistribution::r_max() const {
  switch (kind) {
  case RadiusKind::uniform:
    return mean * (1.0 + spread);
  case RadiusKind::normal:
    return mean * (1.0 + truncation * spread);
  case RadiusKind::lognormal: {
    const auto [mu, sigma] = log_params(mean, spread);
    return std::exp(mu + truncation * sigma);
  }
  }
  return mean;
}

double RadiusDistribution::sample(cooker::Rng& rng) const {
  if (spread == 0.0) return mean;
  switch (kind) {
  case RadiusKind::uniform:
    return rng.uniform(r_min(), r_max());
  case RadiusKind::normal:
    // Rejection keeps the law exactly truncated; acceptance ≥ 38 % for t ≥ 0.5.
    for (;;) {
      const double z = rng.normal();
      if (std::abs(z) <= truncation) return mean * (1.0 + spread * z);
    }
  case RadiusKind::lognormal: {
    const auto [mu, sigma] = log_params(mean, spread);
    for (;;) {
      const double z = rng.normal();
      if (std::abs(z) <= truncation) return std::exp(mu + sigma * z);
    }
  }
  }
  return mean;
}

double RadiusDistribution::pdf(double r) const {
  const double a = r_min(), b = r_max();
  if (r < a || r > b || b <= a) return 0.0;
  switch (kind) {
  case RadiusKind::uniform:
    return 1.0 / (b - a);
  case RadiusKind::normal: {
    const double s = spread * mean, z = (r - mean) / s;
    const double norm = phi(truncation) - phi(-truncation);
    return std::exp(-0.5 * z * z) / (s * std::sqrt(2.0 * std::numbers::pi) * norm);
  }
  case RadiusKind::lognormal: {
    const auto [mu, sigma] = log_params(mean, spread);
    const double z = (std::log(r) - mu) / sigma;
    const double norm = phi(truncation) - phi(-truncation);
    return std::exp(-0.5 * z * z) / (r * sigma * std::sqrt(2.0 * std::numbers::pi) * norm);
  }
  }
  return 0.0;
}

double RadiusDistribution::cdf(double r) const {
  const double a = r_min(), b = r_max();
  if (r < a) return 0.0;
  if (r >= b) return 1.0;
  switch (kind) {
  case RadiusKind::uniform:
    return (r - a) / (b - a);
  case RadiusKind::normal: {
    const double z = (r - mean) / (spread * mean);
    return (phi(z) - phi(-truncation)) / (phi(truncation) - phi(-truncation));
  }
  case RadiusKind::lognormal: {
    const auto [mu, sigma] = log_params(mean, spread);
    const double z = (std::log(r) - mu) / sigma;
    return (phi(z) - phi(-truncation)) / (phi(truncation) - phi(-truncation));
  }
  }
  return 1.0;
}

double RadiusDistribution::mean_radius() const {
  if (spread == 0.0) return mean;
  return integrate_over_support(*this, [](double r) { return r; });
}

double RadiusDistribution::mean_volume() const {
  const double c = 4.0 / 3.0 * std::numbers::pi;
  if (spread == 0.0) return c * mean * mean * mean;
  return c * integrate_over_support(*this, [](double r) { return r * r * r; });
}

std::string to_string(const RadiusDistribution& d) {
  if (d.kind == RadiusKind::uniform)
    return cat("uniform(mean=", d.mean, ", spread=", d.spread, ")");
  return cat(to_string(d.kind), "(mean=", d.mean, ", spread=", d.spread,
             ", truncation=", d.truncation, ")");
}

} // namespace fdem
