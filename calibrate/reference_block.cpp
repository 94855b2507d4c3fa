#include "calibrate/reference_block.hpp"

#include "cooker/cook.hpp"
#include "cooker/primitive_shells.hpp"
#include "shared/util/error.hpp"
#include "shared/util/version.hpp"

#include <cmath>

namespace fdem::calibration {

namespace {

RadiusDistribution radius_law(const CalibrationRecipe& recipe, double radius_mean) {
  RadiusDistribution law;
  law.kind = radius_kind_from_string(recipe.radius_distribution);
  law.mean = radius_mean;
  law.spread = recipe.radius_spread;
  law.validate();
  return law;
}

// The cooker fills the box as if it were offset inward by κ r̄ (CookConfig::
// wall_layer_factor) at the bulk fraction; aim at that.
constexpr double wall_layer_factor = 0.5;

} // namespace

void BlockOptions::validate() const {
  if (particles < 200 || particles > 2'000'000)
    throw_input("reference block of ", particles, " particles: allowed 200 to 2000000");
  if (!(std::isfinite(aspect) && aspect >= 1.0 && aspect <= 10.0))
    throw_input("reference block aspect ratio ", aspect, ": allowed [1, 10]");
  if (!(std::isfinite(radius_mean) && radius_mean > 0.0))
    throw_input("reference block mean radius ", radius_mean, " m: allowed > 0");
  if (!(std::isfinite(volume_fraction) && volume_fraction >= 0.3 && volume_fraction <= 0.64))
    throw_input("reference block volume fraction ", volume_fraction, ": allowed [0.3, 0.64]");
}

Vec3 block_edges(const CalibrationRecipe& recipe, const BlockOptions& options) {
  options.validate();
  const RadiusDistribution law = radius_law(recipe, options.radius_mean);
  const double layer = 2.0 * wall_layer_factor * law.mean_radius();
  const double target_volume =
      double(options.particles) * law.mean_volume() / options.volume_fraction;
  // a from (a − 2κr̄)² (α a − 2κr̄) = V by fixed point from the layer-free guess.
  double a = std::cbrt(target_volume / options.aspect);
  for (int k = 0; k < 50; ++k) {
    const double inner = (a - layer) * (a - layer) * (options.aspect * a - layer);
    a *= std::cbrt(target_volume / inner);
  }
  return Vec3(a, a, options.aspect * a);
}

ReferenceBlock pack_reference_block(const CalibrationRecipe& recipe, const BlockOptions& options,
                                    std::uint64_t seed) {
  const Vec3 edges = block_edges(recipe, options);
  ReferenceBlock block;
  block.box.lo = -0.5 * edges;
  block.box.hi = 0.5 * edges;
  const Shell shell = make_box_shell(block.box.lo, block.box.hi);
  CookConfig config;
  config.radii = radius_law(recipe, options.radius_mean);
  config.seed = seed;
  config.volume_fraction = options.volume_fraction;
  config.coordination = recipe.coordination_target;
  config.coordination_scope = coordination_scope_from_string(recipe.coordination_scope);
  config.bond_gap_factor = options.bond_gap_factor;
  config.wall_layer_factor = wall_layer_factor;
  config.quality_samples = 0; // the block's quality is the calibration's result itself
  config.threads = options.threads;
  CookResult cooked = [&] {
    try {
      return cook(shell, config);
    } catch (const InputError& e) {
      throw_input("reference block of ", options.particles, " spheres (recipe '", recipe.name,
                  "'): ", e.what());
    }
  }();
  block.packing = std::move(cooked.packing);
  block.cook_seconds = cooked.seconds.total;
  return block;
}

} // namespace fdem::calibration
