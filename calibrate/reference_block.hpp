#pragma once
// The calibration's reference block (paper sec. 3: "a simple geometric reference
// shape"): a box of square cross-section and aspect ratio `aspect` along z, packed by the
// cooker with a named packing recipe. The recipe is what the cache key names (radius
// distribution and spread, target coordination, cooker version); everything else here
// (size, seed, absolute radius) only changes a statistically equivalent packing.

#include "shared/io/calibration_cache.hpp"
#include "shared/io/calibration_recipes.hpp"
#include "shared/io/packing.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace fdem::calibration {

// The packing recipes (recipe_by_name, recipe_names) live in shared/io/calibration_recipes.hpp.

struct BlockOptions {
  Index particles = 10'000;  // aimed at; the cooker's count is within a few % of it
  double aspect = 2.0;       // length along z / edge of the square cross-section
  double radius_mean = 1e-3; // m; results are scale-free, this only fixes the units
  double volume_fraction = 0.62;
  // A fixed bond gap factor ε instead of the recipe's coordination rule: how the solver packs
  // regions with a calibration entry's ε (the size study measures what that gives).
  std::optional<double> bond_gap_factor;
  int threads = 0; // cooker threads (≤ 0: OpenMP default); never changes the packing

  void validate() const;
};

struct ReferenceBlock {
  Packing packing;
  Box3 box; // the packed box
  double cook_seconds = 0.0;
};

// Packs the block for one seed. InputError for a bad recipe or options (a block too small
// for its recipe's bulk scope among them), RuntimeError if the cooker fails.
ReferenceBlock pack_reference_block(const CalibrationRecipe& recipe, const BlockOptions& options,
                                    std::uint64_t seed);

// The block's edges for `options` (before packing).
Vec3 block_edges(const CalibrationRecipe& recipe, const BlockOptions& options);

} // namespace fdem::calibration
