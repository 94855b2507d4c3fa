// The `cooker` program (cooker/main.cpp): exit codes (main_guard.hpp), no
// output left behind on bad input, and a packing file (plus XDMF) that reads
// back, reproducibly, for each reference shell of data/shells.

#include "shared/io/packing.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace fs = std::filesystem;

namespace fdem {
namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(FDEM_TEST_TMP) / "test_cooker_cli";
  fs::create_directories(dir);
  return dir / name;
}

int run(const std::string& args) {
  const std::string cmd = std::string(FDEM_COOKER_BIN) + " " + args + " > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string shell_file(const std::string& name) {
  return std::string(FDEM_DATA_DIR) + "/shells/" + name;
}

TEST(CookerCli, HelpExitsZero) {
  EXPECT_EQ(run("--help"), 0);
}

TEST(CookerCli, BadInputExitsTwoAndWritesNothing) {
  const fs::path out = scratch("bad.h5");
  fs::remove(out);
  const std::string common = " --seed 1 -o " + out.string();
  const std::string cube = " --shell " + shell_file("cube.stl");
  EXPECT_EQ(run(cube + " --radius-mean 1e-3" + common), 2) << "missing --radius-spread";
  EXPECT_EQ(run(cube + " --radius-mean 1e-3 --radius-spread -0.1" + common), 2);
  EXPECT_EQ(run(cube + " --radius-mean 0.05 --radius-spread 0.25" + common), 2) << "radius > part";
  EXPECT_EQ(run(cube + " --radius-mean 1e-6 --radius-spread 0.25" + common), 2) << "absurd count";
  EXPECT_EQ(run(" --shell /nonexistent.stl --radius-mean 1e-3 --radius-spread 0.25" + common), 2);
  EXPECT_EQ(run(cube + " --radius-mean 1e-3 --radius-spread 0.25 --volume-fraction 0.8" + common),
            2);
  EXPECT_EQ(run(cube + " --radius-mean 1e-3 --radius-spread 0.25 --bogus 1" + common), 2);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(scratch("bad.xdmf")));
}

TEST(CookerCli, NonConvergenceExitsOne) {
  const fs::path out = scratch("stuck.h5");
  fs::remove(out);
  EXPECT_EQ(run(" --shell " + shell_file("cube.stl") +
                " --radius-mean 1.5e-3 --radius-spread 0.25 --seed 1 --max-sweeps 1 -o " +
                out.string()),
            1);
  EXPECT_FALSE(fs::exists(out));
}

TEST(CookerCli, CoordinationScopeBulkIsRecordedAndNeedsABulk) {
  const std::string cube = " --shell " + shell_file("cube.stl") + " --radius-spread 0.25 --seed 2";
  // About 5000 spheres of mean radius 0.6 mm in the 20 mm cube, 2000 of them in the bulk.
  const fs::path out = scratch("bulk.h5");
  ASSERT_EQ(run(cube + " --radius-mean 0.6e-3 --coordination-scope bulk --quality-samples 0 -o " +
                out.string()),
            0);
  const Packing p = read_packing(out);
  EXPECT_NE(p.meta.config.find("coordination_scope: bulk\n"), std::string::npos) << p.meta.config;
  EXPECT_EQ(p.meta.quality.at("coordination_scope_bulk"), 1.0);
  const double n_bulk = p.meta.quality.at("bulk_particles");
  EXPECT_GT(n_bulk, 1000);
  EXPECT_NEAR(p.meta.quality.at("coordination_mean_bulk"), 6.2, 1.5 / n_bulk);
  EXPECT_LT(p.meta.coordination_mean, 6.0);
  // Too few bulk spheres (about 400 spheres in all), or an unknown scope: exit 2, no file.
  const fs::path bad = scratch("bulk_bad.h5");
  fs::remove(bad);
  EXPECT_EQ(run(cube + " --radius-mean 1.2e-3 --coordination-scope bulk -o " + bad.string()), 2);
  EXPECT_EQ(run(cube + " --radius-mean 0.6e-3 --coordination-scope wall -o " + bad.string()), 2);
  EXPECT_FALSE(fs::exists(bad));
}

class CookerCliShell : public ::testing::TestWithParam<std::string> {};

TEST_P(CookerCliShell, WritesAReproduciblePackingAndItsXdmf) {
  const std::string shell = GetParam();
  const std::string stem = fs::path(shell).stem().string();
  const fs::path a = scratch(stem + "_a.h5"), b = scratch(stem + "_b.h5");
  // About 400 spheres in each reference part.
  const std::string args =
      " --shell " + shell_file(shell) +
      " --radius-mean 1.2e-3 --radius-spread 0.25 --seed 5 --quality-samples 5000";
  ASSERT_EQ(run(args + " -o " + a.string()), 0);
  ASSERT_EQ(run(args + " --threads 1 -o " + b.string()), 0);
  EXPECT_TRUE(fs::exists(scratch(stem + "_a.xdmf")));
  // Same seed, other thread count: the same file, byte for byte (HDF5 object time
  // tracking is off, shared/io/h5.cpp).
  {
    std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
    const std::string ba((std::istreambuf_iterator<char>(fa)), std::istreambuf_iterator<char>());
    const std::string bb((std::istreambuf_iterator<char>(fb)), std::istreambuf_iterator<char>());
    EXPECT_FALSE(ba.empty());
    EXPECT_TRUE(ba == bb) << "packing files differ";
  }
  const Packing pa = read_packing(a), pb = read_packing(b);
  EXPECT_GT(pa.num_particles(), 100);
  EXPECT_GT(pa.num_bonds(), 2 * pa.num_particles());
  EXPECT_TRUE(pa.position == pb.position);
  EXPECT_TRUE(pa.radius == pb.radius);
  EXPECT_TRUE(pa.pairs == pb.pairs);
  EXPECT_EQ(pa.on_boundary, pb.on_boundary);
  EXPECT_EQ(pa.meta.config, pb.meta.config);
  EXPECT_EQ(pa.meta.quality, pb.meta.quality);
  EXPECT_EQ(pa.meta.seed, 5u);
  EXPECT_EQ(pa.meta.quality.at("outside"), 0.0);
  EXPECT_NE(pa.meta.config.find("radius_mean: 0.0011999999999999999"), std::string::npos)
      << pa.meta.config;
}

INSTANTIATE_TEST_SUITE_P(ReferenceShells, CookerCliShell,
                         ::testing::Values("cube.stl", "sphere.obj", "torus.off", "bracket.stl"),
                         [](const auto& p) { return fs::path(p.param).stem().string(); });

} // namespace
} // namespace fdem
