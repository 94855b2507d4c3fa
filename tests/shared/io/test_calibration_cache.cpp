// The calibration cache: deterministic keys, put/find/keys round trips,
// replacement, refusal of corrupted or mismatched entries, and the JSON form
// that `calibrate --json` prints.

#include "shared/io/calibration_cache.hpp"
#include "shared/io/h5.hpp"
#include "shared/io/packing.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "tests/shared/io/flip_bit.hpp"
#include "tests/shared/io/io_test_util.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <string_view>

#include <cmath>
#include <cstdlib>

namespace fdem {
namespace {

using namespace fdem::testing;

CalibrationRecipe default_recipe() {
  CalibrationRecipe r;
  r.name = "default";
  r.radius_distribution = "uniform";
  r.radius_spread = 0.2;
  r.coordination_target = 6.0;
  r.coordination_scope = "bulk";
  r.cooker_version = "0.1.0";
  return r;
}

CalibrationEntry sample_entry(double E_target = 200e9, double nu_target = 0.3) {
  CalibrationEntry e;
  e.recipe = default_recipe();
  e.nu_mu = 0.3;
  e.E_target = E_target;
  e.nu_target = nu_target;
  e.E_mu = 1.234e12;
  e.r_mu = 0.5678;
  e.E = E_target + 2e8; // exact in binary
  e.nu = 0.298;
  e.E_spread = 1.5e9;
  e.nu_spread = 4e-3;
  e.bond_gap_factor = 0.0182;
  e.bond_gap_factor_spread = 0.002;
  e.failure_strain = std::numeric_limits<double>::quiet_NaN();
  e.tensile_strength_target = 400e6;
  e.n_particles = 10'123;
  e.n_seeds = 4;
  e.block_size = Vec3(20, 20, 40);
  e.version = "0.1.0";
  e.config = "E: 2e11\nnu: 0.3\nnote: \"quoted\" \\ back\tslash\x01";
  e.created = "2024-05-01T12:00:00Z";
  return e;
}

// YYYY-MM-DDTHH:MM:SSZ (no std::regex: GCC 12 warns inside it under sanitizers).
bool is_iso_utc(const std::string& s) {
  const std::string shape = "dddd-dd-ddTdd:dd:ddZ";
  if (s.size() != shape.size()) return false;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (shape[i] == 'd' ? !std::isdigit(static_cast<unsigned char>(s[i])) : s[i] != shape[i])
      return false;
  return true;
}

TEST(CalibrationKey, IsDeterministicReadableAndGroupSafe) {
  const CalibrationRecipe r = default_recipe();
  const std::string key = calibration_key(r, 0.3, 200e9, 0.3);
  EXPECT_EQ(key,
            "recipe=default,cooker=0.1.0,dist=uniform,spread=0.2,z=6,scope=bulk,nu_mu=0.3,E=2e+11,"
            "nu=0.3");
  EXPECT_EQ(calibration_key(r, 0.3, 200e9, 0.3), key);
  EXPECT_EQ(key.rfind(recipe_key(r), 0), 0u); // the recipe part is a prefix
  EXPECT_TRUE(std::all_of(key.begin(), key.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) ||
           std::string_view(".,=+_-").find(c) != std::string_view::npos;
  })) << key;
  // Exact: values that differ in the last bit give different keys.
  EXPECT_NE(calibration_key(r, 0.3, 200e9, 0.1 + 0.2), key);
  EXPECT_NE(calibration_key(r, 0.3, 190e9, 0.3), key);
  EXPECT_NE(calibration_key(r, 0.25, 200e9, 0.3), key);
  CalibrationRecipe other = r;
  other.cooker_version = "0.2.0";
  EXPECT_NE(calibration_key(other, 0.3, 200e9, 0.3), key);
  other = r;
  other.radius_distribution = "lognormal";
  EXPECT_NE(calibration_key(other, 0.3, 200e9, 0.3), key);
  // The coordination scope changes the packing, hence the key: an entry calibrated with the
  // mean over all spheres is never found for the bulk scope, nor the other way round.
  other = r;
  other.coordination_scope = "all";
  EXPECT_NE(recipe_key(other), recipe_key(r));
  EXPECT_NE(calibration_key(other, 0.3, 200e9, 0.3), key);
  EXPECT_NE(recipe_key(other).find(",scope=all"), std::string::npos);
}

