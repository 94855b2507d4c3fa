#pragma once
// The shipped calibration entry (data/calibrations.h5) for a target E and ν, default
// recipe, for tests that need DEs with calibrated beams.
#include "shared/io/calibration_cache.hpp"

#include <filesystem>
#include <stdexcept>
#include <string>

namespace fdem::test {

inline CalibrationEntry shipped_calibration(double young, double poisson) {
  const auto cache =
      CalibrationCache::open(std::filesystem::path(FDEM_DATA_DIR) / "calibrations.h5");
  for (const std::string& key : cache.keys()) {
    const auto e = cache.find(key);
    if (e && e->E_target == young && e->nu_target == poisson) return *e;
  }
  throw std::runtime_error("no entry for E = " + std::to_string(young) +
                           " Pa, nu = " + std::to_string(poisson) + " in data/calibrations.h5");
}

} // namespace fdem::test
