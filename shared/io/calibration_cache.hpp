#pragma once
// The calibration cache (docs/calibration.md): one HDF5 file, one group per
// calibrated micro-parameter set, keyed by what changes the answer (the packing
// recipe and its version, ν_μ, target E and ν). calibrate writes it, the solver
// reads it and never re-calibrates.
//
// Layout:
//   attributes on /:  format = "fdem calibration cache", format_version = 2,
//                     entry_keys (the keys of /entries, sorted, one per line),
//                     attributes_crc32
//   /entries/<key>/   a group whose attributes are the entry's fields:
//     key, recipe_name, recipe_radius_distribution, recipe_radius_spread,
//     recipe_coordination_target, recipe_coordination_scope,
//     recipe_cooker_version, nu_mu, E_target, nu_target, E_mu, r_mu, E, nu,
//     E_spread, nu_spread, bond_gap_factor, bond_gap_factor_spread,
//     failure_strain, tensile_strength_target, n_particles, n_seeds,
//     block_size (3 doubles), version, config, created, attributes_crc32
//   attributes_crc32 on / and on each entry is the seal of the others
//   (h5::File::seal_attributes, docs/reliability.md).
//
// Checksums: a flipped bit in a stored value of an entry (E_mu, r_mu, ...) or of the
// root is an InputError naming the file, the entry's group and the attribute, checked
// by find() each time it reads an entry; entry groups that are not the ones entry_keys
// lists (a damaged link makes an entry vanish) are an InputError of keys() and find(). Entries and
// roots without a seal were written before the checksums: they are used as before, each entry read
// with a warning that it cannot be checked (a calibration takes hours; such an entry becomes sealed
// when calibrate writes it again). data/calibrations.h5 was rewritten through this reader and
// writer (values unchanged) when the checksums came, so it is sealed.
//
// Format 1 (before the coordination scope and the bond gap factor) is refused
// as a whole with a message saying so: its entries were packed with the mean
// coordination over all spheres and carry no ε, so nothing in it could be used
// the way format 2 entries are; recalibrate into a new file.
//
// Entries are scale-free: r_μ is relative to the particles' mean radius, E_μ
// does not depend on absolute size, block_size is in units of the mean radius.

