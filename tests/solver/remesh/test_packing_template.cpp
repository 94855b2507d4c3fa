// Parts cut from one packing of the mesh (remesh.packing template): every DE is filed under
// the element holding its centre, two parts cut side by side hold exactly the DEs and
// bonds of the part cut as one (their junction is the packing's own bonds), a part carries
// the mass of its elements, and its on_boundary DEs are those within (1 + ε) r of its
// faces and those whose template bonds the cut took.
#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/generators.hpp"
#include "shared/util/error.hpp"
#include "solver/remesh/field_transfer.hpp"
#include "solver/remesh/packing_template.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <numbers>
#include <set>

using namespace fdem;

namespace {

struct Box {
  VolumeMesh mesh;
  FaceAdjacency adjacency;
  PackingTemplate t;
};

// A box of H8 cells packed whole with spheres of 0.5 mm ± 25 %; by default 12 x 6 x 6 mm
// in 3 mm cells.
Box box(double length = 0.012, Index cells_x = 4, std::uint64_t seed = 7) {
  Box b;
  b.mesh = make_box(Vec3(0, 0, 0), Vec3(length, 0.006, 0.006), {cells_x, 2, 2}, ElementType::H8);
  b.adjacency = build_face_adjacency(b.mesh);
  CookConfig cook;
  cook.radii.mean = 0.5e-3;
  cook.radii.spread = 0.25;
  cook.seed = seed;
  b.t = make_packing_template(b.mesh, b.adjacency, cook);
  return b;
}

std::vector<Index> elements_below_x(const VolumeMesh& mesh, double x, bool below) {
  std::vector<Index> out;
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    double cx = 0.0;
    for (int a = 0; a < 8; ++a) cx += mesh.nodes(mesh.elements(e, a), 0) / 8.0;
    if ((cx < x) == below) out.push_back(e);
  }
  return out;
}

std::set<std::pair<Index, Index>> template_bonds(const PackedRegion& r,
                                                 const std::vector<Index>& ids) {
  std::set<std::pair<Index, Index>> out;
  for (Index b = 0; b < r.packing.num_bonds(); ++b)
    out.insert({ids[static_cast<std::size_t>(r.packing.pairs(b, 0))],
                ids[static_cast<std::size_t>(r.packing.pairs(b, 1))]});
  return out;
}

} // namespace

TEST(PackingTemplate, EveryDeIsFiledUnderTheElementHoldingItsCentre) {
  const Box b = box();
  ASSERT_GT(b.t.size(), 300);
  EXPECT_EQ(b.t.element_offset.back(), b.t.size());
  std::vector<int> seen(static_cast<std::size_t>(b.t.size()), 0);
  for (Index e = 0; e < b.mesh.num_elements(); ++e)
    for (Index k = b.t.element_offset[static_cast<std::size_t>(e)];
         k < b.t.element_offset[static_cast<std::size_t>(e + 1)]; ++k) {
      const Index p = b.t.element_members[static_cast<std::size_t>(k)];
      ++seen[static_cast<std::size_t>(p)];
      EXPECT_EQ(b.t.element[static_cast<std::size_t>(p)], e);
      EXPECT_TRUE(local_coordinates(b.mesh, e, b.t.packing.position.row(p).transpose()).inside)
          << "DE " << p << " filed under element " << e;
    }
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
  // Each bond is listed under both its ends.
  EXPECT_EQ(b.t.bond_offset.back(), 2 * b.t.packing.num_bonds());
}

