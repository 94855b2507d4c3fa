// Resource guards of the mesh generators (shared/mesh/generators.hpp): a
// request for more cells than fit is refused before any coordinate line or
// array is built, with the cell counts and the memory estimate in the message.

#include "shared/mesh/generators.hpp"
#include "shared/util/error.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <string>

namespace fdem {
namespace {

std::string refusal(const std::function<void()>& f, double* seconds = nullptr) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string m;
  try {
    f();
    ADD_FAILURE() << "not refused";
  } catch (const InputError& e) {
    m = e.what();
  }
  if (seconds)
    *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return m;
}

class WithMemoryLimit {
public:
  explicit WithMemoryLimit(const char* limit) { setenv("FDEM_MEMORY_LIMIT", limit, 1); }
  ~WithMemoryLimit() { unsetenv("FDEM_MEMORY_LIMIT"); }
  WithMemoryLimit(const WithMemoryLimit&) = delete;
  WithMemoryLimit& operator=(const WithMemoryLimit&) = delete;
};

TEST(GeneratorGuards, TinyElementsAreRefusedBeforeAnyLineIsBuilt) {
  // 1e-7 m cells in a 3 m plate: 3e7 cells per grid line, 3e14 in all. The
  // x line alone would be 240 MB; the refusal comes first, from the counts.
  NotchedPlateSpec plate;
  plate.element_size = plate.notch_element_size = 1e-7;
  double seconds = 0;
  std::string m = refusal([&] { (void)make_notched_plate(plate); }, &seconds);
  EXPECT_LT(seconds, 0.1) << m;
  EXPECT_EQ(m.rfind("notched plate: the requested sizes give 30000000 × 10000000 × 1", 0), 0u) << m;
  EXPECT_NE(m.find("more than the limit"), std::string::npos) << m;

  KalthoffSpec k;
  k.element_size = k.notch_element_size = 1e-8;
  m = refusal([&] { (void)make_kalthoff_half_plate(k); }, &seconds);
  EXPECT_LT(seconds, 0.1) << m;
  EXPECT_EQ(m.rfind("Kalthoff half plate: the requested sizes give", 0), 0u) << m;

  // One graded segment of 1e300 cells: refused, never cast to an integer.
  const GridStation stations[] = {{0.0, 1e-300}, {1.0, 1e-300}};
  EXPECT_NE(refusal([&] { (void)graded_grid_line(stations); }).find("1e+300 cells"),
            std::string::npos);
}

TEST(GeneratorGuards, BoxOverTheMemoryBudgetIsRefusedWithTheEstimate) {
  // 100³ H8: within the cell cap. The mesh takes about 130 B a cell (element
  // ids, the "all" group, node rows, lattice indices, flags): 1.3e8 B.
  const WithMemoryLimit limit("50M");
  const std::string m = refusal([] {
    (void)make_box(Vec3::Zero(), Vec3::Ones(), {100, 100, 100});
  });
  EXPECT_EQ(m.rfind("box: the mesh needs about ", 0), 0u) << m;
  EXPECT_NE(m.find("100 × 100 × 100 cells, 1000000 H8 elements"), std::string::npos) << m;
  EXPECT_NE(m.find("more than the 50 MB available (FDEM_MEMORY_LIMIT)"), std::string::npos) << m;
  // T4 takes more per cell: 30³ fits as H8 (3.5 MB) but not as T4 (8 MB) under 6 MB.
  const WithMemoryLimit tighter("6M");
  EXPECT_NO_THROW((void)make_box(Vec3::Zero(), Vec3::Ones(), {30, 30, 30}, ElementType::H8));
  EXPECT_NE(refusal([] {
              (void)make_box(Vec3::Zero(), Vec3::Ones(), {30, 30, 30}, ElementType::T4);
            }).find("162000 T4 elements"),
            std::string::npos);
}

TEST(GeneratorGuards, ThePlateAndTheHalfPlateCheckTheBudgetToo) {
  const WithMemoryLimit limit("1M");
  NotchedPlateSpec plate;
  plate.element_size = plate.notch_element_size = 0.01; // 301 × 100 × 1 cells
  plate.layers = 10;
  EXPECT_NE(refusal([&] { (void)make_notched_plate(plate); }).find("(FDEM_MEMORY_LIMIT)"),
            std::string::npos);
  KalthoffSpec k;
  k.layers = 50;
  EXPECT_NE(refusal([&] { (void)make_kalthoff_half_plate(k); }).find("(FDEM_MEMORY_LIMIT)"),
            std::string::npos);
}

} // namespace
} // namespace fdem
