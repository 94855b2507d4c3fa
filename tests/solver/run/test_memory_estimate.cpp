// The run's up-front memory estimate (solver/run/memory_estimate.hpp) against the peak the
// solver program measures (summary.json memory_peak_bytes, its peak resident memory), and
// the refusal of a run whose estimate exceeds the budget (docs/memory.md).
#include "shared/config/parameters.hpp"
#include "solver/run/memory_estimate.hpp"
#include "solver/run/model_factory.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace fdem {
namespace {

namespace fs = std::filesystem;
const fs::path kCase = fs::path(FDEM_DATA_DIR) / "cases" / "small" / "01_coupled_bar_fe.yaml";
const fs::path kTmp = fs::path(FDEM_TEST_TMP) / "memory_estimate";

// `solver run` on the case with these overrides, one thread; its exit status.
int run_solver(const std::vector<std::string>& overrides, const fs::path& out,
               const std::string& environment = "") {
  std::string command = environment + " " + FDEM_SOLVER_BIN + " run " + kCase.string() + " -o " +
                        out.string() + " --threads 1";
  for (const std::string& o : overrides) command += " --set '" + o + "'";
  const int status = std::system((command + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

double measured_peak(const fs::path& out) {
  std::ifstream in(out / "summary.json");
  std::stringstream text;
  text << in.rdbuf();
  std::smatch m;
  const std::string s = text.str();
  if (!std::regex_search(s, m, std::regex("\"memory_peak_bytes\": *([0-9.eE+]+)"))) return 0.0;
  return std::stod(m[1].str());
}

RunMemoryEstimate estimate(const std::vector<std::string>& overrides) {
  const CaseFile c = parse_case_file<CaseFile>(kCase, overrides);
  return estimate_run_memory(c, build_mesh(c.mesh, kCase.parent_path()));
}

// GCC says __SANITIZE_ADDRESS__, clang __has_feature(address_sanitizer).
#if defined(__SANITIZE_ADDRESS__)
constexpr bool under_asan = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool under_asan = true;
#else
constexpr bool under_asan = false;
#endif
#else
constexpr bool under_asan = false;
#endif

// Moderate sizes, so that the base does not dominate; a few steps each. The coefficients
// are those of release builds (docs/memory.md): AddressSanitizer's shadow memory and
// redzones multiply a process's peak, so sanitizer builds skip the comparison.
void expect_close(const std::string& name, const std::vector<std::string>& mesh) {
  if (under_asan) GTEST_SKIP() << "peak memory under AddressSanitizer is not a release peak";
  std::vector<std::string> overrides = mesh;
  overrides.push_back("time.end_time=2e-7");
  const fs::path out = kTmp / name;
  fs::remove_all(out);
  ASSERT_EQ(run_solver(overrides, out), 0) << name;
  const double peak = measured_peak(out);
  ASSERT_GT(peak, 0.0) << name;
  const RunMemoryEstimate e = estimate(overrides);
  EXPECT_GE(e.counts.elements, 50000.0) << name;
  EXPECT_NEAR(e.bytes / peak, 1.0, 0.3) << name << ": estimate " << e.bytes << " B (" << describe(e)
                                        << "), measured peak " << peak << " B";
}

TEST(MemoryEstimate, WithinThirtyPercentOfTheMeasuredPeakH8) {
  expect_close("h8", {"mesh.cells=[50,50,20]"});
}

TEST(MemoryEstimate, WithinThirtyPercentOfTheMeasuredPeakT4) {
  expect_close("t4", {"mesh.cells=[20,20,25]", "mesh.element=T4"});
}

TEST(MemoryEstimate, CountsOfABoxBeforeItsMeshMatchTheMesh) {
  const std::vector<std::string> overrides = {"mesh.cells=[4,5,6]", "mesh.element=T4"};
  const CaseFile c = parse_case_file<CaseFile>(kCase, overrides);
  const std::optional<RunMemoryCounts> box = box_memory_counts(c.mesh);
  ASSERT_TRUE(box);
  const RunMemoryEstimate e = estimate(overrides);
  EXPECT_EQ(box->elements, e.counts.elements);
  EXPECT_EQ(box->nodes, e.counts.nodes);
  EXPECT_EQ(estimate_run_memory(*box).bytes, e.bytes);
}

TEST(MemoryEstimate, InitialRegionCountsItsDesAndTheirPacking) {
  const fs::path coupled = fs::path(FDEM_DATA_DIR) / "cases" / "small" / "01_coupled_bar.yaml";
  const CaseFile c = parse_case_file<CaseFile>(coupled, {});
  const RunMemoryEstimate e = estimate_run_memory(c, build_mesh(c.mesh, coupled.parent_path()));
  // Half the bar: about 800 DEs at r = 0.8 mm, and the template of the whole bar.
  EXPECT_GT(e.counts.des, 500.0);
  EXPECT_LT(e.counts.des, 1200.0);
  EXPECT_TRUE(e.counts.template_packed);
  EXPECT_NEAR(e.counts.packed_spheres, 2.0 * e.counts.des, 0.1 * e.counts.des);
  EXPECT_EQ(e.counts.corrected_des, e.counts.des);
  EXPECT_GT(e.de, 0.0);
  EXPECT_GT(e.packing, 0.0);
}

TEST(MemoryEstimate, ARunThatDoesNotFitIsRefusedBeforeItStarts) {
  const fs::path out = kTmp / "refused";
  fs::remove_all(out);
  const std::vector<std::string> overrides = {"mesh.cells=[3000,3000,5]"};
  ASSERT_GT(
      estimate_run_memory(*box_memory_counts(parse_case_file<CaseFile>(kCase, overrides).mesh))
          .bytes,
      1e9);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(run_solver(overrides, out, "env FDEM_MEMORY_LIMIT=1G"), 2);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  EXPECT_FALSE(fs::exists(out / "results.h5"));
  EXPECT_FALSE(fs::exists(out / "results.h5.partial"));
}

TEST(MemoryEstimate, RefusalNamesTheNumbersAndTheBudget) {
  ASSERT_EQ(setenv("FDEM_MEMORY_LIMIT", "1G", 1), 0);
  const CaseFile c = parse_case_file<CaseFile>(kCase, {"mesh.cells=[3000,3000,5]"});
  try {
    check_run_memory(estimate_run_memory(*box_memory_counts(c.mesh)));
    ADD_FAILURE() << "not refused";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("45000000 H8 elements"), std::string::npos) << what;
    EXPECT_NE(what.find("1.0 GB available (FDEM_MEMORY_LIMIT)"), std::string::npos) << what;
    EXPECT_NE(what.find("coarser mesh"), std::string::npos) << what;
  }
  unsetenv("FDEM_MEMORY_LIMIT");
}

} // namespace
} // namespace fdem
