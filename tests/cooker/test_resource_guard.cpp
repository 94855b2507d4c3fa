// The cooker's resource guard (cooker/resource_guard.hpp) and the memory budget
// it compares with (shared/util/memory_budget.hpp): the estimate against the
// analytic sphere count of a cube, refusal before any allocation that scales
// with the answer, and FDEM_MEMORY_LIMIT.

#include "cooker/cook.hpp"
#include "cooker/primitive_shells.hpp"
#include "cooker/resource_guard.hpp"
#include "shared/util/error.hpp"
#include "shared/util/memory_budget.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>

namespace fdem {
namespace {

// Sets an environment variable for one scope.
class ScopedEnv {
public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (had_)
      setenv(name_, old_.c_str(), 1);
    else
      unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

CookConfig config(double r_mean, double spread) {
  CookConfig c;
  c.radii.mean = r_mean;
  c.radii.spread = spread;
  c.quality_samples = 0;
  return c;
}

std::string refusal(const Shell& shell, const CookConfig& c) {
  try {
    (void)cook(shell, c);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "cook() did not refuse";
  return {};
}

TEST(CookEstimate, SphereCountIsPhiVOverTheMeanSphereVolume) {
  // Monodisperse: N = φ L³ / (4/3 π r³); the grid: (⌈L / h⌉ + 2)³, h = 2.5 r.
  const double side = 0.1, r = 1e-3;
  const Shell cube = make_box_shell(Vec3::Zero(), Vec3::Constant(side));
  CookConfig c = config(r, 0.0);
  const cooker::CookEstimate e = cooker::estimate_cook(cube, c);
  EXPECT_NEAR(e.shell_volume, side * side * side, 1e-15);
  const double n =
      c.volume_fraction * side * side * side / (4.0 / 3.0 * std::numbers::pi * r * r * r);
  EXPECT_NEAR(e.spheres, n, 1e-9 * n);
  EXPECT_DOUBLE_EQ(e.grid_cells, std::pow(std::ceil(side / (2.5 * r)) + 2.0, 3));
  // Verlet neighbours within 2.5 r at φ: φ 2.5³ = 9.7; bond candidates (i < j)
  // of the first search, within 2.2 r: φ 2.2³ / 2 = 3.3.
  EXPECT_NEAR(e.verlet_neighbours, c.volume_fraction * 15.625, 1e-9);
  EXPECT_NEAR(e.bond_candidates, 0.5 * c.volume_fraction * 2.2 * 2.2 * 2.2, 1e-9);
  // The inside-out cube has the same estimate.
  Shell inverted = cube;
  inverted.triangles.col(1).swap(inverted.triangles.col(2));
  EXPECT_DOUBLE_EQ(cooker::estimate_cook(inverted, c).spheres, e.spheres);
  // A wider spread at the same mean radius: larger r_max, more neighbours each.
  EXPECT_GT(cooker::estimate_cook(cube, config(r, 0.5)).bytes_per_sphere, e.bytes_per_sphere);
}

TEST(CookEstimate, HugeShellWithATinyRadiusIsRefusedQuicklyWithTheEstimate) {
  // 1 km cube, 1 µm spheres (uniform ±25 %: E[r³] = 1.0625 r̄³): 1.39e26
  // spheres, refused before the shell is even turned into a query structure.
  const Shell cube = make_box_shell(Vec3::Zero(), Vec3::Constant(1000.0));
  CookConfig c = config(1e-6, 0.25);
  c.max_particles = 1'000'000'000'000;
  const auto t0 = std::chrono::steady_clock::now();
  const std::string m = refusal(cube, c);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 0.5) << m;
  EXPECT_NE(m.find("needs about 1.39"), std::string::npos) << m; // 1.39e26 spheres
  EXPECT_NE(m.find("e+26 spheres"), std::string::npos) << m;
  EXPECT_NE(m.find("shell volume 1e+09 m^3"), std::string::npos) << m;
  // Within max_particles' default the count is what is refused.
  c.max_particles = 50'000'000;
  EXPECT_NE(refusal(cube, c).find("the limit is 50000000"), std::string::npos);
}

TEST(CookEstimate, MemoryBudgetRefusesWithTheEstimate) {
  const Shell cube = make_box_shell(Vec3::Zero(), Vec3::Constant(0.1));
  const CookConfig c = config(1e-3, 0.25); // 1.4e5 spheres, well under max_particles
  const cooker::CookEstimate e = cooker::estimate_cook(cube, c);
  ASSERT_GT(e.bytes, 10e6);
  {
    const ScopedEnv limit("FDEM_MEMORY_LIMIT", "10M");
    const std::string m = refusal(cube, c);
    EXPECT_NE(m.find("needs about " + format_bytes(e.bytes)), std::string::npos) << m;
    EXPECT_NE(m.find("10 MB available (FDEM_MEMORY_LIMIT)"), std::string::npos) << m;
    EXPECT_NE(m.find(" B per sphere"), std::string::npos) << m;
  }
  {
    const ScopedEnv limit("FDEM_MEMORY_LIMIT", cat(std::ceil(e.bytes)).c_str());
    EXPECT_NO_THROW(cooker::check_cook_resources(cube, c));
  }
}

TEST(MemoryBudget, LimitFromTheEnvironment) {
  {
    const ScopedEnv limit("FDEM_MEMORY_LIMIT", "1.5G");
    EXPECT_DOUBLE_EQ(memory_budget().bytes, 1.5e9);
    EXPECT_EQ(memory_budget().source, "FDEM_MEMORY_LIMIT");
  }
  for (const char* bad : {"lots", "-1G", "0", "1X", "G", "nan", "1e400"}) {
    const ScopedEnv limit("FDEM_MEMORY_LIMIT", bad);
    EXPECT_THROW(memory_budget(), InputError) << bad;
  }
  {
    const ScopedEnv limit("FDEM_MEMORY_LIMIT", "");
    const MemoryBudget b = memory_budget(); // the system's figure, on Linux MemAvailable
    EXPECT_GT(b.bytes, 0.0);
    EXPECT_NE(b.source, "FDEM_MEMORY_LIMIT");
  }
}

TEST(MemoryBudget, BytesReadAsText) {
  EXPECT_EQ(format_bytes(512), "512 B");
  EXPECT_EQ(format_bytes(1500), "1.5 kB");
  EXPECT_EQ(format_bytes(640e6), "640 MB");
  EXPECT_EQ(format_bytes(3.25e9), "3.2 GB");
  EXPECT_EQ(format_bytes(2.5e18), "2.5e+06 TB");
}

} // namespace
} // namespace fdem