TEST(PackingTemplate, PartsCutSideBySideAreThePartCutAsOne) {
  const Box b = box();
  const std::vector<Index> left = elements_below_x(b.mesh, 0.006, true);
  const std::vector<Index> right = elements_below_x(b.mesh, 0.006, false);
  std::vector<Index> both(left);
  both.insert(both.end(), right.begin(), right.end());
  std::vector<Index> ids_l, ids_r, ids_b;
  const PackedRegion l = cut_from_template(b.t, b.mesh, b.adjacency, left, 8000, "left", ids_l);
  const PackedRegion r = cut_from_template(b.t, b.mesh, b.adjacency, right, 8000, "right", ids_r);
  const PackedRegion a = cut_from_template(b.t, b.mesh, b.adjacency, both, 8000, "both", ids_b);
  std::vector<Index> joined(ids_l);
  joined.insert(joined.end(), ids_r.begin(), ids_r.end());
  std::sort(joined.begin(), joined.end());
  EXPECT_EQ(joined, ids_b);
  EXPECT_EQ(static_cast<Index>(ids_b.size()), b.t.size());

  // Bonds: left's + right's + the template's across the cut = the whole part's.
  const std::set<Index> in_left(ids_l.begin(), ids_l.end());
  std::set<std::pair<Index, Index>> joint = template_bonds(l, ids_l);
  const std::set<std::pair<Index, Index>> rb = template_bonds(r, ids_r);
  joint.insert(rb.begin(), rb.end());
  Index across = 0;
  for (Index k = 0; k < b.t.packing.num_bonds(); ++k) {
    const Index i = b.t.packing.pairs(k, 0), j = b.t.packing.pairs(k, 1);
    if (in_left.count(i) != in_left.count(j)) {
      joint.insert({i, j});
      ++across;
    }
  }
  EXPECT_GT(across, 20);
  EXPECT_EQ(joint, template_bonds(a, ids_b));
  EXPECT_EQ(a.packing.num_bonds(), b.t.packing.num_bonds());

  // Each part carries the mass of its elements.
  for (const PackedRegion* p : {&l, &r, &a}) {
    const double m =
        p->density * 4.0 / 3.0 * std::numbers::pi * p->packing.radius.array().cube().sum();
    EXPECT_NEAR(m, 8000 * p->volume, 1e-12 * 8000 * p->volume);
  }
}

TEST(PackingTemplate, OnBoundaryMarksTheDesAtThePartsFacesAndAcrossTheCut) {
  const Box b = box();
  const std::vector<Index> left = elements_below_x(b.mesh, 0.006, true);
  std::vector<Index> ids;
  const PackedRegion l = cut_from_template(b.t, b.mesh, b.adjacency, left, 8000, "left", ids);
  const std::set<Index> in_part(ids.begin(), ids.end());
  std::vector<std::uint8_t> bonded_across(static_cast<std::size_t>(b.t.size()), 0);
  for (Index k = 0; k < b.t.packing.num_bonds(); ++k) {
    const Index i = b.t.packing.pairs(k, 0), j = b.t.packing.pairs(k, 1);
    if (in_part.count(i) != in_part.count(j) &&
        elements_touch(b.mesh, b.t.element[static_cast<std::size_t>(i)],
                       b.t.element[static_cast<std::size_t>(j)]))
      bonded_across[static_cast<std::size_t>(i)] = bonded_across[static_cast<std::size_t>(j)] = 1;
  }
  // The part is the box [0, 6] x [0, 6] x [0, 6] mm: its faces are the planes x = 0, 6 mm, ...
  Index flagged = 0, cut_side = 0, by_bond = 0;
  for (Index k = 0; k < l.packing.num_particles(); ++k) {
    const Vec3 x = l.packing.position.row(k).transpose();
    const double depth =
        std::min({x.x(), 0.006 - x.x(), x.y(), 0.006 - x.y(), x.z(), 0.006 - x.z()});
    const bool near = depth <= (1.0 + b.t.gap_factor) * l.packing.radius[k];
    const bool across = bonded_across[static_cast<std::size_t>(ids[static_cast<std::size_t>(k)])];
    EXPECT_EQ(l.packing.on_boundary[static_cast<std::size_t>(k)] != 0, near || across)
        << "DE " << k;
    flagged += near || across;
    by_bond += across && !near;
    // A cut, not a wall: centres come closer to the cut face than one radius.
    if (0.006 - x.x() < 0.5 * l.packing.radius[k]) ++cut_side;
  }
  EXPECT_GT(flagged, 50);
  EXPECT_GT(by_bond, 0); // deeper than (1 + ε) r under the cut, bonded across it
  EXPECT_GT(cut_side, 3);

  // Bonds into elements that do not stay FE (here: none does) flag nothing.
  std::vector<Index> ids2;
  const PackedRegion l2 = cut_from_template(b.t, b.mesh, b.adjacency, left, 8000, "left", ids2,
                                            [](Index) { return false; });
  ASSERT_EQ(ids2, ids);
  Index flagged2 = 0;
  for (Index k = 0; k < l2.packing.num_particles(); ++k) {
    const Vec3 x = l2.packing.position.row(k).transpose();
    const double depth =
        std::min({x.x(), 0.006 - x.x(), x.y(), 0.006 - x.y(), x.z(), 0.006 - x.z()});
    const bool near = depth <= (1.0 + b.t.gap_factor) * l2.packing.radius[k];
    EXPECT_EQ(l2.packing.on_boundary[static_cast<std::size_t>(k)] != 0, near) << "DE " << k;
    flagged2 += near;
  }
  EXPECT_EQ(flagged2, flagged - by_bond);
}