TEST(CalibrationKey, RefusesUnsafeNames) {
  CalibrationRecipe r = default_recipe();
  r.name = "my recipe/1";
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { calibration_key(r, 0.3, 1e9, 0.3); }),
                     "my recipe/1", "letters, digits");
  r = default_recipe();
  r.radius_distribution = "gamma";
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { recipe_key(r); }), "gamma",
                     "uniform, normal, lognormal");
  r = default_recipe();
  r.cooker_version = "";
  EXPECT_THROW(recipe_key(r), InputError);
  r = default_recipe();
  r.coordination_scope = "wall";
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { recipe_key(r); }), "wall", "all, bulk");
}

TEST(CalibrationCache, MissingFileIsAnEmptyCache) {
  const fs::path dir = scratch_dir("cache_missing");
  const CalibrationCache cache = CalibrationCache::open(dir / "cache.h5");
  EXPECT_TRUE(cache.keys().empty());
  EXPECT_FALSE(cache.find(calibration_key(default_recipe(), 0.3, 200e9, 0.3)).has_value());
  EXPECT_FALSE(fs::exists(dir / "cache.h5"));
}

void expect_same(const CalibrationEntry& a, const CalibrationEntry& b) {
  EXPECT_EQ(a.key, b.key);
  EXPECT_EQ(a.recipe.name, b.recipe.name);
  EXPECT_EQ(a.recipe.radius_distribution, b.recipe.radius_distribution);
  EXPECT_EQ(a.recipe.radius_spread, b.recipe.radius_spread);
  EXPECT_EQ(a.recipe.coordination_target, b.recipe.coordination_target);
  EXPECT_EQ(a.recipe.coordination_scope, b.recipe.coordination_scope);
  EXPECT_EQ(a.recipe.cooker_version, b.recipe.cooker_version);
  for (auto field :
       {&CalibrationEntry::nu_mu, &CalibrationEntry::E_target, &CalibrationEntry::nu_target,
        &CalibrationEntry::E_mu, &CalibrationEntry::r_mu, &CalibrationEntry::E,
        &CalibrationEntry::nu, &CalibrationEntry::E_spread, &CalibrationEntry::nu_spread,
        &CalibrationEntry::bond_gap_factor, &CalibrationEntry::bond_gap_factor_spread,
        &CalibrationEntry::failure_strain, &CalibrationEntry::tensile_strength_target}) {
    const double x = a.*field, y = b.*field;
    EXPECT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << x << " vs " << y;
  }
  EXPECT_EQ(a.n_particles, b.n_particles);
  EXPECT_EQ(a.n_seeds, b.n_seeds);
  EXPECT_EQ(a.block_size, b.block_size);
  EXPECT_EQ(a.version, b.version);
  EXPECT_EQ(a.config, b.config);
  EXPECT_EQ(a.created, b.created);
}

