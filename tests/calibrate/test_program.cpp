// The calibrate program and its cache: a calibration is stored and found again without
// recomputing, --json carries the documented fields, corrupted or mismatched entries are
// refused, and a target out of the recipe's reach exits with 2 and the range.

#include "calibrate/calibrate.hpp"
#include "calibrate/range_scan_cache.hpp"
#include "shared/io/calibration_cache.hpp"
#include "shared/io/h5.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fdem::calibration {
namespace {

namespace fs = std::filesystem;

// Per process: CTest may run the tests of this file in parallel processes.
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(FDEM_TEST_TMP) / ("calibrate-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  fs::remove(p);
  return p;
}

// A small, fast calibration (Debug builds run these).
CalibrateOptions small_options(const fs::path& cache) {
  CalibrateOptions o;
  o.E = 200e9;
  o.nu = 0.3;
  o.cache = cache.string();
  o.particles = 300;
  o.seeds = 2;
  o.scan_points = 3;
  o.solver = "cholesky";
  return o;
}

struct ProgramRun {
  int exit_code;
  std::string err;
};

ProgramRun run_program(const std::string& args, const fs::path& err_file) {
  const std::string cmd =
      std::string(FDEM_CALIBRATE_EXE) + " " + args + " > /dev/null 2> " + err_file.string();
  const int status = std::system(cmd.c_str());
  std::ifstream in(err_file);
  std::stringstream text;
  text << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

class CalibrateProgram : public ::testing::Test {
protected:
  // One calibration for all tests of the fixture (it is the slow part).
  static void SetUpTestSuite() {
    log::Capture quiet(log::Level::warn);
    cache_ = new fs::path(scratch("cache.h5"));
    std::ostringstream out;
    CalibrateOptions o = small_options(*cache_);
    o.json = true;
    ASSERT_EQ(run_calibrate(o, "test: yes\n", out), 0);
    json_ = new std::string(out.str());
  }
  static void TearDownTestSuite() {
    delete cache_;
    delete json_;
  }
  static fs::path* cache_;
  static std::string* json_;
};
fs::path* CalibrateProgram::cache_ = nullptr;
std::string* CalibrateProgram::json_ = nullptr;

TEST_F(CalibrateProgram, JsonCarriesTheDocumentedFields) {
  for (const char* field :
       {"\"key\":", "\"E_mu\":", "\"r_mu\":", "\"nu_mu\":", "\"E\":", "\"nu\":", "\"E_spread\":",
        "\"nu_spread\":", "\"failure_strain\":", "\"n_particles\":", "\"recipe\":{",
        "\"radius_distribution\":", "\"radius_spread\":", "\"coordination_target\":",
        "\"coordination_scope\":\"all\"",
        "\"cooker_version\":", "\"bond_gap_factor\":", "\"bond_gap_factor_spread\":"})
    EXPECT_NE(json_->find(field), std::string::npos) << field << " missing in " << *json_;
  EXPECT_EQ(json_->front(), '{');
  EXPECT_EQ(json_->find('\n'), json_->size() - 1); // one line
}

TEST_F(CalibrateProgram, EntryRoundTripsAndIsFoundWithoutRecalibrating) {
  const CalibrateOptions o = small_options(*cache_);
  const std::string key = calibration_key(recipe_by_name("default"), o.nu_mu, o.E, o.nu);
  const std::optional<CalibrationEntry> e = CalibrationCache::open(*cache_).find(key);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(to_json(*e) + "\n", *json_);
  EXPECT_NEAR(e->E, o.E, 1e-9 * o.E); // E_μ is fitted by exact scaling
  EXPECT_NEAR(e->nu, o.nu, 1e-5);
  EXPECT_EQ(e->n_seeds, 2);
  EXPECT_GT(e->r_mu, 0.1);
  EXPECT_LT(e->r_mu, 1.0);
  EXPECT_TRUE(std::isnan(e->failure_strain));
  EXPECT_NE(e->config.find("test: yes"), std::string::npos);
  // The ε the blocks were bonded with (the two seeds' mean): the default recipe's rule, 2M/N =
  // 6.2, needs a wider gap the smaller the block (measured 0.14 at 300 spheres, 0.04 at 10^4).
  EXPECT_GT(e->bond_gap_factor, 0.0);
  EXPECT_LT(e->bond_gap_factor, 0.4);
  EXPECT_GE(e->bond_gap_factor_spread, 0.0);
  EXPECT_EQ(e->recipe.coordination_scope, "all");

  log::Capture log(log::Level::info);
  std::ostringstream out;
  CalibrateOptions again = o;
  again.json = true;
  ASSERT_EQ(run_calibrate(again, "", out), 0);
  EXPECT_EQ(out.str(), *json_);
  EXPECT_NE(log.text().find("found in"), std::string::npos);
  EXPECT_EQ(log.text().find("packing reference blocks"), std::string::npos);

  const ProgramRun list = run_program("--list --cache " + cache_->string(), scratch("list.err"));
  EXPECT_EQ(list.exit_code, 0) << list.err;
}

TEST_F(CalibrateProgram, CorruptedOrMismatchedEntriesAreRefused) {
  const CalibrateOptions o = small_options(*cache_);
  const std::string key = calibration_key(recipe_by_name("default"), o.nu_mu, o.E, o.nu);
  const std::string group = "/entries/" + key;
  // Written wrongly, not damaged afterwards: the entry is sealed again, so what refuses it
  // is the check of its values behind the checksums (docs/reliability.md).
  const auto damaged = [&](const std::string& name, const std::function<void(h5::File&)>& damage,
                           bool reseal = true) {
    const fs::path copy = scratch(name);
    fs::copy_file(*cache_, copy);
    {
      h5::File f = h5::File::open_rw(copy);
      damage(f);
      if (reseal) f.seal_attributes(group);
      f.close();
    }
    return copy;
  };
  const fs::path negative =
      damaged("negative.h5", [&](h5::File& f) { f.write_attribute(group, "r_mu", -0.3); });
  const fs::path mismatched =
      damaged("mismatched.h5", [&](h5::File& f) { f.write_attribute(group, "nu_target", 0.25); });
  const fs::path missing =
      damaged("missing.h5", [&](h5::File& f) { f.remove_attribute(group, "E_mu"); });
  const fs::path no_gap =
      damaged("no_gap.h5", [&](h5::File& f) { f.remove_attribute(group, "bond_gap_factor"); });
  for (const fs::path& file : {negative, mismatched, missing, no_gap}) {
    EXPECT_THROW(CalibrationCache::open(file).find(key), InputError) << file;
    const ProgramRun show =
        run_program("--show '" + key + "' --cache " + file.string(), scratch("show.err"));
    EXPECT_EQ(show.exit_code, 2) << file << ": " << show.err;
    EXPECT_NE(show.err.find(key), std::string::npos) << show.err;
    // A calibration asking for that entry is refused too, not silently recomputed.
    CalibrateOptions ask = small_options(file);
    std::ostringstream out;
    log::Capture quiet(log::Level::warn);
    EXPECT_THROW(run_calibrate(ask, "", out), InputError) << file;
  }
  // A cache of format 1 (before the coordination scope and the bond gap factor) is refused as a
  // whole, with what to do, by every command.
  const fs::path old = damaged(
      "format1.h5",
      [&](h5::File& f) {
        f.write_attribute("/", "format_version", std::int64_t{1});
        f.remove_attribute(group, "bond_gap_factor");
        // Format 1 had no checksums.
        f.remove_attribute("/", h5::attributes_checksum);
        f.remove_attribute(group, h5::attributes_checksum);
      },
      false);
  for (const std::string& args :
       {std::string("--list"), "--show '" + key + "'", std::string("--E 2e11 --nu 0.3")}) {
    const ProgramRun run = run_program(args + " --cache " + old.string(), scratch("old.err"));
    EXPECT_EQ(run.exit_code, 2) << args << ": " << run.err;
    EXPECT_NE(run.err.find("format_version 1 is older than 2"), std::string::npos) << run.err;
    EXPECT_NE(run.err.find("recalibrate into a new one"), std::string::npos) << run.err;
  }
  const fs::path garbage = scratch("garbage.h5");
  std::ofstream(garbage) << "not an HDF5 file";
  const ProgramRun show = run_program("--list --cache " + garbage.string(), scratch("garbage.err"));
  EXPECT_EQ(show.exit_code, 2) << show.err;
}

TEST_F(CalibrateProgram, RangeScanCacheRoundTripsAndRefusesBadScans) {
  NuRangeScan s;
  s.r_mu = {0.1, 0.3, 1.0};
  s.nu = {0.38, 0.3, 0.09};
  s.young_unit = {0.001, 0.03, 0.8};
  const fs::path file = scratch("scans.h5");
  fs::copy_file(*cache_, file);
  put_range_scan(file, "k1", s);
  const std::optional<NuRangeScan> back = find_range_scan(file, "k1");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->r_mu, s.r_mu);
  EXPECT_EQ(back->nu, s.nu);
  EXPECT_EQ(back->young_unit, s.young_unit);
  EXPECT_FALSE(find_range_scan(file, "k2").has_value());
  // The entries survive beside the scans.
  EXPECT_EQ(CalibrationCache::open(file).keys().size(), 1u);
  {
    h5::File f = h5::File::open_rw(file);
    f.write("/range_scans/k1/r_mu", std::span<const double>(std::vector<double>{0.1, 1.0, 0.3}));
    f.close();
  }
  EXPECT_THROW(find_range_scan(file, "k1"), InputError);
}

TEST(CalibrateProgramExit, UnreachableNuExitsWithTwoAndTheRange) {
  const fs::path cache = scratch("unreachable.h5");
  const std::string common = " --particles 300 --seeds 1 --scan-points 3 --solver cholesky "
                             "--cache " +
                             cache.string();
  // A refused request creates no cache file...
  const ProgramRun high = run_program("--E 1e11 --nu 0.49" + common, scratch("high.err"));
  EXPECT_EQ(high.exit_code, 2) << high.err;
  EXPECT_NE(high.err.find("reachable nu range is ["), std::string::npos) << high.err;
  EXPECT_FALSE(fs::exists(cache));
  // ... but keeps its scan in one that exists, for the next request.
  {
    h5::File f = h5::File::create(cache);
    f.write_attribute("/", "format", std::string(calibration_cache_format));
    f.write_attribute("/", "format_version", calibration_cache_format_version);
    f.close();
  }
  const ProgramRun kept = run_program("--E 1e11 --nu 0.49" + common, scratch("kept.err"));
  EXPECT_EQ(kept.exit_code, 2) << kept.err;
  // Now from the cached scan, without packing.
  const ProgramRun again = run_program("--E 1e11 --nu 0.49" + common, scratch("again.err"));
  EXPECT_EQ(again.exit_code, 2) << again.err;
  EXPECT_NE(again.err.find("(cached)"), std::string::npos) << again.err;
  EXPECT_EQ(again.err.find("packing reference blocks"), std::string::npos) << again.err;
  const ProgramRun low = run_program("--E 1e11 --nu -0.5" + common, scratch("low.err"));
  EXPECT_EQ(low.exit_code, 2) << low.err;
  EXPECT_NE(low.err.find("reachable nu range is ["), std::string::npos) << low.err;
  // Bad usage is exit 2 as well.
  EXPECT_EQ(run_program("--nu 0.3" + common, scratch("noE.err")).exit_code, 2);
  EXPECT_EQ(run_program("--E 1e11 --nu 0.3 --recipe nosuch" + common, scratch("r.err")).exit_code,
            2);
}

} // namespace
} // namespace fdem::calibration