// Elements thinner than a bond: a DE of the part bonded across the element beside it (one
// that is DE already) into an FE element beyond is not flagged for that bond. Its element
// and the FE one do not touch, and the coupling would have to glue it through the DEs in
// between (and across any crack they hold).
TEST(PackingTemplate, BondsIntoFeElementsThatDoNotTouchTheDesOwnFlagNothing) {
  const Box b = box(0.009, 36, 8); // 0.25 mm cells
  // Part: x < 3 mm; the 0.25 mm layer beyond it is DE already, the rest stays FE.
  const std::vector<Index> part = elements_below_x(b.mesh, 0.003, true);
  auto stays_fe = [&](Index e) { return element_centroid(b.mesh, e).x() > 0.00325; };
  std::vector<Index> ids;
  const PackedRegion l =
      cut_from_template(b.t, b.mesh, b.adjacency, part, 8000, "part", ids, stays_fe);
  const std::set<Index> in_part(part.begin(), part.end());
  Index far_only = 0, flagged = 0;
  for (Index k = 0; k < l.packing.num_particles(); ++k) {
    const Index p = ids[static_cast<std::size_t>(k)];
    const Index e = b.t.element[static_cast<std::size_t>(p)];
    bool touching = false, far = false;
    for (Index q = b.t.bond_offset[static_cast<std::size_t>(p)];
         q < b.t.bond_offset[static_cast<std::size_t>(p + 1)]; ++q) {
      const Index oe = b.t.element[static_cast<std::size_t>(
          b.t.other_end(b.t.bond_list[static_cast<std::size_t>(q)], p))];
      if (in_part.count(oe) || !stays_fe(oe)) continue;
      (elements_touch(b.mesh, e, oe) ? touching : far) = true;
    }
    const Vec3 x = l.packing.position.row(k).transpose();
    const double depth =
        std::min({x.x(), 0.003 - x.x(), x.y(), 0.006 - x.y(), x.z(), 0.006 - x.z()});
    const bool near = depth <= (1.0 + b.t.gap_factor) * l.packing.radius[k];
    if (far && !touching && !near) {
      ++far_only;
      EXPECT_EQ(l.packing.on_boundary[static_cast<std::size_t>(k)], 0) << "DE " << k;
    }
    flagged += l.packing.on_boundary[static_cast<std::size_t>(k)];
  }
  std::printf("%ld DEs flagged; %ld deeper than (1 + eps) r bonded only into FE elements that "
              "do not touch their own\n",
              long(flagged), long(far_only));
  EXPECT_GT(far_only, 0);
}

TEST(PackingTemplate, BadPartsAreInputErrors) {
  const Box b = box();
  std::vector<Index> ids;
  EXPECT_THROW(cut_from_template(b.t, b.mesh, b.adjacency, std::vector<Index>{}, 8000, "p", ids),
               InputError);
  EXPECT_THROW(cut_from_template(b.t, b.mesh, b.adjacency, std::vector<Index>{99}, 8000, "p", ids),
               InputError);
  EXPECT_THROW(cut_from_template(b.t, b.mesh, b.adjacency, std::vector<Index>{0}, 0.0, "p", ids),
               InputError);
}

// ---- The template made on demand (make_tiled_template, pack_tile) ----

