// Region packing at a notch: a region whose shell wraps around a slot tip and
// holds a one-cell fin thinner than the largest spheres. Spheres pushed into the fin
// jam there (overlap 6–18 % of r with both flanks, however long the relaxation runs): the
// cooker removes the few jammed ones and converges. Measuring that needs the wall rule
// to ignore the slot's far flank, which a sphere sees from outside (it counted as an
// overlap of several radii and put 30–40 spheres over the removal budget).
#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/generators.hpp"
#include "solver/remesh/region_packing.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace fdem;

TEST(RegionPacking, SpheresJammedInAFinThinnerThanThemAreRemoved) {
  // The old Kalthoff grid at the tip: 2.5 mm cells, a 1 mm notch-wide row at y = 24.5–25.5
  // mm through the plate, the slot (that row for x < 50 mm) removed.
  std::vector<double> xs, ys, zs{0, 0.0045, 0.009};
  for (int i = 0; i <= 40; ++i) xs.push_back(0.0025 * i);
  for (int j = 0; j <= 9; ++j) ys.push_back(0.0025 * j);
  ys.push_back(0.0245);
  ys.push_back(0.0255);
  for (int j = 11; j <= 40; ++j) ys.push_back(0.0025 * j);
  const auto keep = [&](Index i, Index j, Index) {
    return !(xs[static_cast<std::size_t>(i)] < 0.05 - 1e-9 && j == 10);
  };
  const VolumeMesh mesh = make_grid(xs, ys, zs, ElementType::H8, keep);
  const FaceAdjacency adjacency = build_face_adjacency(mesh);
  // The cells within 4 mm of the tip: around the slot's end, and one fin cell of the
  // notch-wide row ahead of it.
  std::vector<Index> region;
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    Vec3 c = Vec3::Zero();
    for (int a = 0; a < 8; ++a) c += mesh.nodes.row(mesh.elements(e, a)).transpose() / 8.0;
    if (std::hypot(c.x() - 0.05, c.y() - 0.025) < 0.004) region.push_back(e);
  }
  ASSERT_EQ(region.size(), 20u);
  int with_removal = 0;
  for (const std::uint64_t seed : {1, 2, 4, 6}) {
    CookConfig cook;
    cook.radii.mean = 0.5e-3; // diameters 0.75–1.25 mm against the 1 mm fin
    cook.radii.spread = 0.25;
    cook.seed = seed;
    cook.bond_gap_factor = 0.05;
    const PackedRegion r = pack_region(mesh, adjacency, region, cook, 8000.0, "notch region");
    for (const std::string& w : r.report.warnings)
      with_removal += w.find("jammed") != std::string::npos ? 1 : 0;
    EXPECT_EQ(r.report.quality.outside, 0) << "seed " << seed;
    EXPECT_EQ(r.report.quality.wall_violations, 0) << "seed " << seed;
    EXPECT_LE(r.report.quality.overlap_max, cook.overlap_tolerance) << "seed " << seed;
    EXPECT_GT(r.packing.num_particles(), 350) << "seed " << seed;
  }
  EXPECT_GE(with_removal, 2); // seeds 1, 4 and 6 jam
}
