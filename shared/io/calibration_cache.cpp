#include "shared/io/calibration_cache.hpp"

#include "shared/io/atomic_file.hpp"
#include "shared/io/h5.hpp"
#include "shared/io/text.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace fdem {

namespace fs = std::filesystem;

namespace {

constexpr const char* format_name = calibration_cache_format;
constexpr std::int64_t format_version = calibration_cache_format_version;

bool all_of_charset(const std::string& s, std::string_view extra) {
  for (const char c : s) {
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
    if (!alnum && extra.find(c) == std::string_view::npos) return false;
  }
  return !s.empty();
}

std::string entry_group(const std::string& key) {
  return "/entries/" + key;
}

// "" if v is acceptable, else "attribute <name> = <v>, expected <what>".
std::string check(const char* name, double v, bool ok, const char* what) {
  return ok ? std::string() : cat("attribute ", name, " = ", v, ", expected ", what);
}
bool positive(double v) {
  return std::isfinite(v) && v > 0.0;
}
bool non_negative(double v) {
  return std::isfinite(v) && v >= 0.0;
}
bool poisson(double v) {
  return std::isfinite(v) && v > -1.0 && v < 0.5;
}

// Opens an existing cache file and checks it is one.
h5::File open_cache(const fs::path& file, bool writable) {
  h5::File f = writable ? h5::File::open_rw(file) : h5::File::open_read(file);
  const std::string name = file.string();
  // Before the format is believed. A root without a seal is a cache from before the
  // checksums (calibration_cache.hpp): accepted, its entries warn one by one.
  (void)f.verify_attributes("/");
  if (f.has_attribute("/", "format")) {
    if (f.attribute_class("/", "format") != h5::ElementClass::string ||
        f.read_attribute_string("/", "format") != format_name)
      throw_input(name, ": not a calibration cache (attribute format on / is not '", format_name,
                  "')");
  } else if (!f.is_group("/entries")) {
    throw_input(name, ": not a calibration cache (no format attribute and no /entries group)");
  }
  const std::int64_t found =
      f.has_attribute("/", "format_version") ? f.read_attribute_int64("/", "format_version") : 1;
  if (found > format_version)
    throw_input(name, ": calibration cache format_version ", found,
                " is newer than this program reads (", format_version, ")");
  if (found < format_version)
    throw_input(name, ": calibration cache format_version ", found, " is older than ",
                format_version,
                ": its entries have no coordination scope and no bond gap factor (recorded since "
                "format 2) and are not used; move the file away and recalibrate into a new one");
  return f;
}

constexpr const char* keys_attribute = "entry_keys";

// The entry groups there are, sorted.
std::vector<std::string> entry_groups(const h5::File& f) {
  return f.exists("/entries") ? f.children("/entries") : std::vector<std::string>{};
}

// The keys as the sealed list on / has them (one per line), checked against the groups:
// damage to the links of /entries would otherwise make an entry vanish quietly. A root
// without the list is from before it: the groups are the keys.
std::vector<std::string> listed_keys(const h5::File& f) {
  std::vector<std::string> groups = entry_groups(f);
  if (!f.has_attribute("/", keys_attribute)) return groups;
  std::vector<std::string> listed;
  const std::string text = f.read_attribute_string("/", keys_attribute);
  for (std::size_t start = 0; start < text.size();) {
    const std::size_t eol = text.find('\n', start);
    listed.push_back(text.substr(start, eol - start));
    if (eol == std::string::npos) break;
    start = eol + 1;
  }
  if (listed != groups)
    throw_input(f.path().string(), ": the groups under /entries are not the entries listed in "
                                   "attribute entry_keys of / (the file was changed or damaged "
                                   "after it was written)");
  return listed;
}

std::string keys_text(const std::vector<std::string>& keys) {
  std::string text;
  for (const std::string& k : keys) text += (text.empty() ? "" : "\n") + k;
  return text;
}

CalibrationEntry read_entry(const h5::File& f, const std::string& key) {
  const std::string g = entry_group(key);
  if (!f.verify_attributes(g))
    log::warn(f.path().string(), ": entry ", key,
              " has no checksum (calibrated before checksums were kept): its values cannot be "
              "checked for damage");
  CalibrationEntry e;
  e.key = f.read_attribute_string(g, "key");
  e.recipe.name = f.read_attribute_string(g, "recipe_name");
  e.recipe.radius_distribution = f.read_attribute_string(g, "recipe_radius_distribution");
  e.recipe.radius_spread = f.read_attribute_double(g, "recipe_radius_spread");
  e.recipe.coordination_target = f.read_attribute_double(g, "recipe_coordination_target");
  e.recipe.coordination_scope = f.read_attribute_string(g, "recipe_coordination_scope");
  e.recipe.cooker_version = f.read_attribute_string(g, "recipe_cooker_version");
  e.nu_mu = f.read_attribute_double(g, "nu_mu");
  e.E_target = f.read_attribute_double(g, "E_target");
  e.nu_target = f.read_attribute_double(g, "nu_target");
  e.E_mu = f.read_attribute_double(g, "E_mu");
  e.r_mu = f.read_attribute_double(g, "r_mu");
  e.E = f.read_attribute_double(g, "E");
  e.nu = f.read_attribute_double(g, "nu");
  e.E_spread = f.read_attribute_double(g, "E_spread");
  e.nu_spread = f.read_attribute_double(g, "nu_spread");
  e.bond_gap_factor = f.read_attribute_double(g, "bond_gap_factor");
  e.bond_gap_factor_spread = f.read_attribute_double(g, "bond_gap_factor_spread");
  e.failure_strain = f.read_attribute_double(g, "failure_strain");
  e.tensile_strength_target = f.read_attribute_double(g, "tensile_strength_target");
  e.n_particles = f.read_attribute_int64(g, "n_particles");
  e.n_seeds = f.read_attribute_int64(g, "n_seeds");
  const std::vector<double> b = f.read_attribute_doubles(g, "block_size", 3);
  e.block_size = Vec3(b[0], b[1], b[2]);
  e.version = f.read_attribute_string(g, "version");
  e.config = f.read_attribute_string(g, "config");
  e.created = f.read_attribute_string(g, "created");
  return e;
}

void write_entry(h5::File& f, const CalibrationEntry& e) {
  const std::string g = entry_group(e.key);
  if (f.exists(g)) f.remove(g);
  f.create_group(g);
  f.write_attribute(g, "key", e.key);
  f.write_attribute(g, "recipe_name", e.recipe.name);
  f.write_attribute(g, "recipe_radius_distribution", e.recipe.radius_distribution);
  f.write_attribute(g, "recipe_radius_spread", e.recipe.radius_spread);
  f.write_attribute(g, "recipe_coordination_target", e.recipe.coordination_target);
  f.write_attribute(g, "recipe_coordination_scope", e.recipe.coordination_scope);
  f.write_attribute(g, "recipe_cooker_version", e.recipe.cooker_version);
  f.write_attribute(g, "nu_mu", e.nu_mu);
  f.write_attribute(g, "E_target", e.E_target);
  f.write_attribute(g, "nu_target", e.nu_target);
  f.write_attribute(g, "E_mu", e.E_mu);
  f.write_attribute(g, "r_mu", e.r_mu);
  f.write_attribute(g, "E", e.E);
  f.write_attribute(g, "nu", e.nu);
  f.write_attribute(g, "E_spread", e.E_spread);
  f.write_attribute(g, "nu_spread", e.nu_spread);
  f.write_attribute(g, "bond_gap_factor", e.bond_gap_factor);
  f.write_attribute(g, "bond_gap_factor_spread", e.bond_gap_factor_spread);
  f.write_attribute(g, "failure_strain", e.failure_strain);
  f.write_attribute(g, "tensile_strength_target", e.tensile_strength_target);
  f.write_attribute(g, "n_particles", std::int64_t(e.n_particles));
  f.write_attribute(g, "n_seeds", std::int64_t(e.n_seeds));
  const double b[3] = {e.block_size.x(), e.block_size.y(), e.block_size.z()};
  f.write_attribute(g, "block_size", std::span<const double>(b));
  f.write_attribute(g, "version", e.version);
  f.write_attribute(g, "config", e.config);
  f.write_attribute(g, "created", e.created);
  f.seal_attributes(g);
}

} // namespace