namespace {

// A bar of 3 mm H8 cells, 36 x 12 x 12 mm, in tiles of 12 mm (three cubes along x), with
// spheres of 0.5 mm ± 25 %.
struct TiledBar {
  VolumeMesh mesh;
  FaceAdjacency adjacency;
  CookConfig cook;
};

TiledBar tiled_bar(std::uint64_t seed = 3) {
  TiledBar b;
  b.mesh = make_box(Vec3(0, 0, 0), Vec3(0.036, 0.012, 0.012), {12, 4, 4}, ElementType::H8);
  b.adjacency = build_face_adjacency(b.mesh);
  b.cook.radii.mean = 0.5e-3;
  b.cook.radii.spread = 0.25;
  b.cook.seed = seed;
  return b;
}

// Coordination, by the distance of the centre to the nearest seam (x = 12 and 24 mm), of
// the spheres at least 3 radii below the bar's faces.
struct SeamStats {
  double z_seam = 0, z_bulk = 0; // within 1 r of a seam; at least 4 r from both
  Index n_seam = 0, n_bulk = 0;
  double worst_overlap = 0;                 // over every pair, / the smaller radius
  Index across_seam = 0, across_inside = 0; // bonds across x = 12 mm and x = 6, 18, 30 mm / 3
};

SeamStats seam_stats(const PackingTemplate& t) {
  const Index n = t.size();
  const double r = 0.5e-3;
  std::vector<Index> degree(static_cast<std::size_t>(n), 0);
  for (Index b = 0; b < t.packing.pairs.rows(); ++b)
    for (int s = 0; s < 2; ++s) ++degree[static_cast<std::size_t>(t.packing.pairs(b, s))];
  SeamStats s;
  for (Index p = 0; p < n; ++p) {
    const Vec3 x = t.packing.position.row(p).transpose();
    const double wall =
        std::min({x.x(), 0.036 - x.x(), x.y(), 0.012 - x.y(), x.z(), 0.012 - x.z()});
    if (wall < 3 * r) continue;
    const double seam = std::min(std::abs(x.x() - 0.012), std::abs(x.x() - 0.024));
    if (seam < r) {
      s.z_seam += static_cast<double>(degree[static_cast<std::size_t>(p)]);
      ++s.n_seam;
    } else if (seam >= 4 * r && wall >= 4 * r) {
      s.z_bulk += static_cast<double>(degree[static_cast<std::size_t>(p)]);
      ++s.n_bulk;
    }
    for (Index q = p + 1; q < n; ++q) {
      const double d = (t.packing.position.row(q) - t.packing.position.row(p)).norm();
      const double ri = t.packing.radius[p], rj = t.packing.radius[q];
      s.worst_overlap = std::max(s.worst_overlap, (ri + rj - d) / std::min(ri, rj));
    }
  }
  s.z_seam /= static_cast<double>(s.n_seam);
  s.z_bulk /= static_cast<double>(s.n_bulk);
  const auto crossing = [&](double plane) {
    Index k = 0;
    for (Index b = 0; b < t.packing.pairs.rows(); ++b) {
      const double a = t.packing.position(t.packing.pairs(b, 0), 0);
      const double c = t.packing.position(t.packing.pairs(b, 1), 0);
      k += (a - plane) * (c - plane) < 0.0;
    }
    return k;
  };
  s.across_seam = crossing(0.012) + crossing(0.024);
  s.across_inside = crossing(0.006) + crossing(0.018) + crossing(0.030);
  return s;
}

} // namespace

// Every element lies in one tile, each tile is face-connected with a closed 2-manifold
// boundary, and the tiles of a box are its cubes; a body of few spheres is one tile.
TEST(TiledTemplate, TilesPartitionTheMeshIntoPackableCubes) {
  const TiledBar b = tiled_bar();
  const TileLayout l = make_tile_layout(b.mesh, b.adjacency, 0.012);
  ASSERT_EQ(l.num_tiles(), 3);
  std::vector<int> seen(static_cast<std::size_t>(b.mesh.num_elements()), 0);
  for (Index u = 0; u < l.num_tiles(); ++u) {
    EXPECT_EQ(l.elements(u).size(), 64u); // 4 x 4 x 4 cells
    EXPECT_TRUE(extract_boundary_shell(b.mesh, b.adjacency, l.elements(u)).manifold());
    for (const Index e : l.elements(u)) {
      ++seen[static_cast<std::size_t>(e)];
      EXPECT_EQ(l.tile_of[static_cast<std::size_t>(e)], u);
    }
  }
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int k) { return k == 1; }));
  EXPECT_EQ(automatic_tile_size(b.mesh, b.cook), whole_mesh_tile); // ~9,000 spheres
  EXPECT_THROW(make_tile_layout(b.mesh, b.adjacency, -1.0), InputError);
}