TEST(CalibrationCache, PutFindKeysRoundTrip) {
  const fs::path dir = scratch_dir("cache_roundtrip");
  CalibrationCache cache = CalibrationCache::open(dir / "cache.h5");
  CalibrationEntry steel = sample_entry(200e9, 0.3);
  CalibrationEntry kalthoff = sample_entry(190e9, 0.3);
  kalthoff.failure_strain = 1.2e-3;
  kalthoff.created.clear(); // put fills it
  cache.put(steel);
  cache.put(kalthoff);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"cache.h5"});

  steel.key = calibration_key(steel.recipe, steel.nu_mu, steel.E_target, steel.nu_target);
  const std::string kalthoff_key =
      calibration_key(kalthoff.recipe, kalthoff.nu_mu, kalthoff.E_target, kalthoff.nu_target);
  std::vector<std::string> expected{steel.key, kalthoff_key};
  std::sort(expected.begin(), expected.end());

  // A fresh handle sees what the file holds.
  const CalibrationCache again = CalibrationCache::open(dir / "cache.h5");
  EXPECT_EQ(again.keys(), expected);
  const auto s = again.find(steel.key);
  ASSERT_TRUE(s.has_value());
  expect_same(*s, steel);
  EXPECT_TRUE(std::isnan(s->failure_strain));
  const auto k = again.find(kalthoff_key);
  ASSERT_TRUE(k.has_value());
  EXPECT_EQ(k->failure_strain, 1.2e-3);
  EXPECT_TRUE(is_iso_utc(k->created)) << k->created;
  EXPECT_FALSE(again.find("recipe=nothing").has_value());
  EXPECT_FALSE(again.find("../entries").has_value());
}

TEST(CalibrationCache, PutReplacesAnEntry) {
  const fs::path file = scratch_dir("cache_replace") / "cache.h5";
  CalibrationCache cache = CalibrationCache::open(file);
  CalibrationEntry e = sample_entry();
  cache.put(e);
  cache.put(sample_entry(190e9, 0.3));
  e.E_mu = 9.87e11;
  e.r_mu = 0.4;
  e.n_seeds = 8;
  cache.put(e);
  EXPECT_EQ(cache.keys().size(), 2u);
  const auto back = cache.find(calibration_key(e.recipe, e.nu_mu, e.E_target, e.nu_target));
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->E_mu, 9.87e11);
  EXPECT_EQ(back->r_mu, 0.4);
  EXPECT_EQ(back->n_seeds, 8);
}

TEST(CalibrationCache, PutRefusesBadEntriesAndKeepsTheFile) {
  const fs::path dir = scratch_dir("cache_put_bad");
  CalibrationCache cache = CalibrationCache::open(dir / "cache.h5");
  cache.put(sample_entry());
  const std::string before = read_bytes(dir / "cache.h5");

  CalibrationEntry mismatched = sample_entry(190e9, 0.3);
  mismatched.key = calibration_key(mismatched.recipe, 0.3, 200e9, 0.3);
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { cache.put(mismatched); }), "does not match",
                     "E=1.9e+11");
  CalibrationEntry negative = sample_entry(190e9, 0.3);
  negative.E_mu = -1.0;
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { cache.put(negative); }), "E_mu = -1");
  CalibrationEntry no_particles = sample_entry(190e9, 0.3);
  no_particles.n_particles = 0;
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { cache.put(no_particles); }), "n_particles");
  CalibrationEntry no_gap = sample_entry(190e9, 0.3);
  no_gap.bond_gap_factor = std::numeric_limits<double>::quiet_NaN();
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { cache.put(no_gap); }), "bond_gap_factor");

  EXPECT_EQ(read_bytes(dir / "cache.h5"), before);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"cache.h5"});
}

// Puts one good entry, damages it through the raw helpers, returns find()'s
// message. The entry is sealed again afterwards, as a writer that got it wrong would
// have: the checks behind the checksums are under test here.
std::string find_after(const std::string& test,
                       const std::function<void(h5::File&, const std::string&)>& damage) {
  const fs::path file = scratch_dir(test) / "cache.h5";
  CalibrationCache cache = CalibrationCache::open(file);
  CalibrationEntry e = sample_entry();
  cache.put(e);
  const std::string key = calibration_key(e.recipe, e.nu_mu, e.E_target, e.nu_target);
  {
    h5::File f = h5::File::open_rw(file);
    damage(f, "/entries/" + key);
    f.seal_attributes("/entries/" + key);
    f.close();
  }
  return message_of<InputError>([&] { cache.find(key); });
}