std::string recipe_key(const CalibrationRecipe& r) {
  if (!all_of_charset(r.name, "._-"))
    throw_input("calibration recipe name '", r.name,
                "' is not allowed: use letters, digits, '.', '_' and '-'");
  if (!all_of_charset(r.cooker_version, "._-+"))
    throw_input("calibration recipe '", r.name, "': cooker version '", r.cooker_version,
                "' is not allowed: use letters, digits, '.', '_', '-' and '+'");
  if (r.radius_distribution != "uniform" && r.radius_distribution != "normal" &&
      r.radius_distribution != "lognormal")
    throw_input("calibration recipe '", r.name, "': radius distribution '", r.radius_distribution,
                "' is not one of uniform, normal, lognormal");
  if (r.coordination_scope != "all" && r.coordination_scope != "bulk")
    throw_input("calibration recipe '", r.name, "': coordination scope '", r.coordination_scope,
                "' is not one of all, bulk");
  return cat("recipe=", r.name, ",cooker=", r.cooker_version, ",dist=", r.radius_distribution,
             ",spread=", shortest_double(r.radius_spread),
             ",z=", shortest_double(r.coordination_target), ",scope=", r.coordination_scope);
}

std::string calibration_key(const CalibrationRecipe& recipe, double nu_mu, double E_target,
                            double nu_target) {
  return cat(recipe_key(recipe), ",nu_mu=", shortest_double(nu_mu),
             ",E=", shortest_double(E_target), ",nu=", shortest_double(nu_target));
}

