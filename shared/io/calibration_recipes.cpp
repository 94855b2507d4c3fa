#include "shared/io/calibration_recipes.hpp"

#include "shared/util/error.hpp"
#include "shared/util/version.hpp"

namespace fdem::calibration {

std::vector<std::string> recipe_names() {
  return {"default", "bulk", "narrow", "lognormal"};
}

CalibrationRecipe recipe_by_name(const std::string& name) {
  CalibrationRecipe r;
  r.name = name;
  r.cooker_version = version();
  r.coordination_target = 6.2;
  r.radius_distribution = "uniform";
  r.radius_spread = 0.25;
  // default counts the coordination over all spheres: measured, its blocks' E at fixed micro
  // parameters varies least with block size (docs/calibration.md, size study), because the
  // bulk's extra coordination in small blocks makes up for their larger, softer wall layer.
  // bulk counts it over the bulk only: the same bulk coordination at every size, but then the
  // blocks are the softer the smaller they are, their wall layer weighing more.
  r.coordination_scope = "all";
  if (name == "bulk") {
    r.coordination_scope = "bulk";
  } else if (name == "narrow") {
    r.radius_spread = 0.10;
  } else if (name == "lognormal") {
    r.radius_distribution = "lognormal";
  } else if (name != "default") {
    throw_input("packing recipe '", name,
                "' is unknown; allowed: default, bulk, narrow, lognormal");
  }
  return r;
}

} // namespace fdem::calibration