TEST(CalibrationCache, FindRefusesCorruptOrMismatchedEntries) {
  const std::string key = calibration_key(default_recipe(), 0.3, 200e9, 0.3);
  std::string msg = find_after(
      "cache_no_attr", [](h5::File& f, const std::string& g) { f.remove_attribute(g, "r_mu"); });
  EXPECT_MESSAGE_HAS(msg, "cache.h5", "attribute r_mu of /entries/" + key, "missing");

  msg = find_after("cache_attr_type",
                   [](h5::File& f, const std::string& g) { f.write_attribute(g, "E_mu", "1e12"); });
  EXPECT_MESSAGE_HAS(msg, "cache.h5", "attribute E_mu of /entries/" + key, "string type");

  msg = find_after("cache_attr_value",
                   [](h5::File& f, const std::string& g) { f.write_attribute(g, "nu", 0.7); });
  EXPECT_MESSAGE_HAS(msg, "cache.h5", "entry " + key, "attribute nu = 0.7", "(-1, 0.5)");

  msg = find_after("cache_attr_nan", [](h5::File& f, const std::string& g) {
    f.write_attribute(g, "E_mu", std::numeric_limits<double>::quiet_NaN());
  });
  EXPECT_MESSAGE_HAS(msg, "entry " + key, "attribute E_mu");

  // Fields that no longer give the group's key: a calibration for something else.
  msg = find_after("cache_mismatch", [](h5::File& f, const std::string& g) {
    f.write_attribute(g, "E_target", 190e9);
  });
  EXPECT_MESSAGE_HAS(msg, "entry " + key, "does not match", "E=1.9e+11");

  msg = find_after("cache_key_attr", [](h5::File& f, const std::string& g) {
    f.write_attribute(g, "key", "something else");
  });
  EXPECT_MESSAGE_HAS(msg, "entry " + key, "attribute key is 'something else'");

  msg = find_after("cache_block", [](h5::File& f, const std::string& g) {
    f.write_attribute(g, "block_size", std::span<const double>(std::vector<double>{1, 2}));
  });
  EXPECT_MESSAGE_HAS(msg, "attribute block_size of /entries/" + key, "shape (2)", "(3)");

  msg = find_after("cache_no_gap", [](h5::File& f, const std::string& g) {
    f.remove_attribute(g, "bond_gap_factor");
  });
  EXPECT_MESSAGE_HAS(msg, "cache.h5", "attribute bond_gap_factor of /entries/" + key, "missing");
}

TEST(CalibrationCache, RefusesFormatOneFilesAsAWhole) {
  // A cache written before the coordination scope and the bond gap factor: format_version 1,
  // entries without recipe_coordination_scope, bond_gap_factor, bond_gap_factor_spread.
  const fs::path file = scratch_dir("cache_format_1") / "cache.h5";
  CalibrationCache cache = CalibrationCache::open(file);
  const CalibrationEntry e = sample_entry();
  cache.put(e);
  const std::string key = calibration_key(e.recipe, e.nu_mu, e.E_target, e.nu_target);
  {
    h5::File f = h5::File::open_rw(file);
    f.write_attribute("/", "format_version", std::int64_t{1});
    for (const char* name : {"recipe_coordination_scope", "bond_gap_factor",
                             "bond_gap_factor_spread", h5::attributes_checksum})
      f.remove_attribute("/entries/" + key, name);
    f.remove_attribute("/", h5::attributes_checksum); // format 1 had no checksums
    f.close();
  }
  const std::string before = read_bytes(file);
  const std::string msg = message_of<InputError>([&] { CalibrationCache::open(file); });
  EXPECT_MESSAGE_HAS(msg, "cache.h5", "format_version 1 is older than 2", "bond gap factor",
                     "recalibrate");
  EXPECT_EQ(msg.find('\n'), std::string::npos);
  EXPECT_THROW(cache.find(key), InputError);
  EXPECT_THROW(cache.keys(), InputError);
  EXPECT_THROW(cache.put(sample_entry(190e9, 0.3)), InputError); // nothing added to it
  EXPECT_EQ(read_bytes(file), before);
}

