// The programs on malformed input and on requests too large to hold:
// exit code 2, one error line on stderr that names the bad file (or gives the
// estimate, for a request that would not fit), and no output file left behind.
// Run with FDEM_LOG_LEVEL=error so that the error line is all stderr holds.

#include "program_run.hpp"
#include "scratch_files.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kFuzz = FDEM_FUZZ_DIR;
const fs::path kData = FDEM_DATA_DIR;

using fdem::test::expect_refused;
using fdem::test::Outcome;
using fdem::test::read_bytes;
using fdem::test::run;
using fdem::test::scratch;
using fdem::test::write_bytes;

std::string garbage(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xff);
  return s;
}

// As in test_malformed_inputs.cpp: *hdf5_bug* regressions trip memory bugs
// inside HDF5 that AddressSanitizer aborts on; sanitizer builds skip them.
std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) return files;
  for (const auto& e : fs::directory_iterator(dir)) {
#if FDEM_UNDER_ASAN
    if (e.path().filename().string().find("hdf5_bug") != std::string::npos) continue;
#endif
    if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// ---- cooker ----------------------------------------------------------------

const std::string kCooker = FDEM_COOKER_BIN;
const std::string kCook = " --radius-mean 2e-3 --radius-spread 0.25 --seed 1 --quality-samples 0";

TEST(MalformedCli, CookerNamesTheBadShellFile) {
  std::vector<fs::path> shells = {
      write_bytes("empty.stl", ""),
      write_bytes("garbage.obj", garbage(2000, 1)),
      write_bytes("huge_counts.off", "OFF\n1000000000000 4 0\n0 0 0\n"),
      write_bytes("huge_face.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1000000000 0 1 2\n"),
      write_bytes("truncated.stl", read_bytes(kData / "shells" / "bracket.stl").substr(0, 700)),
      write_bytes("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 "
                             "3\nf 2 3 4\n"),
  };
  for (const fs::path& f : files_in(kFuzz / "regressions" / "shell")) shells.push_back(f);
  const fs::path out = scratch("never.h5");
  fs::remove(out);
  for (const fs::path& shell : shells) {
    const Outcome o = run(kCooker, "--shell " + shell.string() + kCook + " -o " + out.string());
    expect_refused(o, kCooker, {shell.string()}, shell.string());
  }
  EXPECT_FALSE(fs::exists(out));
}

// A cube of side L as OFF.
fs::path cube_shell(const std::string& name, double side) {
  std::ostringstream os;
  os.precision(17);
  os << "OFF\n8 12 0\n";
  for (int v = 0; v < 8; ++v)
    os << (v & 1) * side << ' ' << ((v >> 1) & 1) * side << ' ' << ((v >> 2) & 1) * side << '\n';
  const int t[12][3] = {{0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}, {0, 1, 5}, {0, 5, 4},
                        {2, 6, 7}, {2, 7, 3}, {0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}};
  for (const auto& f : t) os << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
  return write_bytes(name, os.str());
}

TEST(ResourceGuard, CookerRefusesAHugeShellWithATinyRadiusQuickly) {
  // 1 km cube, 1 µm spheres: about 1.5e26 spheres.
  const fs::path shell = cube_shell("km_cube.off", 1000.0);
  const fs::path out = scratch("huge.h5");
  fs::remove(out);
  const Outcome o =
      run(kCooker, "--shell " + shell.string() +
                       " --radius-mean 1e-6 --radius-spread 0.25 --seed 1 --max-particles "
                       "1000000000000 -o " +
                       out.string());
  expect_refused(o, kCooker, {"needs about", "spheres", "shell volume 1e+09 m^3"},
                 "1 km cube, 1 um radius");
  EXPECT_LT(o.seconds, 5.0) << "refused before allocating";
  EXPECT_FALSE(fs::exists(out));
}

TEST(ResourceGuard, CookerRefusesWhatExceedsTheMemoryBudget) {
  // 10 cm cube with 1 mm spheres: about 1.8e5 spheres, well under max_particles
  // but over a 10 MB budget.
  const fs::path shell = cube_shell("dm_cube.off", 0.1);
  const fs::path out = scratch("budget.h5");
  fs::remove(out);
  const Outcome o = run(kCooker,
                        "--shell " + shell.string() +
                            " --radius-mean 1e-3 --radius-spread 0.25 --seed 1 -o " + out.string(),
                        "FDEM_MEMORY_LIMIT=10M");
  expect_refused(o, kCooker, {"needs about", "MB", "10 MB available (FDEM_MEMORY_LIMIT)"},
                 "memory budget");
  EXPECT_FALSE(fs::exists(out));
  const Outcome bad = run(kCooker, "--shell " + shell.string() + kCook + " -o " + out.string(),
                          "FDEM_MEMORY_LIMIT=lots");
  expect_refused(bad, kCooker, {"FDEM_MEMORY_LIMIT='lots'"}, "malformed budget");
}

// ---- solver ----------------------------------------------------------------

const std::string kSolver = FDEM_SOLVER_BIN;
const std::string kCase = read_bytes(kData / "cases" / "small" / "01_coupled_bar_fe.yaml");

TEST(MalformedCli, SolverCheckNamesTheBadCaseFile) {
  std::vector<fs::path> cases = {
      write_bytes("empty.yaml", ""),
      write_bytes("garbage.yaml", garbage(2000, 2)),
      write_bytes("truncated.yaml", kCase.substr(0, kCase.find("boundary_conditions") + 30)),
      write_bytes("nan.yaml", kCase + "initial_velocity: [.nan, 0, 0]\n"),
      write_bytes("deep.yaml", "title: " + std::string(50000, '[') + "\n"),
  };
  for (const fs::path& f : files_in(kFuzz / "regressions" / "case_file"))
    if (read_bytes(f).find('\0') == std::string::npos) cases.push_back(f);
  for (const fs::path& c : cases)
    expect_refused(run(kSolver, "check " + c.string()), kSolver, {c.string()}, c.string());
}

TEST(MalformedCli, SolverRunNamesTheBadMeshFile) {
  const fs::path case_file = write_bytes("mesh_file_case.yaml", kCase);
  std::vector<fs::path> meshes = {
      write_bytes("empty.msh", ""),
      write_bytes("garbage.msh", "$MeshFormat\n4.1 0 8\n" + garbage(2000, 3)),
      write_bytes("script.msh", "Point(1) = {0, 0, 0};\n"),
  };
  for (const fs::path& f : files_in(kFuzz / "regressions" / "gmsh")) meshes.push_back(f);
  const fs::path out = scratch("run_out");
  for (const fs::path& m : meshes) {
    fs::remove_all(out);
    const Outcome o = run(kSolver, "run " + case_file.string() + " -o " + out.string() +
                                       " --set mesh.source=file --set mesh.file=" + m.string());
    expect_refused(o, kSolver, {m.string()}, m.string());
    EXPECT_FALSE(fs::exists(out / "results.h5")) << m;
  }
}

TEST(ResourceGuard, SolverRefusesAMeshThatExceedsTheMemoryBudget) {
  const fs::path case_file = write_bytes("big_mesh_case.yaml", kCase);
  const fs::path out = scratch("big_mesh_out");
  fs::remove_all(out);
  // 100^3 H8 fit the cell cap but not a 10 MB budget (about 1.8 GB with the run's FE state,
  // docs/memory.md): refused from the cell counts, before the mesh is built.
  const Outcome o = run(kSolver,
                        "run " + case_file.string() + " -o " + out.string() +
                            " --set 'mesh.cells=[100, 100, 100]'",
                        "FDEM_MEMORY_LIMIT=10M");
  expect_refused(o, kSolver, {"needs about", "1000000 H8 elements", "(FDEM_MEMORY_LIMIT)"},
                 "mesh over budget");
  EXPECT_FALSE(fs::exists(out / "results.h5"));
}

// ---- calibrate ---------------------------------------------------------------

TEST(MalformedCli, CalibrateNamesTheBadCacheFile) {
  const std::string packing = read_bytes(kFuzz / "corpus" / "fuzz_packing" / "packing_8.h5");
  std::vector<fs::path> caches = {
      write_bytes("garbage_cache.h5", garbage(3000, 4)), write_bytes("text_cache.h5", "not HDF5\n"),
      write_bytes("truncated_cache.h5", packing.substr(0, packing.size() / 2)),
      write_bytes("not_a_cache.h5", packing), // valid HDF5, but a packing
  };
  for (const fs::path& f : files_in(kFuzz / "regressions" / "packing")) caches.push_back(f);
  const std::string calibrate = FDEM_CALIBRATE_BIN;
  for (const fs::path& c : caches)
    expect_refused(run(calibrate, "--list --cache " + c.string()), calibrate, {c.string()},
                   c.string());
}

} // namespace
