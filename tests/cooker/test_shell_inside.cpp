// Embree queries (cooker/shell_inside.hpp) against analytic solids and brute
// force; the background grid's labels (cooker/cell_grid.hpp).

#include "cooker/cell_grid.hpp"
#include "cooker/primitive_shells.hpp"
#include "cooker/random.hpp"
#include "cooker/shell_inside.hpp"
#include "cooker_test_util.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace fdem {
namespace {

using cooker::ShellGeometry;
using cooker::ShellQuery;

TEST(ShellQuery, InsideAgreesWithAnalyticSphere) {
  const Shell s = make_icosphere_shell(Vec3(0.1, -0.2, 0.3), 1.0, 4);
  const ShellGeometry g(s, "sphere");
  const ShellQuery q(g);
  cooker::Rng rng(3);
  int tested = 0;
  for (int k = 0; k < 5000; ++k) {
    const Vec3 p = Vec3(0.1, -0.2, 0.3) +
                   Vec3(rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5));
    const double rho = (p - Vec3(0.1, -0.2, 0.3)).norm();
    // The inscribed polyhedron lies within 0.2 % of R below the sphere.
    if (rho > 0.995 && rho < 1.0) continue;
    ASSERT_EQ(q.inside(p), rho < 1.0) << p.transpose();
    ++tested;
  }
  EXPECT_GT(tested, 4700);
}

TEST(ShellQuery, InsideAgreesWithAnalyticTorusAndItsHole) {
  const double major = 3, minor = 1;
  const Shell s = make_torus_shell(Vec3::Zero(), major, minor, 96, 48);
  const ShellGeometry g(s, "torus");
  const ShellQuery q(g);
  cooker::Rng rng(4);
  int in = 0, hole = 0;
  for (int k = 0; k < 5000; ++k) {
    const Vec3 p(rng.uniform(-4.5, 4.5), rng.uniform(-4.5, 4.5), rng.uniform(-1.5, 1.5));
    const double depth = test::torus_depth(p, major, minor);
    if (depth > -0.01 && depth < 0.01) continue; // within the facets' sagitta
    const bool inside = q.inside(p);
    ASSERT_EQ(inside, depth > 0) << p.transpose();
    in += inside;
    hole += std::hypot(p.x(), p.y()) < major - minor;
  }
  EXPECT_GT(in, 250);
  EXPECT_GT(hole, 250); // points in the hole were tested, and found outside
}

TEST(ShellQuery, ClosestAndNearTrianglesMatchBruteForce) {
  const Shell s = make_torus_shell(Vec3::Zero(), 3.0, 1.0, 16, 8);
  const ShellGeometry g(s, "torus");
  const ShellQuery q(g);
  cooker::Rng rng(5);
  std::vector<Index> near;
  for (int k = 0; k < 150; ++k) {
    const Vec3 p(rng.uniform(-4.5, 4.5), rng.uniform(-4.5, 4.5), rng.uniform(-1.5, 1.5));
    const double d = test::shell_distance(s, p);
    const auto c = q.closest(p, 10.0);
    ASSERT_TRUE(c.found);
    ASSERT_NEAR(c.distance, d, 1e-12);
    if (d > 1e-6) {
      ASSERT_EQ(c.inside, q.inside(p)) << p.transpose();
    }
    // Bounded: nothing within a radius just below the distance.
    EXPECT_FALSE(q.closest(p, 0.999 * d).found);

    const double radius = 0.7;
    q.triangles_within(p, radius, near);
    std::vector<Index> brute;
    for (Index t = 0; t < s.triangles.rows(); ++t)
      if (test::triangle_distance(p, s.vertices.row(s.triangles(t, 0)).transpose(),
                                  s.vertices.row(s.triangles(t, 1)).transpose(),
                                  s.vertices.row(s.triangles(t, 2)).transpose()) <= radius)
        brute.push_back(t);
    ASSERT_EQ(near, brute);
  }
}

TEST(CellGrid, LabelsAreConsistentWithTheShell) {
  const Shell s = make_l_bracket_shell(4.0, 1.0, 2.0);
  const ShellGeometry g(s, "bracket");
  const ShellQuery q(g);
  const double h = 0.25, band = 0.1;
  const cooker::CellGrid grid = cooker::build_cell_grid(q, h, band, 2);
  cooker::Rng rng(6);
  int counts[3] = {};
  for (Index c = 0; c < grid.num_cells(); ++c) {
    ++counts[int(grid.label[c])];
    for (int k = 0; k < 2; ++k) {
      const Vec3 p = grid.centre(c) + h * Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5),
                                               rng.uniform(-0.5, 0.5));
      const double d = test::shell_distance(s, p);
      if (grid.label[c] == cooker::CellLabel::boundary) {
        // Every triangle within `band` of a point of the cell is listed.
        for (Index t = 0; t < s.triangles.rows(); ++t) {
          const double dt =
              test::triangle_distance(p, s.vertices.row(s.triangles(t, 0)).transpose(),
                                      s.vertices.row(s.triangles(t, 1)).transpose(),
                                      s.vertices.row(s.triangles(t, 2)).transpose());
          if (dt > band) continue;
          const auto* b = grid.near_triangle.data() + grid.near_offset[c];
          const auto* e = grid.near_triangle.data() + grid.near_offset[c + 1];
          ASSERT_NE(std::find(b, e, t), e) << "cell " << c << " misses triangle " << t;
        }
      } else {
        ASSERT_GT(d, band) << "non-boundary cell " << c << " is near the surface";
        ASSERT_EQ(grid.label[c] == cooker::CellLabel::inside, test::in_l_bracket(p, 4, 1, 2));
      }
    }
  }
  EXPECT_GT(counts[int(cooker::CellLabel::inside)], 0);
  EXPECT_GT(counts[int(cooker::CellLabel::outside)], 0);
  // Same grid whatever the thread count.
  const cooker::CellGrid one = cooker::build_cell_grid(q, h, band, 1);
  EXPECT_EQ(one.label, grid.label);
  EXPECT_EQ(one.near_triangle, grid.near_triangle);
}

} // namespace
} // namespace fdem