TEST(CalibrationCache, FlippedBitInAnEntryIsRefusedNamingEntryAndAttribute) {
  const fs::path dir = scratch_dir("cache_flip");
  CalibrationEntry e = sample_entry();
  e.r_mu = 0.5678123; // distinctive bytes, found once in the file
  e.n_particles = 0x5a5a5a5a17;
  e.config += "\nlabel: flip-target";
  const std::string key = calibration_key(e.recipe, e.nu_mu, e.E_target, e.nu_target);
  CalibrationCache::open(dir / "good.h5").put(e);
  CalibrationCache::open(dir / "good.h5").put(sample_entry(150e9, 0.25)); // a neighbour
  const std::string good = read_bytes(dir / "good.h5");
  const std::string why = " fails its checksum (the file was changed or damaged after it was "
                          "written)";
  // (attribute, its bytes, byte within them, bit): r_mu's lowest mantissa bit, an
  // exponent bit of n_particles' neighbour byte, a letter of the configuration.
  std::int64_t n = e.n_particles;
  std::string n_bytes(8, '\0');
  std::memcpy(n_bytes.data(), &n, 8);
  const struct {
    const char* attribute;
    std::string bytes;
    std::uint64_t byte;
    int bit;
  } flips[] = {{"r_mu", bytes_of(e.r_mu), 0, 0},
               {"n_particles", n_bytes, 4, 6},
               {"config", "flip-target", 2, 5}};
  int k = 0;
  for (const auto& flip : flips) {
    const fs::path file = dir / ("flipped_" + std::to_string(k++) + ".h5");
    write_bytes(file, good);
    flip_bit(file, unique_offset(file, flip.bytes) + flip.byte, flip.bit);
    const CalibrationCache cache = CalibrationCache::open(file);
    EXPECT_EQ(message_of<InputError>([&] { cache.find(key); }),
              file.string() + ": attribute " + flip.attribute + " of /entries/" + key + why);
    // The other entry is intact and still found.
    EXPECT_TRUE(cache.find(calibration_key(default_recipe(), 0.3, 150e9, 0.25)).has_value());
  }
}

TEST(CalibrationCache, EntriesWithoutChecksumsAreUsedWithAWarning) {
  // As calibrate wrote entries before the checksums: no seal on the entry or the root.
  const fs::path file = scratch_dir("cache_legacy") / "cache.h5";
  const CalibrationEntry e = sample_entry();
  CalibrationCache cache = CalibrationCache::open(file);
  cache.put(e);
  const std::string key = calibration_key(e.recipe, e.nu_mu, e.E_target, e.nu_target);
  {
    h5::File f = h5::File::open_rw(file);
    f.remove_attribute("/", h5::attributes_checksum);
    f.remove_attribute("/entries/" + key, h5::attributes_checksum);
    f.close();
  }
  log::Capture capture(log::Level::warn);
  const auto found = cache.find(key);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->E_mu, e.E_mu);
  EXPECT_MESSAGE_HAS(capture.text(), "cache.h5", "entry " + key, "no checksum");
  // A new entry put beside it is sealed, and so is the root again; the old one still warns.
  cache.put(sample_entry(150e9, 0.25));
  const h5::File f = h5::File::open_read(file);
  EXPECT_TRUE(f.verify_attributes("/"));
  EXPECT_TRUE(
      f.verify_attributes("/entries/" + calibration_key(default_recipe(), 0.3, 150e9, 0.25)));
  EXPECT_FALSE(f.verify_attributes("/entries/" + key));
}

