#pragma once
// The reachable-ν scans (micro_fit.hpp) kept beside the calibration entries, in the same
// HDF5 cache file (shared/io/calibration_cache.hpp), so that a target out of reach is
// refused at once, without packing a block:
//
//   /range_scans/<key>/   datasets r_mu, nu, young_unit (n) and attributes key, version,
//                         created
//
// The key is the recipe key plus everything else that changes the scan: ν_μ, block size
// and aspect, seeds, the scanned r_μ interval and the tension test's geometry options.
// CalibrationCache ignores this group (and keeps it when it rewrites the file).

#include "calibrate/micro_fit.hpp"

#include <filesystem>
#include <optional>
#include <string>

namespace fdem::calibration {

std::string range_scan_key(const CalibrationRecipe& recipe, double nu_mu, const BlockOptions& block,
                           std::uint64_t first_seed, int seeds, const ScanOptions& scan,
                           const TensionTestOptions& test);

// nullopt if the file or the scan is missing; InputError naming the file and the scan if it
// is there but malformed (wrong shapes, r_μ not ascending, non-finite values).
std::optional<NuRangeScan> find_range_scan(const std::filesystem::path& cache,
                                           const std::string& key);

// Adds or replaces the scan, atomically (copy, modify, rename). A new file is created as an
// empty calibration cache holding the scan.
void put_range_scan(const std::filesystem::path& cache, const std::string& key,
                    const NuRangeScan& scan);

} // namespace fdem::calibration
