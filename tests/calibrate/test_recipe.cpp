// The packing recipes' coordination scope (the size study, docs/calibration.md): the bulk recipe's
// rule makes the mean coordination of the bulk hit its target whatever the block size, the scope is
// part of the cache key, and a calibration stores the bond gap factor its blocks were bonded with.

#include "calibrate/calibrate.hpp"
#include "calibrate/reference_block.hpp"
#include "cooker/cook.hpp"
#include "shared/io/calibration_cache.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace fdem::calibration {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(FDEM_TEST_TMP) / ("calibrate-recipe-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  fs::remove(p);
  return p;
}

struct BulkCoordination {
  Index spheres = 0;
  double mean = 0.0;
};

// Spheres at depth ≥ 4 r̄ below the faces of the block, from the box itself (not the cooker's
// distance queries), and their mean number of bonds.
BulkCoordination bulk_coordination(const ReferenceBlock& b, double r_mean) {
  const Packing& p = b.packing;
  std::vector<Index> z(p.num_particles(), 0);
  for (Index k = 0; k < p.num_bonds(); ++k) {
    ++z[p.pairs(k, 0)];
    ++z[p.pairs(k, 1)];
  }
  BulkCoordination out;
  Index ends = 0;
  for (Index i = 0; i < p.num_particles(); ++i) {
    const Vec3 x = p.position.row(i).transpose();
    const double depth = std::min((x - b.box.lo).minCoeff(), (b.box.hi - x).minCoeff());
    if (depth < bulk_depth_factor * r_mean) continue;
    ++out.spheres;
    ends += z[i];
  }
  out.mean = out.spheres ? double(ends) / double(out.spheres) : 0.0;
  return out;
}

TEST(Recipe, TheScopeIsPartOfTheKey) {
  const CalibrationRecipe all = recipe_by_name("default"), bulk = recipe_by_name("bulk");
  EXPECT_EQ(all.coordination_scope, "all");
  EXPECT_EQ(bulk.coordination_scope, "bulk");
  // Everything else is the same recipe.
  EXPECT_EQ(all.radius_distribution, bulk.radius_distribution);
  EXPECT_EQ(all.radius_spread, bulk.radius_spread);
  EXPECT_EQ(all.coordination_target, bulk.coordination_target);
  const std::string ka = calibration_key(all, 0.3, 200e9, 0.3);
  const std::string kb = calibration_key(bulk, 0.3, 200e9, 0.3);
  EXPECT_NE(ka, kb);
  EXPECT_NE(ka.find(",z=6.2,scope=all,"), std::string::npos) << ka;
  EXPECT_NE(kb.find(",z=6.2,scope=bulk,"), std::string::npos) << kb;
}

TEST(Recipe, BulkScopeHitsTheTargetInTheBulkOfBlocksOfTwoSizes) {
  // ε is the smallest gap at which the bond ends on bulk spheres reach round(6.2 N_b); the last
  // bond adds at most two, so the bulk mean is 6.2 within 1.5/N_b: exact, not statistical. The
  // default recipe, counting all spheres, leaves the bulk above its target by an amount that
  // falls with the block size (the wall layer weighs less): the size dependence the bulk scope
  // removes.
  BlockOptions o;
  double all_previous = 0.0;
  for (const Index n : {Index(1500), Index(6000)}) {
    SCOPED_TRACE(n);
    o.particles = n;
    const ReferenceBlock b = pack_reference_block(recipe_by_name("bulk"), o, 3);
    const BulkCoordination c = bulk_coordination(b, o.radius_mean);
    ASSERT_GT(c.spheres, n / 8);
    EXPECT_NEAR(c.mean, 6.2, 1.5 / double(c.spheres));
    EXPECT_EQ(b.packing.meta.quality.at("coordination_scope_bulk"), 1.0);
    EXPECT_LT(b.packing.meta.coordination_mean, 6.2 - 0.3); // the wall layer's share

    const ReferenceBlock d = pack_reference_block(recipe_by_name("default"), o, 3);
    const BulkCoordination cd = bulk_coordination(d, o.radius_mean);
    EXPECT_NEAR(d.packing.meta.coordination_mean, 6.2, 1.0 / double(n));
    EXPECT_GT(cd.mean, 6.2 + 0.4);
    if (all_previous > 0.0) {
      EXPECT_LT(cd.mean, all_previous - 0.1);
    }
    all_previous = cd.mean;
  }
}

TEST(Recipe, BulkScopeRefusesBlocksWithoutABulk) {
  BlockOptions o;
  o.particles = 300; // a few dozen spheres 4 r̄ below the wall
  try {
    pack_reference_block(recipe_by_name("bulk"), o, 1);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("reference block of 300 spheres (recipe 'bulk')"), std::string::npos) << m;
    EXPECT_NE(m.find("coordination scope bulk: only "), std::string::npos) << m;
  }
}

TEST(Recipe, TheEntryStoresTheBlocksBondGapFactor) {
  log::Capture quiet(log::Level::warn);
  const fs::path cache = scratch("bulk.h5");
  CalibrateOptions o;
  o.E = 200e9;
  o.nu = 0.3;
  o.recipe = "bulk";
  o.cache = cache.string();
  o.particles = 1200;
  o.seeds = 2;
  o.scan_points = 3;
  o.json = true;
  std::ostringstream out;
  ASSERT_EQ(run_calibrate(o, "", out), 0);

  // The blocks the fit used, packed again: the entry holds the mean and spread of their ε.
  BlockOptions bo;
  bo.particles = o.particles;
  std::vector<double> eps;
  for (const std::uint64_t seed : {1u, 2u})
    eps.push_back(pack_reference_block(recipe_by_name("bulk"), bo, seed)
                      .packing.meta.quality.at("gap_factor"));
  const double mean = 0.5 * (eps[0] + eps[1]);
  const double spread = std::abs(eps[0] - eps[1]) / std::sqrt(2.0);

  const std::string key = calibration_key(recipe_by_name("bulk"), o.nu_mu, o.E, o.nu);
  const std::optional<CalibrationEntry> e = CalibrationCache::open(cache).find(key);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->recipe.coordination_scope, "bulk");
  EXPECT_NEAR(e->bond_gap_factor, mean, 1e-15);
  EXPECT_NEAR(e->bond_gap_factor_spread, spread, 1e-15);
  EXPECT_GT(e->bond_gap_factor, 0.0);
  EXPECT_LT(e->bond_gap_factor, max_auto_gap_factor);
  EXPECT_NE(out.str().find("\"coordination_scope\":\"bulk\""), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("\"bond_gap_factor\":"), std::string::npos) << out.str();
  EXPECT_EQ(to_json(*e) + "\n", out.str());

  // A fixed ε of the entry's value bonds a block of the recipe like its own rule did, within
  // the seeds' spread of ε: what the solver can do with the entry on parts without a bulk.
  bo.bond_gap_factor = e->bond_gap_factor;
  const ReferenceBlock fixed = pack_reference_block(recipe_by_name("bulk"), bo, 1);
  EXPECT_EQ(fixed.packing.meta.quality.at("gap_factor"), e->bond_gap_factor);
  EXPECT_NE(fixed.packing.meta.config.find("bond_gap_factor: "), std::string::npos);
}

} // namespace
} // namespace fdem::calibration