TEST(CalibrationCache, ShippedCacheIsSealed) {
  const fs::path shipped = fs::path(FDEM_DATA_DIR) / "calibrations.h5";
  const CalibrationCache cache = CalibrationCache::open(shipped);
  const h5::File f = h5::File::open_read(shipped);
  EXPECT_TRUE(f.verify_attributes("/"));
  ASSERT_FALSE(cache.keys().empty());
  log::Capture capture(log::Level::warn);
  for (const std::string& key : cache.keys()) {
    EXPECT_TRUE(f.verify_attributes("/entries/" + key)) << key;
    EXPECT_TRUE(cache.find(key).has_value()) << key;
  }
  EXPECT_EQ(capture.text(), "");
}

TEST(CalibrationCache, RefusesFilesThatAreNotCaches) {
  const fs::path dir = scratch_dir("cache_not_cache");
  write_bytes(dir / "text.h5", "E_mu = 1e12\n");
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { CalibrationCache::open(dir / "text.h5"); }),
                     "text.h5", "not an HDF5 file");
  Packing p;
  p.meta.version = "v";
  write_packing(dir / "pack.h5", p);
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { CalibrationCache::open(dir / "pack.h5"); }),
                     "pack.h5", "not a calibration cache");
  // put() must not turn someone's packing into a cache.
  CalibrationCache wrong = CalibrationCache::open(dir / "other.h5");
  write_packing(dir / "other.h5", p);
  EXPECT_THROW(wrong.put(sample_entry()), InputError);
  EXPECT_FALSE(h5::File::open_read(dir / "other.h5").exists("/entries"));
}

TEST(CalibrationJson, HasTheKeysCalibrateJsonPromises) {
  CalibrationEntry e = sample_entry();
  e.key = calibration_key(e.recipe, e.nu_mu, e.E_target, e.nu_target);
  const std::string json = to_json(e);
  EXPECT_EQ(json.find('\n'), std::string::npos); // one line
  EXPECT_EQ(json.front(), '{');
  EXPECT_EQ(json.back(), '}');
  for (const std::string& part :
       {"\"key\":\"" + e.key + "\"", std::string("\"E_mu\":1.234e+12"),
        std::string("\"r_mu\":0.5678"), std::string("\"nu_mu\":0.3"),
        std::string("\"E\":2.002e+11"), std::string("\"nu\":0.298"),
        std::string("\"E_spread\":1.5e+09"), std::string("\"nu_spread\":0.004"),
        std::string("\"failure_strain\":null"), std::string("\"n_particles\":10123"),
        std::string(
            "\"recipe\":{\"name\":\"default\",\"radius_distribution\":\"uniform\","
            "\"radius_spread\":0.2,\"coordination_target\":6,\"coordination_scope\":\"bulk\","
            "\"cooker_version\":\"0.1.0\"}"),
        std::string("\"bond_gap_factor\":0.0182"), std::string("\"bond_gap_factor_spread\":0.002"),
        std::string("\"block_size\":[20,20,40]"),
        std::string(R"("config":"E: 2e11\nnu: 0.3\nnote: \"quoted\" \\ back\tslash\u0001")")})
    EXPECT_NE(json.find(part), std::string::npos) << "missing " << part << "\nin " << json;
}

TEST(CalibrationJson, ParsesAsJson) {
  if (!python_available()) GTEST_SKIP() << "/usr/bin/python3 not available";
  CalibrationEntry e = sample_entry();
  e.key = calibration_key(e.recipe, e.nu_mu, e.E_target, e.nu_target);
  const fs::path file = scratch_dir("cache_json") / "entry.json";
  write_bytes(file, to_json(e));
  const std::string check =
      "/usr/bin/python3 -c \"import json,sys,math; d=json.load(open(sys.argv[1])); "
      "assert d['E_mu']==1.234e12 and d['r_mu']==0.5678 and d['failure_strain'] is None; "
      "assert d['recipe']['coordination_target']==6 and d['n_particles']==10123; "
      "assert d['config'].endswith('slash\\x01') and d['key'].startswith('recipe=default')\" " +
      file.string();
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
}

} // namespace
} // namespace fdem