// Packed tile by tile (the middle one first, as events would ask), the template is one
// packing across its seams: no pair overlaps by more than the cooker's 1 % of r anywhere,
// the spheres at a seam are as coordinated as the bulk (within 0.3), and as many bonds
// cross a seam as cross a plane inside a tile.
TEST(TiledTemplate, TilesPackedAgainstTheirNeighboursMeetAsInsideOnePacking) {
  const TiledBar b = tiled_bar();
  PackingTemplate t = make_tiled_template(b.mesh, b.adjacency, b.cook, 0.012, std::nullopt);
  ASSERT_EQ(t.tiles.num_tiles(), 3);
  for (const Index u : {1, 0, 2}) pack_tile(t, b.mesh, b.adjacency, u);
  const SeamStats s = seam_stats(t);
  std::printf("seam: Z %.3f (%lld spheres), bulk %.3f (%lld); bonds across the seams %lld, "
              "across planes inside %lld per 3 over 2; worst overlap %.4f r; ε %.4f\n",
              s.z_seam, static_cast<long long>(s.n_seam), s.z_bulk,
              static_cast<long long>(s.n_bulk), static_cast<long long>(s.across_seam),
              static_cast<long long>(s.across_inside), s.worst_overlap, t.gap_factor);
  EXPECT_LE(s.worst_overlap, 0.01 + 1e-9);
  EXPECT_GT(s.n_seam, 100);
  EXPECT_GT(s.n_bulk, 100);
  EXPECT_LT(std::abs(s.z_seam - s.z_bulk), 0.3);
  EXPECT_GT(static_cast<double>(s.across_seam) / 2.0,
            0.9 * static_cast<double>(s.across_inside) / 3.0);
  // Every sphere is filed under the element holding its centre, in a packed tile.
  for (Index p = 0; p < t.size(); ++p)
    EXPECT_TRUE(t.tile_packed[static_cast<std::size_t>(
        t.tiles.tile_of[static_cast<std::size_t>(t.element[static_cast<std::size_t>(p)])])]);
}

// The tiles packed again in the order saved are bitwise the spheres and bonds they were
// (what a checkpoint keeps of the template), and the gap factor does not depend on which
// tile an event needed first: the probe tile sets it.
TEST(TiledTemplate, TilesPackedAgainInTheirOrderAreBitwiseTheSame) {
  const TiledBar b = tiled_bar();
  PackingTemplate first = make_tiled_template(b.mesh, b.adjacency, b.cook, 0.012, std::nullopt);
  const std::vector<Index> left = elements_below_x(b.mesh, 0.003, true);
  const std::vector<Index> right = elements_below_x(b.mesh, 0.033, false);
  pack_tiles_for(first, b.mesh, b.adjacency, left);
  pack_tiles_for(first, b.mesh, b.adjacency, right);
  pack_tiles_for(first, b.mesh, b.adjacency, elements_below_x(b.mesh, 0.02, true));
  ASSERT_EQ(first.tile_order.size(), 3u);
  EXPECT_EQ(first.tile_order.front(), first.probe_tile);
  PackingTemplate again = make_tiled_template(b.mesh, b.adjacency, b.cook, 0.012, std::nullopt);
  for (const Index u : first.tile_order) pack_tile(again, b.mesh, b.adjacency, u);
  EXPECT_EQ(again.packing.position, first.packing.position);
  EXPECT_EQ(again.packing.radius, first.packing.radius);
  EXPECT_EQ(again.packing.pairs, first.packing.pairs);
  EXPECT_EQ(again.element, first.element);
  EXPECT_EQ(again.gap_factor, first.gap_factor);

  PackingTemplate other = make_tiled_template(b.mesh, b.adjacency, b.cook, 0.012, std::nullopt);
  pack_tiles_for(other, b.mesh, b.adjacency, right);
  EXPECT_EQ(other.gap_factor, first.gap_factor);
}

// A body packed as one tile is bitwise the template of the whole mesh.
TEST(TiledTemplate, OneTileIsTheWholeMeshPacking) {
  const TiledBar b = tiled_bar();
  PackingTemplate one =
      make_tiled_template(b.mesh, b.adjacency, b.cook, whole_mesh_tile, std::nullopt);
  ASSERT_EQ(one.tiles.num_tiles(), 1);
  pack_tiles_for(one, b.mesh, b.adjacency, std::vector<Index>{5});
  const PackingTemplate whole = make_packing_template(b.mesh, b.adjacency, b.cook);
  EXPECT_EQ(one.packing.position, whole.packing.position);
  EXPECT_EQ(one.packing.pairs, whole.packing.pairs);
  EXPECT_EQ(one.element, whole.element);
  EXPECT_EQ(one.gap_factor, whole.gap_factor);
}