std::string iso_time_utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buf;
}

std::string calibration_entry_problem(const CalibrationEntry& e) {
  std::string key;
  try {
    key = calibration_key(e.recipe, e.nu_mu, e.E_target, e.nu_target);
  } catch (const InputError& err) {
    return err.what();
  }
  if (e.key != key)
    return cat("key '", e.key, "' does not match the entry's recipe and targets, which give '", key,
               "'");
  const std::string problems[] = {
      check("recipe_radius_spread", e.recipe.radius_spread, non_negative(e.recipe.radius_spread),
            "a finite value >= 0"),
      check("recipe_coordination_target", e.recipe.coordination_target,
            non_negative(e.recipe.coordination_target), "a finite value >= 0"),
      check("nu_mu", e.nu_mu, std::isfinite(e.nu_mu) && e.nu_mu > -1.0 && e.nu_mu <= 0.5,
            "a value in (-1, 0.5]"),
      check("E_target", e.E_target, positive(e.E_target), "a finite value > 0"),
      check("nu_target", e.nu_target, poisson(e.nu_target), "a value in (-1, 0.5)"),
      check("E_mu", e.E_mu, positive(e.E_mu), "a finite value > 0"),
      check("r_mu", e.r_mu, positive(e.r_mu), "a finite value > 0"),
      check("E", e.E, positive(e.E), "a finite value > 0"),
      check("nu", e.nu, poisson(e.nu), "a value in (-1, 0.5)"),
      check("E_spread", e.E_spread, non_negative(e.E_spread), "a finite value >= 0"),
      check("nu_spread", e.nu_spread, non_negative(e.nu_spread), "a finite value >= 0"),
      check("bond_gap_factor", e.bond_gap_factor,
            non_negative(e.bond_gap_factor) && e.bond_gap_factor < 1.0, "a value in [0, 1)"),
      check("bond_gap_factor_spread", e.bond_gap_factor_spread,
            non_negative(e.bond_gap_factor_spread), "a finite value >= 0"),
      check("failure_strain", e.failure_strain,
            std::isnan(e.failure_strain) || positive(e.failure_strain),
            "a finite value > 0, or NaN when not calibrated"),
      check("tensile_strength_target", e.tensile_strength_target,
            std::isnan(e.tensile_strength_target) || positive(e.tensile_strength_target),
            "a finite value > 0, or NaN when there is none"),
      check("n_particles", double(e.n_particles), e.n_particles > 0, "a count > 0"),
      check("n_seeds", double(e.n_seeds), e.n_seeds > 0, "a count > 0"),
  };
  for (const std::string& p : problems)
    if (!p.empty()) return p;
  for (int c = 0; c < 3; ++c)
    if (!positive(e.block_size[c]))
      return cat("attribute block_size = (", e.block_size.x(), ", ", e.block_size.y(), ", ",
                 e.block_size.z(), "), expected finite edges > 0");
  return {};
}

CalibrationCache CalibrationCache::open(const fs::path& file) {
  std::error_code ec;
  if (fs::exists(file, ec)) (void)open_cache(file, false);
  return CalibrationCache(file);
}

