// fdem::cook (cooker/cook.hpp) at reduced size on four reference parts: every
// property of the packing file checked against independent references
// (analytic solids, brute-force distances and pair searches), the bond rule,
// reproducibility, and each bad input.

#include "cooker/cook.hpp"
#include "cooker/primitive_shells.hpp"
#include "cooker_test_util.hpp"
#include "shared/util/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numeric>
#include <set>
#include <string>

namespace fdem {
namespace {

struct Part {
  std::string name;
  Shell shell;
  double volume;                       // of the solid (the polyhedron is within 2 % of it)
  std::function<bool(const Vec3&)> in; // analytic inside test of the solid
  // For curved solids: the analytic depth below the surface. The inscribed
  // mesh lies at most `sagitta` below it, so a centre deeper than r + sagitta
  // needs no brute-force distance (which is slow in Debug builds).
  std::function<double(const Vec3&)> depth;
  double sagitta = 0;
};

// How deep the mesh's face centroids and edge midpoints lie below the analytic
// surface, with a 50 % margin for the points between them.
double sagitta_of(const Shell& s, const std::function<double(const Vec3&)>& depth) {
  double worst = 0;
  for (Index t = 0; t < s.triangles.rows(); ++t) {
    const Vec3 a = s.vertices.row(s.triangles(t, 0)), b = s.vertices.row(s.triangles(t, 1)),
               c = s.vertices.row(s.triangles(t, 2));
    for (const Vec3& p :
         {Vec3((a + b + c) / 3), Vec3((a + b) / 2), Vec3((b + c) / 2), Vec3((c + a) / 2)})
      worst = std::max(worst, depth(p));
  }
  return 1.5 * worst;
}

Part part(const std::string& name) {
  const double pi = 3.14159265358979323846;
  if (name == "cube")
    return {name,
            make_box_shell(Vec3::Zero(), Vec3::Constant(0.02)),
            8e-6,
            [](const Vec3& p) { return (p.array() > 0).all() && (p.array() < 0.02).all(); },
            {}};
  if (name == "sphere") {
    Part p{name, make_icosphere_shell(Vec3::Zero(), 0.01, 2), 4.0 / 3.0 * pi * 1e-6,
           [](const Vec3& x) { return x.norm() < 0.01; },
           [](const Vec3& x) { return 0.01 - x.norm(); }};
    p.sagitta = sagitta_of(p.shell, p.depth);
    return p;
  }
  if (name == "torus") {
    Part p{name, make_torus_shell(Vec3::Zero(), 0.012, 0.005, 32, 16), 2 * pi * pi * 0.012 * 25e-6,
           [](const Vec3& x) { return test::torus_depth(x, 0.012, 0.005) > 0; },
           [](const Vec3& x) { return test::torus_depth(x, 0.012, 0.005); }};
    p.sagitta = sagitta_of(p.shell, p.depth);
    return p;
  }
  return {name,
          make_l_bracket_shell(0.02, 0.006, 0.01),
          (0.02 + 0.014) * 0.006 * 0.01,
          [](const Vec3& p) { return test::in_l_bracket(p, 0.02, 0.006, 0.01); },
          {}};
}

// A configuration for about n spheres of uniform ±25 % radii.
CookConfig config_for(double volume, double n, std::uint64_t seed = 7) {
  CookConfig c;
  c.radii.kind = RadiusKind::uniform;
  c.radii.spread = 0.25;
  c.radii.mean = 1.0;
  c.radii.mean = std::cbrt(c.volume_fraction * volume / (n * c.radii.mean_volume()));
  c.seed = seed;
  c.quality_samples = 20000;
  return c;
}

struct PairGap {
  Index i, j;
  double gap; // relative: d / (r_i + r_j) − 1
};

// All pairs closer than (1 + max_gap)(r_i + r_j), by a sweep along x.
std::vector<PairGap> brute_pairs(const Packing& p, double max_gap) {
  const Index n = p.num_particles();
  std::vector<Index> order(n);
  std::iota(order.begin(), order.end(), Index{0});
  std::sort(order.begin(), order.end(),
            [&](Index a, Index b) { return p.position(a, 0) < p.position(b, 0); });
  const double reach = (1 + max_gap) * 2 * p.radius.maxCoeff();
  std::vector<PairGap> out;
  for (Index a = 0; a < n; ++a)
    for (Index b = a + 1; b < n; ++b) {
      const Index i = order[a], j = order[b];
      if (p.position(j, 0) - p.position(i, 0) > reach) break;
      const double gap =
          (p.position.row(i) - p.position.row(j)).norm() / (p.radius[i] + p.radius[j]) - 1;
      if (gap <= max_gap) out.push_back({std::min(i, j), std::max(i, j), gap});
    }
  return out;
}

void expect_bond_rule(const Packing& p, double eps) {
  std::set<std::pair<Index, Index>> bonded;
  for (Index k = 0; k < p.num_bonds(); ++k) {
    const Index i = p.pairs(k, 0), j = p.pairs(k, 1);
    ASSERT_LT(i, j);
    ASSERT_GE(i, 0);
    ASSERT_LT(j, p.num_particles());
    if (k > 0) {
      ASSERT_LT(std::pair(p.pairs(k - 1, 0), p.pairs(k - 1, 1)), std::pair(i, j));
    }
    bonded.insert({i, j});
  }
  Index expected = 0;
  for (const auto& q : brute_pairs(p, eps + 1e-3)) {
    if (std::abs(q.gap - eps) < 1e-12) continue; // on the threshold: either way
    const bool want = q.gap <= eps;
    expected += want;
    ASSERT_EQ(bonded.count({q.i, q.j}) == 1, want)
        << "pair " << q.i << "," << q.j << " gap " << q.gap;
  }
  EXPECT_NEAR(double(expected), double(p.num_bonds()), 2.0);
}

class CookPart : public ::testing::TestWithParam<std::string> {};

TEST_P(CookPart, SpheresStayInsideDenseWithSmallOverlapsAndTheBondRule) {
  const Part pt = part(GetParam());
  const CookConfig cfg = config_for(pt.volume, 1500);
  const CookResult res = cook(pt.shell, cfg);
  const Packing& p = res.packing;
  const QualityReport& q = res.quality;
  const Index n = p.num_particles();
  const double tol = cfg.overlap_tolerance;
  ASSERT_GT(n, 1000);
  ASSERT_LT(n, 2000);

  // Inside the solid, and no closer to the mesh than r (1 − tol).
  const test::MeshDistance distance(pt.shell);
  Index touching = 0;
  const double eps = q.gap_factor;
  for (Index i = 0; i < n; ++i) {
    const Vec3 x = p.position.row(i).transpose();
    const double r = p.radius[i];
    ASSERT_TRUE(pt.in(x)) << "centre " << i << " outside the " << pt.name;
    if (pt.depth && pt.depth(x) - pt.sagitta > r * (1 + std::max(eps, tol)) + 1e-9) {
      ASSERT_EQ(p.on_boundary[i], 0) << "sphere " << i << " is far from the wall";
      continue;
    }
    const double d = distance(x);
    ASSERT_GE(d, r * (1 - tol) * (1 - 1e-9)) << "sphere " << i << " crosses the wall";
    // on_boundary: the bond rule against the mirror image, gap ≤ max(ε, tol) r.
    const double touch = std::max(eps, tol);
    if (std::abs(d - r - touch * r) > 1e-9 * r) {
      ASSERT_EQ(p.on_boundary[i] == 1, d - r <= touch * r) << "sphere " << i;
    }
    touching += p.on_boundary[i];
  }
  EXPECT_GT(touching, n / 20); // the wall layer is there
  EXPECT_EQ(q.outside, 0);
  EXPECT_EQ(q.wall_violations, 0);

  // Overlaps, by brute force.
  double worst = 0;
  for (const auto& pr : brute_pairs(p, 0.0))
    worst = std::max(worst, -pr.gap * (p.radius[pr.i] + p.radius[pr.j]) /
                                std::min(p.radius[pr.i], p.radius[pr.j]));
  EXPECT_LE(worst, tol);
  EXPECT_NEAR(q.overlap_max, worst, 1e-9);

  // Density: a sane band at this size (the bench measures the targets).
  EXPECT_GT(q.volume_fraction_overall, 0.45);
  EXPECT_LT(q.volume_fraction_overall, 0.62);
  EXPECT_GT(q.volume_fraction_bulk, 0.57);
  EXPECT_LT(q.volume_fraction_bulk, 0.66);
  double solid = 0;
  for (Index i = 0; i < n; ++i)
    solid += 4.0 / 3.0 * 3.14159265358979323846 * std::pow(p.radius[i], 3);
  EXPECT_NEAR(p.meta.volume_fraction, solid / test::polyhedron_volume(pt.shell), 1e-9);

  // Coordination: 2M/N on target (M rounds C·N/2), the bond rule exact.
  EXPECT_NEAR(2.0 * p.num_bonds() / n, cfg.coordination, 1.0 / n);
  EXPECT_NEAR(p.meta.coordination_mean, 2.0 * p.num_bonds() / n, 1e-12);
  EXPECT_GT(eps, 0.0);
  EXPECT_LT(eps, 0.2);
  expect_bond_rule(p, eps);
  EXPECT_LT(q.rattlers, n / 50);

  // Isotropy at this size: noise ~ sqrt(0.67/M) ≈ 0.01.
  EXPECT_LT(q.fabric_deviator, 0.035);

  // Radii follow the requested law (KS at the 1 % level); bounds respected.
  EXPECT_LT(q.radius_ks, 1.63 / std::sqrt(double(n)));
  EXPECT_GE(p.radius.minCoeff(), cfg.radii.r_min());
  EXPECT_LE(p.radius.maxCoeff(), cfg.radii.r_max());

  // The file's metadata.
  EXPECT_EQ(p.meta.seed, cfg.seed);
  EXPECT_EQ(p.meta.radius_mean, cfg.radii.mean);
  EXPECT_EQ(p.meta.radius_spread, cfg.radii.spread);
  EXPECT_EQ(p.meta.config, config_text(cfg));
  EXPECT_EQ(p.meta.quality.count("coordination_mean"), 0u); // reserved name
  EXPECT_EQ(p.meta.quality.at("outside"), 0.0);
  EXPECT_EQ(p.shell.triangles.rows(), pt.shell.triangles.rows());
}

INSTANTIATE_TEST_SUITE_P(Parts, CookPart, ::testing::Values("cube", "sphere", "torus", "bracket"));

TEST(Cook, TorusHoleStaysEmpty) {
  const Part pt = part("torus");
  const CookResult res = cook(pt.shell, config_for(pt.volume, 1200));
  const Packing& p = res.packing;
  // The mesh's 32-gon rings reach into the hole to (R − r) cos(π/32) at most.
  const double hole = (0.012 - 0.005) * std::cos(3.14159265358979323846 / 32);
  const double tol = CookConfig{}.overlap_tolerance;
  for (Index i = 0; i < p.num_particles(); ++i) {
    const double rho = std::hypot(p.position(i, 0), p.position(i, 1));
    const double r = p.radius[i] * (1 - tol);
    ASSERT_GE(rho - r, hole * (1 - 1e-12)) << "sphere " << i << " in the hole";
    ASSERT_LE(std::abs(p.position(i, 2)) + r, 0.005 * (1 + 1e-12)) << "sphere " << i;
  }
}

TEST(Cook, SameSeedSameBitsWhateverTheThreads) {
  const Part pt = part("bracket");
  CookConfig a = config_for(pt.volume, 800, 21);
  a.threads = 1;
  CookConfig b = a;
  b.threads = 2;
  const CookResult ra = cook(pt.shell, a), rb = cook(pt.shell, b);
  ASSERT_EQ(ra.packing.num_particles(), rb.packing.num_particles());
  EXPECT_TRUE(ra.packing.position == rb.packing.position);
  EXPECT_TRUE(ra.packing.radius == rb.packing.radius);
  EXPECT_TRUE(ra.packing.pairs == rb.packing.pairs);
  EXPECT_EQ(ra.packing.on_boundary, rb.packing.on_boundary);
  EXPECT_EQ(ra.packing.meta.config, rb.packing.meta.config);
  EXPECT_EQ(ra.packing.meta.quality, rb.packing.meta.quality);

  // Another seed: another packing with the same statistics.
  CookConfig c = a;
  c.seed = 22;
  const CookResult rc = cook(pt.shell, c);
  const double na = double(ra.packing.num_particles()), nc = double(rc.packing.num_particles());
  EXPECT_NEAR(nc / na, 1.0, 0.03);
  EXPECT_FALSE(rc.packing.radius.size() == ra.packing.radius.size() &&
               rc.packing.radius == ra.packing.radius);
  EXPECT_NEAR(rc.quality.volume_fraction_overall, ra.quality.volume_fraction_overall, 0.02);
  EXPECT_NEAR(rc.quality.coordination_mean, ra.quality.coordination_mean, 0.01);
}

TEST(Cook, FixedGapFactorBondsByTheRule) {
  const Part pt = part("cube");
  CookConfig cfg = config_for(pt.volume, 800);
  cfg.bond_gap_factor = 0.03;
  const CookResult res = cook(pt.shell, cfg);
  EXPECT_EQ(res.quality.gap_factor, 0.03);
  expect_bond_rule(res.packing, 0.03);
  // ε and the coordination rise together.
  cfg.bond_gap_factor = 0.08;
  const CookResult wider = cook(pt.shell, cfg);
  EXPECT_GT(wider.quality.coordination_mean, res.quality.coordination_mean + 0.5);
}

// Mean coordination of the spheres at depth ≥ 4 r̄ below the faces of the box
// [0, side]³, from the bonds and the analytic depth (not the cooker's).
struct BulkCoordination {
  Index spheres = 0;
  double mean = 0;
};
BulkCoordination bulk_coordination_in_cube(const Packing& p, double side, double r_mean) {
  std::vector<Index> z(p.num_particles(), 0);
  for (Index k = 0; k < p.num_bonds(); ++k) {
    ++z[p.pairs(k, 0)];
    ++z[p.pairs(k, 1)];
  }
  BulkCoordination b;
  Index ends = 0;
  for (Index i = 0; i < p.num_particles(); ++i) {
    const Vec3 x = p.position.row(i).transpose();
    const double depth = std::min(x.minCoeff(), side - x.maxCoeff());
    if (depth < bulk_depth_factor * r_mean) continue;
    ++b.spheres;
    ends += z[i];
  }
  b.mean = b.spheres ? double(ends) / double(b.spheres) : 0.0;
  return b;
}

TEST(Cook, BulkScopeHitsTheTargetInTheBulkAtEverySize) {
  // The same cube filled with about 3000 and 12000 spheres: the wall layer holds
  // about 2/3 and 1/2 of them. ε is the smallest gap at which the bond ends on
  // bulk spheres reach round(C N_b); the last bond adds at most 2, so the bulk
  // mean is C within 1.5/N_b whatever the size (the target is exact, not
  // statistical). Scope all misses it, by an amount that changes with size.
  const Part pt = part("cube");
  double bulk_all_previous = 0;
  for (const double n : {3000.0, 12000.0}) {
    SCOPED_TRACE(n);
    CookConfig cfg = config_for(pt.volume, n);
    cfg.quality_samples = 0;
    cfg.coordination_scope = CoordinationScope::bulk;
    const CookResult res = cook(pt.shell, cfg);
    const Packing& p = res.packing;
    const BulkCoordination b = bulk_coordination_in_cube(p, 0.02, cfg.radii.mean_radius());
    ASSERT_GT(b.spheres, n / 4);
    EXPECT_NEAR(b.mean, cfg.coordination, 1.5 / double(b.spheres));
    EXPECT_EQ(res.quality.bulk_particles, b.spheres);
    EXPECT_NEAR(res.quality.coordination_mean_bulk, b.mean, 1e-12);
    // ε bonds every pair, wall spheres included; their lower coordination pulls
    // the overall mean below the target.
    expect_bond_rule(p, res.quality.gap_factor);
    EXPECT_LT(res.quality.coordination_mean, cfg.coordination - 0.2);
    EXPECT_NE(p.meta.config.find("coordination_scope: bulk\n"), std::string::npos);
    EXPECT_EQ(p.meta.quality.at("coordination_scope_bulk"), 1.0);

    CookConfig all = cfg;
    all.coordination_scope = CoordinationScope::all;
    const CookResult ra = cook(pt.shell, all);
    const BulkCoordination ba =
        bulk_coordination_in_cube(ra.packing, 0.02, cfg.radii.mean_radius());
    EXPECT_NEAR(2.0 * ra.packing.num_bonds() / ra.packing.num_particles(), cfg.coordination,
                1.0 / n);
    EXPECT_GT(ba.mean, cfg.coordination + 0.3);
    EXPECT_GT(ra.quality.gap_factor, res.quality.gap_factor);
    EXPECT_NE(ra.packing.meta.config.find("coordination_scope: all\n"), std::string::npos);
    EXPECT_EQ(ra.packing.meta.quality.at("coordination_scope_bulk"), 0.0);
    if (bulk_all_previous > 0) {
      EXPECT_LT(ba.mean, bulk_all_previous - 0.1);
    }
    bulk_all_previous = ba.mean;
  }
}

TEST(Cook, BulkScopeNeedsEnoughBulkSpheres) {
  // About 400 spheres in the cube: a bulk 4 r̄ below the wall holds a few dozen.
  const Part pt = part("cube");
  CookConfig cfg = config_for(pt.volume, 400);
  cfg.quality_samples = 0;
  cfg.coordination_scope = CoordinationScope::bulk;
  try {
    cook(pt.shell, cfg);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("coordination scope bulk: only "), std::string::npos) << m;
    EXPECT_NE(m.find("at least " + std::to_string(min_bulk_spheres)), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  // A fixed ε needs no bulk: the scope does not apply.
  cfg.bond_gap_factor = 0.02;
  const CookResult res = cook(pt.shell, cfg);
  EXPECT_EQ(res.quality.gap_factor, 0.02);
  EXPECT_EQ(res.packing.meta.config.find("coordination_scope"), std::string::npos);
  EXPECT_EQ(coordination_scope_from_string("bulk"), CoordinationScope::bulk);
  EXPECT_THROW(coordination_scope_from_string("wall"), InputError);
}

TEST(Cook, OtherRadiusLawsFollowTheirDistribution) {
  const Part pt = part("sphere");
  for (const RadiusKind kind : {RadiusKind::normal, RadiusKind::lognormal}) {
    CookConfig cfg = config_for(pt.volume, 1000);
    cfg.radii.kind = kind;
    cfg.radii.spread = 0.15;
    const CookResult res = cook(pt.shell, cfg);
    SCOPED_TRACE(to_string(kind));
    EXPECT_LT(res.quality.radius_ks, 1.63 / std::sqrt(double(res.packing.num_particles())));
    EXPECT_EQ(res.quality.outside, 0);
    EXPECT_LE(std::max(res.quality.overlap_max, res.quality.wall_overlap_max),
              cfg.overlap_tolerance);
  }
}

TEST(Cook, OnTheFlyShellOfThirtyElementFaces) {
  // The boundary of 3×3×1 hexahedra: 30 quads, 60 triangles, ~3000 spheres.
  const Shell s = make_box_shell(Vec3::Zero(), Vec3(0.003, 0.003, 0.001), {3, 3, 1});
  CookConfig cfg = config_for(9e-9, 3000);
  cfg.quality_samples = 0;
  const CookResult res = cook(s, cfg);
  EXPECT_GT(res.packing.num_particles(), 2500);
  EXPECT_EQ(res.quality.outside, 0);
  EXPECT_EQ(res.quality.wall_violations, 0);
  EXPECT_LE(res.quality.overlap_max, cfg.overlap_tolerance);
}

TEST(Cook, ThinPlateOnlyTakesTheRadiiThatFit) {
  // 2.2 mean radii thick: the largest radii (up to 1.25 r̄) cannot fit and are
  // redrawn; every sphere still sits inside. A near-monolayer cannot reach a
  // coordination of 6.2 with short bonds: an InputError, unless ε is fixed.
  const double r = 1e-3;
  const Shell s = make_box_shell(Vec3::Zero(), Vec3(0.03, 0.03, 2.2 * r));
  CookConfig cfg;
  cfg.radii.mean = r;
  cfg.radii.spread = 0.25;
  cfg.quality_samples = 0;
  EXPECT_THROW(cook(s, cfg), InputError);
  cfg.bond_gap_factor = 0.05;
  const CookResult res = cook(s, cfg);
  EXPECT_GT(res.quality.radius_redraws, 0);
  for (Index i = 0; i < res.packing.num_particles(); ++i) {
    ASSERT_LE(res.packing.radius[i], 1.1 * r * (1 + cfg.overlap_tolerance));
    ASSERT_GT(res.packing.position(i, 2), 0.0);
    ASSERT_LT(res.packing.position(i, 2), 2.2 * r);
  }
}

TEST(Cook, InsideOutShellIsTurnedOutwardWithAWarning) {
  Part pt = part("sphere");
  pt.shell.triangles.col(1).swap(pt.shell.triangles.col(2));
  CookConfig cfg = config_for(pt.volume, 300);
  cfg.quality_samples = 0;
  const CookResult res = cook(pt.shell, cfg);
  ASSERT_EQ(res.warnings.size(), 1u);
  EXPECT_NE(res.warnings[0].find("inside-out"), std::string::npos);
  EXPECT_EQ(res.quality.outside, 0);
  // The stored shell is the outward one.
  const Shell& s = res.packing.shell;
  const Vec3 a = s.vertices.row(s.triangles(0, 0)), b = s.vertices.row(s.triangles(0, 1)),
             c = s.vertices.row(s.triangles(0, 2));
  EXPECT_GT((b - a).cross(c - a).dot(a + b + c), 0.0);
}

void expect_input_error(const Shell& s, const CookConfig& c, const std::string& needle) {
  try {
    cook(s, c);
    ADD_FAILURE() << "no InputError (expected one mentioning '" << needle << "')";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line";
  }
}

TEST(Cook, BadInputIsOneClearInputError) {
  const Part pt = part("cube");
  const CookConfig good = config_for(pt.volume, 500);
  {
    CookConfig c = good;
    c.radii.spread = -0.1;
    expect_input_error(pt.shell, c, "spread");
  }
  {
    CookConfig c = good;
    c.radii.mean = 0.05; // larger than the 20 mm cube
    expect_input_error(pt.shell, c, "too small");
  }
  {
    CookConfig c = good;
    c.volume_fraction = 0.9;
    expect_input_error(pt.shell, c, "volume fraction");
  }
  {
    CookConfig c = good;
    c.radii.mean = 1e-6; // ~10^12 spheres
    expect_input_error(pt.shell, c, "spheres");
  }
  {
    Shell flat;
    flat.vertices.resize(4, 3);
    flat.vertices << 0, 0, 0, 1e-2, 0, 0, 0, 1e-2, 0, 1e-2, 1e-2, 0;
    flat.triangles.resize(4, 3);
    flat.triangles << 0, 1, 2, 0, 3, 1, 1, 3, 2, 0, 2, 3;
    expect_input_error(flat, good, "zero volume");
  }
  {
    Shell open = pt.shell;
    open.triangles.conservativeResize(open.triangles.rows() - 1, 3);
    expect_input_error(open, good, "edge");
  }
  {
    CookConfig c = good;
    c.bond_gap_factor = -0.5;
    expect_input_error(pt.shell, c, "gap factor");
  }
}

TEST(Cook, NonConvergenceIsARuntimeError) {
  const Part pt = part("cube");
  CookConfig c = config_for(pt.volume, 300);
  c.max_sweeps = 1;
  EXPECT_THROW(cook(pt.shell, c), RuntimeError);
}

// Packing against fixed spheres (CookConfig::around), as an extend event packs a new part
// against the region it extends: box B = [L, 2L] × [0, W]² next to the packed box A = [0, L]
// × [0, W]², its face x = L open to A's spheres. Packed against a wall there, B's spheres
// keep a radius off the face and the two wall layers hardly meet: 17 pairs within the bond
// gap ε cross x = L, against 157 beams across the plane x = L/2 inside A (measured). Open,
// B's spheres nest into A's wall layer (the nearest centre 0.04 of its radius past the face)
// and 100 pairs cross within ε, with no overlap with A beyond the tolerance.
TEST(CookAround, PackedAgainstFixedSpheresTheJunctionInterlocks) {
  const double r = 0.5e-3, L = 10e-3, eps = 0.0413;
  CookConfig c;
  c.radii.mean = r;
  c.radii.spread = 0.25;
  c.bond_gap_factor = eps;
  c.threads = 1;
  c.quality_samples = 0;
  const Packing a = cook(make_box_shell(Vec3::Zero(), Vec3::Constant(L), {4, 4, 4}), c).packing;
  Index inside = 0;
  for (Index b = 0; b < a.num_bonds(); ++b)
    inside +=
        (a.position(a.pairs(b, 0), 0) - 0.5 * L) * (a.position(a.pairs(b, 1), 0) - 0.5 * L) < 0;

  const Shell sb = make_box_shell(Vec3(L, 0, 0), Vec3(2 * L, L, L), {4, 4, 4});
  struct Outcome {
    Index crossing = 0;         // A–B pairs within ε
    double nearest = 1e9;       // smallest (x − L) / r_i of B's centres
    double worst_overlap = 0.0; // with A, relative to the smaller radius
  };
  auto pack_b = [&](bool open) {
    CookConfig cb = c;
    cb.seed = 2;
    if (open) {
      cb.around.fixed_position = a.position;
      cb.around.fixed_radius = a.radius;
      cb.around.open_triangle.assign(static_cast<std::size_t>(sb.triangles.rows()), 0);
      for (Index t = 0; t < sb.triangles.rows(); ++t) {
        bool on = true;
        for (int k = 0; k < 3; ++k)
          on = on && std::abs(sb.vertices(sb.triangles(t, k), 0) - L) < 1e-12;
        cb.around.open_triangle[static_cast<std::size_t>(t)] = on ? 1 : 0;
      }
    }
    const Packing b = cook(sb, cb).packing;
    Outcome o;
    for (Index j = 0; j < b.num_particles(); ++j) {
      EXPECT_GT(b.position(j, 0), L);
      o.nearest = std::min(o.nearest, (b.position(j, 0) - L) / b.radius[j]);
      for (Index i = 0; i < a.num_particles(); ++i) {
        const double sum = a.radius[i] + b.radius[j];
        const double d = (a.position.row(i) - b.position.row(j)).norm();
        if (d / sum - 1.0 <= eps) ++o.crossing;
        o.worst_overlap = std::max(o.worst_overlap, (sum - d) / std::min(a.radius[i], b.radius[j]));
      }
    }
    return o;
  };
  const Outcome walled = pack_b(false), open = pack_b(true);
  std::printf("beams across a plane inside A %lld; across the junction within eps: walled %lld, "
              "open %lld; nearest centre past the face / r: walled %.3f, open %.3f; worst "
              "overlap with A %.4f\n",
              static_cast<long long>(inside), static_cast<long long>(walled.crossing),
              static_cast<long long>(open.crossing), walled.nearest, open.nearest,
              open.worst_overlap);
  EXPECT_GT(walled.nearest, 0.95);
  EXPECT_LT(open.nearest, 0.3);
  EXPECT_GT(open.crossing, 3 * walled.crossing);
  EXPECT_GT(open.crossing, inside / 2);
  EXPECT_LE(open.worst_overlap, c.overlap_tolerance * (1 + 1e-9));
}

TEST(CookAround, MismatchedSurroundingsAreInputErrors) {
  const Shell s = make_box_shell(Vec3::Zero(), Vec3::Constant(5e-3));
  CookConfig c;
  c.radii.mean = 0.5e-3;
  c.around.open_triangle.assign(3, 0);
  EXPECT_THROW(cook(s, c), InputError);
  c.around.open_triangle.clear();
  c.around.fixed_position = MatX3d::Zero(2, 3);
  c.around.fixed_radius = Eigen::VectorXd::Constant(1, 1e-4);
  EXPECT_THROW(cook(s, c), InputError);
}

} // namespace
} // namespace fdem
