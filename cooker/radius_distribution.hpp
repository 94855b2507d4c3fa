#pragma once
// Particle radius distributions of the cooker: uniform `mean ± spread`,
// normal and log-normal, truncated so that every radius is positive and the
// cell list stays efficient. `spread` is relative to `mean` (the packing file's attribute
// radius_spread, shared/io/packing.hpp): the half-width of the uniform law, the coefficient
// of variation (std dev / mean) of the normal and log-normal laws.

#include "cooker/random.hpp"

#include <string>
#include <string_view>

namespace fdem {

enum class RadiusKind { uniform, normal, lognormal };

const char* to_string(RadiusKind kind);
// Throws InputError naming the allowed values.
RadiusKind radius_kind_from_string(std::string_view name);

struct RadiusDistribution {
  RadiusKind kind = RadiusKind::uniform;
  double mean = 0.0;       // m; the centre (uniform) or mean of the untruncated law
  double spread = 0.0;     // relative: half-width (uniform) or std dev / mean
  double truncation = 2.0; // normal, log-normal: keep |z| ≤ truncation (z in log space
                           // for the log-normal); unused for uniform

  // Throws InputError with the offending value and the allowed range.
  void validate() const;

  // Support [r_min, r_max] of the truncated law.
  double r_min() const;
  double r_max() const;

  // One radius; draws only from `rng`, so a seed fixes the sequence.
  double sample(cooker::Rng& rng) const;

  // Of the truncated law.
  double pdf(double r) const;
  double cdf(double r) const;
  double mean_radius() const;
  double mean_volume() const; // E[4/3 π r³]
};

// "uniform(mean=1e-3, spread=0.25)" for logs and the stored configuration.
std::string to_string(const RadiusDistribution& d);

} // namespace fdem