std::vector<std::string> CalibrationCache::keys() const {
  std::error_code ec;
  if (!fs::exists(path_, ec)) return {};
  const h5::File f = open_cache(path_, false);
  return listed_keys(f);
}

std::optional<CalibrationEntry> CalibrationCache::find(const std::string& key) const {
  // A key with '/' would address a nested group, "." and ".." are not names.
  if (key.empty() || key == "." || key == ".." || key.find('/') != std::string::npos)
    return std::nullopt;
  std::error_code ec;
  if (!fs::exists(path_, ec)) return std::nullopt;
  const h5::File f = open_cache(path_, false);
  const std::vector<std::string> keys = listed_keys(f);
  if (!std::binary_search(keys.begin(), keys.end(), key)) return std::nullopt;
  CalibrationEntry e = read_entry(f, key);
  if (e.key != key)
    throw_input(path_.string(), ": entry ", key, ": attribute key is '", e.key,
                "', expected the entry's group name");
  if (const std::string problem = calibration_entry_problem(e); !problem.empty())
    throw_input(path_.string(), ": entry ", key, ": ", problem);
  return e;
}

void CalibrationCache::put(CalibrationEntry entry) {
  const std::string key =
      calibration_key(entry.recipe, entry.nu_mu, entry.E_target, entry.nu_target);
  if (entry.key.empty()) entry.key = key;
  if (entry.created.empty()) entry.created = iso_time_utc_now();
  if (const std::string problem = calibration_entry_problem(entry); !problem.empty())
    throw_input("calibration entry for ", path_.string(), ": ", problem);

  write_atomically(path_, [&](const fs::path& tmp) {
    std::error_code ec;
    h5::File f = [&] {
      if (fs::exists(path_, ec)) {
        (void)open_cache(path_, false); // refuse to modify something that is not a cache
        fs::copy_file(path_, tmp, fs::copy_options::overwrite_existing);
        return h5::File::open_rw(tmp);
      }
      return h5::File::create(tmp);
    }();
    f.write_attribute("/", "format", format_name);
    f.write_attribute("/", "format_version", format_version);
    f.create_group("/entries");
    write_entry(f, entry);
    f.write_attribute("/", keys_attribute, keys_text(f.children("/entries")));
    f.seal_attributes("/");
    f.close();
  });
}

std::string to_json(const CalibrationEntry& e) {
  const CalibrationRecipe& r = e.recipe;
  return cat("{\"key\":", json_string(e.key),                                         //
             ",\"recipe\":{\"name\":", json_string(r.name),                           //
             ",\"radius_distribution\":", json_string(r.radius_distribution),         //
             ",\"radius_spread\":", json_number(r.radius_spread),                     //
             ",\"coordination_target\":", json_number(r.coordination_target),         //
             ",\"coordination_scope\":", json_string(r.coordination_scope),           //
             ",\"cooker_version\":", json_string(r.cooker_version), "}",              //
             ",\"nu_mu\":", json_number(e.nu_mu),                                     //
             ",\"E_target\":", json_number(e.E_target),                               //
             ",\"nu_target\":", json_number(e.nu_target),                             //
             ",\"E_mu\":", json_number(e.E_mu),                                       //
             ",\"r_mu\":", json_number(e.r_mu),                                       //
             ",\"E\":", json_number(e.E),                                             //
             ",\"nu\":", json_number(e.nu),                                           //
             ",\"E_spread\":", json_number(e.E_spread),                               //
             ",\"nu_spread\":", json_number(e.nu_spread),                             //
             ",\"bond_gap_factor\":", json_number(e.bond_gap_factor),                 //
             ",\"bond_gap_factor_spread\":", json_number(e.bond_gap_factor_spread),   //
             ",\"failure_strain\":", json_number(e.failure_strain),                   //
             ",\"tensile_strength_target\":", json_number(e.tensile_strength_target), //
             ",\"n_particles\":", e.n_particles,                                      //
             ",\"n_seeds\":", e.n_seeds,                                              //
             ",\"block_size\":[", json_number(e.block_size.x()), ",",                 //
             json_number(e.block_size.y()), ",", json_number(e.block_size.z()), "]",  //
             ",\"version\":", json_string(e.version),                                 //
             ",\"created\":", json_string(e.created),                                 //
             ",\"config\":", json_string(e.config), "}");
}

} // namespace fdem
