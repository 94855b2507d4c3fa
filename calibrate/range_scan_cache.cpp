#include "calibrate/range_scan_cache.hpp"

#include "shared/io/atomic_file.hpp"
#include "shared/io/h5.hpp"
#include "shared/io/text.hpp"
#include "shared/util/error.hpp"
#include "shared/util/version.hpp"

#include <cmath>

namespace fdem::calibration {

namespace fs = std::filesystem;

namespace {

// The cache file's format attributes (calibration_cache.hpp, "Layout").
constexpr const char* format_name = calibration_cache_format;
constexpr std::int64_t format_version = calibration_cache_format_version;

std::string group_of(const std::string& key) {
  return "/range_scans/" + key;
}

} // namespace

std::string range_scan_key(const CalibrationRecipe& recipe, double nu_mu, const BlockOptions& block,
                           std::uint64_t first_seed, int seeds, const ScanOptions& scan,
                           const TensionTestOptions& test) {
  return cat(recipe_key(recipe), ",nu_mu=", shortest_double(nu_mu), ",n=", block.particles,
             ",aspect=", shortest_double(block.aspect),
             ",phi=", shortest_double(block.volume_fraction), ",seeds=", first_seed, "+", seeds,
             ",r_mu=", shortest_double(scan.r_mu_min), "_", shortest_double(scan.r_mu_max),
             ",points=", scan.points, ",slab=", shortest_double(test.end_slab),
             ",central=", shortest_double(test.central_fraction),
             ",margin=", shortest_double(test.lateral_margin));
}

std::optional<NuRangeScan> find_range_scan(const fs::path& cache, const std::string& key) {
  std::error_code ec;
  if (!fs::exists(cache, ec)) return std::nullopt;
  const h5::File f = h5::File::open_read(cache);
  const std::string g = group_of(key);
  if (!f.is_group(g)) return std::nullopt;
  NuRangeScan s;
  s.r_mu = f.read_vector<double>(g + "/r_mu", h5::Dim("n"));
  const h5::Dim n("n", Index(s.r_mu.size()));
  s.nu = f.read_vector<double>(g + "/nu", n);
  s.young_unit = f.read_vector<double>(g + "/young_unit", n);
  const auto bad = [&](const std::string& what) {
    throw_input(cache.string(), ": range scan ", key, ": ", what);
  };
  if (s.r_mu.size() < 3) bad(cat("has ", s.r_mu.size(), " points, expected at least 3"));
  for (std::size_t k = 0; k < s.r_mu.size(); ++k) {
    if (!(std::isfinite(s.r_mu[k]) && s.r_mu[k] > 0.0) || !std::isfinite(s.nu[k]) ||
        !(std::isfinite(s.young_unit[k]) && s.young_unit[k] > 0.0))
      bad(cat("point ", k, " (r_mu = ", s.r_mu[k], ", nu = ", s.nu[k],
              ", young_unit = ", s.young_unit[k], ") is not finite and positive"));
    if (k > 0 && !(s.r_mu[k] > s.r_mu[k - 1])) bad(cat("r_mu is not ascending at point ", k));
  }
  return s;
}

void put_range_scan(const fs::path& cache, const std::string& key, const NuRangeScan& scan) {
  write_atomically(cache, [&](const fs::path& tmp) {
    std::error_code ec;
    h5::File f = [&] {
      if (fs::exists(cache, ec)) {
        (void)CalibrationCache::open(cache); // refuse to modify something that is not a cache
        fs::copy_file(cache, tmp, fs::copy_options::overwrite_existing);
        return h5::File::open_rw(tmp);
      }
      h5::File created = h5::File::create(tmp);
      created.write_attribute("/", "format", format_name);
      created.write_attribute("/", "format_version", format_version);
      created.create_group("/entries");
      return created;
    }();
    const std::string g = group_of(key);
    if (f.exists(g)) f.remove(g);
    f.create_group(g);
    f.write(g + "/r_mu", std::span<const double>(scan.r_mu));
    f.write(g + "/nu", std::span<const double>(scan.nu));
    f.write(g + "/young_unit", std::span<const double>(scan.young_unit));
    f.write_attribute(g, "key", key);
    f.write_attribute(g, "version", version());
    f.write_attribute(g, "created", iso_time_utc_now());
    f.close();
  });
}

} // namespace fdem::calibration
