#pragma once
// The built-in packing recipes a calibration entry is keyed by (calibration_cache.hpp):
// the radius law and spread, the target coordination and the cooker version. The
// calibrator packs its reference blocks with one, and the solver packs its DE regions with
// the recipe of the entry it uses, so both find the same entry.
#include "shared/io/calibration_cache.hpp"

#include <string>
#include <vector>

namespace fdem::calibration {

// All with coordination target 6.2 and the current cooker version: "default" (uniform
// radii ±25 %, coordination counted over all spheres), "bulk" (the same, counted over the
// bulk: coordination scope "bulk", blocks need some 700 spheres at least at aspect 2),
// "narrow" (uniform ±10 %, all), "lognormal" (log-normal, 25 % coefficient of variation,
// all). InputError naming the known ones.
CalibrationRecipe recipe_by_name(const std::string& name);
std::vector<std::string> recipe_names();

} // namespace fdem::calibration