#include "shared/geometry/types.hpp"

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace fdem {

inline constexpr const char* calibration_cache_format = "fdem calibration cache";
inline constexpr std::int64_t calibration_cache_format_version = 2;

// How the reference block was packed: what makes two packings statistically
// the same.
struct CalibrationRecipe {
  std::string name = "default";                // letters, digits, '.', '_', '-'
  std::string radius_distribution = "uniform"; // "uniform", "normal" or "lognormal"
  double radius_spread = 0.0;                  // relative, as PackingMeta::radius_spread
  double coordination_target = 0.0;            // mean bonds per particle aimed at
  // Over which particles coordination_target is the mean (the cooker's
  // CoordinationScope): "all", or "bulk" (depth ≥ 4 mean radii below the wall).
  std::string coordination_scope = "all";
  std::string cooker_version; // letters, digits, '.', '_', '-', '+'
};

struct CalibrationEntry {
  std::string key; // calibration_key(recipe, nu_mu, E_target, nu_target)
  CalibrationRecipe recipe;
  double nu_mu = 0.0;    // beam Poisson ratio (input of the fit)
  double E_target = 0.0; // Pa
  double nu_target = 0.0;
  double E_mu = 0.0;      // fitted beam Young's modulus, Pa
  double r_mu = 0.0;      // fitted beam radius / mean particle radius
  double E = 0.0;         // achieved macroscopic E (mean over seeds), Pa
  double nu = 0.0;        // achieved macroscopic ν (mean over seeds)
  double E_spread = 0.0;  // standard deviation over seeds, Pa
  double nu_spread = 0.0; // standard deviation over seeds
  // The bond gap factor ε the recipe's automatic rule found on the reference
  // blocks (mean and standard deviation over seeds): packing a region with this
  // fixed ε gives it the calibrated micro-structure whatever its size.
  double bond_gap_factor = std::numeric_limits<double>::quiet_NaN();
  double bond_gap_factor_spread = std::numeric_limits<double>::quiet_NaN();
  double failure_strain =
      std::numeric_limits<double>::quiet_NaN(); // beam axial; NaN: not calibrated
  double tensile_strength_target = std::numeric_limits<double>::quiet_NaN(); // Pa; NaN: none
  Index n_particles = 0;                                                     // per reference block
  Index n_seeds = 0;
  Vec3 block_size = Vec3::Zero(); // reference block edges / mean radius
  std::string version;            // tool version that calibrated
  std::string config;             // the full resolved configuration, as text
  std::string created;            // ISO 8601 UTC, e.g. "2024-05-01T12:00:00Z"
};

// The recipe part of a key:
//   "recipe=<name>,cooker=<cooker_version>,dist=<distribution>,spread=<s>,z=<z>,
//    scope=<coordination_scope>"
// Numbers are written in their shortest round-trip form (0.3, 2e+11), so equal
// inputs give equal keys on every machine. Keys use only letters, digits and
// ".,=+-_": safe as HDF5 group names and on a shell command line. InputError if
// the name, version or distribution uses anything else, or the scope is not
// "all" or "bulk".
std::string recipe_key(const CalibrationRecipe& recipe);

// recipe_key(recipe) + ",nu_mu=<ν_μ>,E=<E>,nu=<ν>", e.g.
//   "recipe=default,cooker=0.1.0,dist=uniform,spread=0.2,z=6,scope=bulk,nu_mu=0.3,E=2e+11,
//    nu=0.3"
std::string calibration_key(const CalibrationRecipe& recipe, double nu_mu, double E_target,
                            double nu_target);

// Current UTC time, "YYYY-MM-DDTHH:MM:SSZ".
std::string iso_time_utc_now();

// Checks an entry's values (positive moduli, ν in (-1, 0.5), counts > 0, ...)
// and that its key matches its recipe and targets. Returns what is wrong, or
// an empty string.
std::string calibration_entry_problem(const CalibrationEntry& entry);

class CalibrationCache {
public:
  // A missing file is an empty cache (put() creates it). An existing file that
  // is not HDF5, not a calibration cache, or of another format version
  // (format 1: older than the coordination scope and bond gap factor) is an
  // InputError.
  static CalibrationCache open(const std::filesystem::path& file);

  const std::filesystem::path& path() const { return path_; }

  // Sorted.
  std::vector<std::string> keys() const;

  // nullopt if there is no such entry. A corrupt entry (attribute missing or of
  // the wrong type, a value out of range, a key that does not match its
  // fields) is an InputError naming the file, the entry and the attribute.
  std::optional<CalibrationEntry> find(const std::string& key) const;

  // Adds or replaces the entry, rewriting the file atomically (the old file is
  // copied and modified beside it, then renamed over). Fills an empty `key`
  // and `created`; a non-empty key that does not match the fields, or values
  // that calibration_entry_problem refuses, are an InputError.
  void put(CalibrationEntry entry);

private:
  explicit CalibrationCache(std::filesystem::path file) : path_(std::move(file)) {}
  std::filesystem::path path_;
};

// One JSON object on one line (calibrate --json): key, recipe{name,
// radius_distribution, radius_spread, coordination_target, coordination_scope,
// cooker_version}, nu_mu, E_target, nu_target, E_mu, r_mu, E, nu, E_spread,
// nu_spread, bond_gap_factor, bond_gap_factor_spread, failure_strain,
// tensile_strength_target, n_particles, n_seeds, block_size [x, y, z], version,
// created, config. Non-finite numbers are null.
std::string to_json(const CalibrationEntry& entry);

} // namespace fdem
