// Shell preparation (cooker/shell_geometry.hpp): closest points against an
// independent distance, the pseudonormal sign, topology checks, and the
// primitive shells the other tests use.

#include "cooker/primitive_shells.hpp"
#include "cooker/random.hpp"
#include "cooker/shell_geometry.hpp"
#include "cooker_test_util.hpp"
#include "shared/util/error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

namespace fdem {
namespace {

using cooker::Feature;
using cooker::ShellGeometry;

TEST(ClosestPointOnTriangle, MatchesIndependentDistanceEverywhere) {
  cooker::Rng rng(1);
  const Vec3 a(0, 0, 0), b(1, 0.1, 0), c(0.3, 0.8, 0.2);
  int features[7] = {};
  for (int k = 0; k < 5000; ++k) {
    const Vec3 p(rng.uniform(-1, 2), rng.uniform(-1, 2), rng.uniform(-1, 1));
    const auto tp = cooker::closest_point_on_triangle(p, a, b, c);
    ASSERT_NEAR(std::sqrt(tp.distance2), test::triangle_distance(p, a, b, c), 1e-12);
    ASSERT_NEAR((tp.point - p).squaredNorm(), tp.distance2, 1e-12);
    ++features[int(tp.feature)];
  }
  for (int f = 0; f < 7; ++f) EXPECT_GT(features[f], 0) << "feature " << f << " never found";
}

TEST(ShellGeometry, PrimitiveShellsAreValidAndOutward) {
  const double pi = std::numbers::pi;
  struct Case {
    const char* name;
    Shell shell;
    double volume, tolerance;
  };
  const Case cases[] = {
      {"box", make_box_shell(Vec3(0, 0, 0), Vec3(1, 2, 3), {2, 3, 1}), 6.0, 1e-12},
      {"icosphere", make_icosphere_shell(Vec3(1, 0, 0), 2.0, 3), 4.0 / 3.0 * pi * 8, 0.02},
      {"torus", make_torus_shell(Vec3::Zero(), 3.0, 1.0, 64, 32), 2 * pi * pi * 3.0, 0.01},
      {"bracket", make_l_bracket_shell(4.0, 1.0, 2.0), (4.0 + 3.0) * 1.0 * 2.0, 1e-12},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    bool reoriented = true;
    const ShellGeometry g(c.shell, c.name, &reoriented);
    EXPECT_FALSE(reoriented);
    EXPECT_NEAR(g.volume(), c.volume, c.tolerance * c.volume);
    EXPECT_LE(g.volume(), c.volume * (1 + 1e-12)); // inscribed polyhedra
  }
}

TEST(ShellGeometry, PseudonormalSignIsExactOnANonConvexShell) {
  // The L bracket has a reflex edge, where a face normal alone gives the
  // wrong side; the pseudonormal at the closest point never does.
  const double leg = 4, th = 1, depth = 2;
  const Shell s = make_l_bracket_shell(leg, th, depth);
  const ShellGeometry g(s, "bracket");
  cooker::Rng rng(2);
  for (int k = 0; k < 3000; ++k) {
    const Vec3 p(rng.uniform(-0.5, 4.5), rng.uniform(-0.5, 4.5), rng.uniform(-0.5, 2.5));
    double best = 1e300;
    Index bt = -1;
    cooker::TrianglePoint btp{Vec3::Zero(), 0.0, Feature::face};
    for (Index t = 0; t < g.num_triangles(); ++t) {
      const auto tp = g.closest_on_triangle(t, p);
      if (tp.distance2 < best) {
        best = tp.distance2;
        bt = t;
        btp = tp;
      }
    }
    if (std::sqrt(best) < 1e-9) continue;
    const bool inside = (p - btp.point).dot(g.pseudonormal(bt, btp.feature)) < 0;
    ASSERT_EQ(inside, test::in_l_bracket(p, leg, th, depth)) << p.transpose();
    ASSERT_NEAR(std::sqrt(best), test::shell_distance(s, p), 1e-12);
  }
}

TEST(ShellGeometry, FeatureKeysAndMultiplicities) {
  const Shell s = make_box_shell(Vec3::Zero(), Vec3::Ones());
  const ShellGeometry g(s, "box");
  // A point beyond corner (1, 1, 1): every triangle at that vertex reports it,
  // as many as the vertex's valence.
  const Vec3 p(2, 2, 2);
  std::map<std::uint64_t, int> seen;
  std::map<std::uint64_t, int> needed;
  for (Index t = 0; t < g.num_triangles(); ++t) {
    const auto tp = g.closest_on_triangle(t, p);
    if ((tp.point - Vec3::Ones()).norm() < 1e-12) {
      ++seen[g.feature_key(t, tp.feature)];
      needed[g.feature_key(t, tp.feature)] = g.feature_multiplicity(t, tp.feature);
    }
  }
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen.begin()->second, needed.begin()->second);
  EXPECT_GE(seen.begin()->second, 3);
}

TEST(ShellGeometry, InsideOutShellIsTurnedOutward) {
  Shell s = make_icosphere_shell(Vec3::Zero(), 1.0, 1);
  s.triangles.col(1).swap(s.triangles.col(2));
  bool reoriented = false;
  const ShellGeometry g(s, "flipped", &reoriented);
  EXPECT_TRUE(reoriented);
  EXPECT_GT(g.volume(), 0.0);
  // Outward again: the face normal points away from the centre.
  const Vec3 c = (g.corner(0, 0) + g.corner(0, 1) + g.corner(0, 2)) / 3;
  EXPECT_GT(g.pseudonormal(0, Feature::face).dot(c), 0.0);
}

TEST(ShellGeometry, BrokenShellsAreInputErrors) {
  const Shell good = make_box_shell(Vec3::Zero(), Vec3::Ones());
  {
    Shell open = good;
    open.triangles.conservativeResize(open.triangles.rows() - 1, 3);
    EXPECT_THROW(ShellGeometry(open, "open"), InputError);
  }
  {
    Shell twisted = good;
    std::swap(twisted.triangles(3, 1), twisted.triangles(3, 2));
    EXPECT_THROW(ShellGeometry(twisted, "twisted"), InputError);
  }
  {
    Shell bad_index = good;
    bad_index.triangles(0, 0) = 99;
    EXPECT_THROW(ShellGeometry(bad_index, "index"), InputError);
  }
  {
    // A tetrahedron squashed flat: closed and oriented, but no volume.
    Shell flat;
    flat.vertices.resize(4, 3);
    flat.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0;
    flat.triangles.resize(4, 3);
    flat.triangles << 0, 1, 2, 0, 3, 1, 1, 3, 2, 0, 2, 3;
    EXPECT_THROW(ShellGeometry(flat, "flat"), InputError);
  }
  {
    Shell degenerate = good;
    degenerate.vertices.row(degenerate.triangles(0, 1)) =
        degenerate.vertices.row(degenerate.triangles(0, 0));
    EXPECT_THROW(ShellGeometry(degenerate, "degenerate"), InputError);
  }
  try {
    Shell open = good;
    open.triangles.conservativeResize(open.triangles.rows() - 1, 3);
    ShellGeometry(open, "part.stl");
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("part.stl"), std::string::npos) << m;
    EXPECT_NE(m.find("edge"), std::string::npos) << m;
  }
}

} // namespace
} // namespace fdem
