// bench_template_seams: what the on-demand packing template costs and what its seams look
// like against the bulk (docs/remeshing.md, "A template made on demand").
//
//   bench_template_seams CASE.yaml [--set key=value ...] [--tile SIZE] [--whole]
//                        [--order ascending|shuffled] [--ring]
//
// Packs the case's mesh as the solver's template: tile by tile, every tile in the order
// given (ascending, or shuffled with the case's seed, as events arriving elsewhere would),
// or with --whole as one packing. Then, over the spheres at least 3 mean radii below the
// mesh's boundary, by the distance of their centre to the nearest seam (a face between two
// tiles), it reports the count, the mean coordination, the largest relative overlap and the
// mean nearest-neighbour distance / (r_i + r_j); and the bonds that cross a face per unit
// face area, for seam faces and for the faces between elements of one tile. A seam like
// the bulk shows the same numbers in every band. It also gives the mean coordination the
// same spheres would have at other gap factors, and the gap factor each tile would set as
// the probe (estimated_gap over its spheres; with --ring, over those of the elements
// around it too, as its margin would hold). Wall-clock numbers depend on the load.

#include "cooker/cell_list.hpp"
#include "cooker/cook.hpp"
#include "cooker/shell_geometry.hpp"
#include "shared/config/parameters.hpp"
#include "shared/mesh/boundary_shell.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/main_guard.hpp"
#include "solver/fem/face_projection.hpp"
#include "solver/remesh/packing_template.hpp"
#include "solver/run/case_file.hpp"
#include "solver/run/model_factory.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

namespace {

using namespace fdem;

struct Band {
  Index count = 0;
  double z = 0, nearest = 0, overlap = 0;
  Index earlier = 0;                // spheres of the tile packed first of the two at the seam
  double z_earlier = 0, across = 0; // coordination of those; bonds into another tile
};

double face_distance(const VolumeMesh& mesh, Index e, int f, const Point3& x) {
  const std::array<Index, 4> nodes = element_face(mesh, e, f);
  std::array<Point3, 4> c;
  const int npf = nodes_per_face(mesh.type);
  for (int a = 0; a < npf; ++a)
    c[static_cast<std::size_t>(a)] = mesh.nodes.row(nodes[static_cast<std::size_t>(a)]).transpose();
  return (npf == 4 ? project_onto_q4(c, x) : project_onto_t3({c[0], c[1], c[2]}, x)).distance;
}

double face_area(const VolumeMesh& mesh, Index e, int f) {
  const std::array<Index, 4> n = element_face(mesh, e, f);
  const auto p = [&](int a) -> Vec3 {
    return mesh.nodes.row(n[static_cast<std::size_t>(a)]).transpose();
  };
  if (nodes_per_face(mesh.type) == 3) return 0.5 * (p(1) - p(0)).cross(p(2) - p(0)).norm();
  return 0.5 * (p(2) - p(0)).cross(p(3) - p(1)).norm();
}

int run(int argc, char** argv) {
  if (argc < 2)
    throw_input("usage: bench_template_seams CASE.yaml [--set k=v] [--tile SIZE] "
                "[--whole] [--order ascending|shuffled] [--ring]");
  const std::filesystem::path case_file = argv[1];
  std::vector<std::string> overrides;
  double tile = 0.0;
  bool whole = false, shuffled = false, ring = false;
  for (int k = 2; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--set" && k + 1 < argc)
      overrides.push_back(argv[++k]);
    else if (a == "--tile" && k + 1 < argc)
      tile = std::stod(argv[++k]);
    else if (a == "--ring")
      ring = true;
    else if (a == "--whole")
      whole = true;
    else if (a == "--order" && k + 1 < argc)
      shuffled = std::string(argv[++k]) == "shuffled";
    else
      throw_input("bench_template_seams: unknown argument '", a, "'");
  }
  const CaseFile c = parse_case_file<CaseFile>(case_file, overrides);
  const std::filesystem::path dir = case_file.parent_path();
  const VolumeMesh mesh = build_mesh(c.mesh, dir);
  const FaceAdjacency adj = build_face_adjacency(mesh);
  const std::optional<DeCalibration> cal = look_up_calibration(c, dir);

  CookConfig cook;
  cook.radii.kind = radius_kind_from_string(c.de.radius_distribution);
  cook.radii.mean = c.de.radius_mean;
  cook.radii.spread = c.de.radius_spread;
  cook.seed = static_cast<std::uint64_t>(c.de.seed);
  if (cal) cook.coordination = cal->coordination_target;
  const double rbar = c.de.radius_mean;

  const auto t0 = std::chrono::steady_clock::now();
  PackingTemplate t;
  if (whole) {
    t = make_packing_template(mesh, adj, cook);
  } else {
    t = make_tiled_template(mesh, adj, cook, tile > 0 ? tile : automatic_tile_size(mesh, cook),
                            std::nullopt);
    std::vector<Index> order(static_cast<std::size_t>(t.tiles.num_tiles()));
    std::iota(order.begin(), order.end(), Index(0));
    if (shuffled) std::shuffle(order.begin(), order.end(), std::mt19937_64(cook.seed));
    if (t.probe_tile >= 0) { // as the solver: the probe first
      order.erase(std::find(order.begin(), order.end(), t.probe_tile));
      order.insert(order.begin(), t.probe_tile);
    }
    for (const Index u : order) pack_tile(t, mesh, adj, u);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);

  // The tile of each element (one tile for the whole template).
  std::vector<Index> tile_of(static_cast<std::size_t>(mesh.num_elements()), 0);
  if (!whole) tile_of = t.tiles.tile_of;
  const auto seam = [&](Index e, int f) {
    const Index nb = adj.across(e, f);
    return nb >= 0 && tile_of[static_cast<std::size_t>(nb)] != tile_of[static_cast<std::size_t>(e)];
  };
  // Elements around each element (sharing a node), for the nearest faces.
  const TileLayout nodes_of = make_tile_layout(mesh, adj, 1e30); // only its node lists
  const Index n = t.size();
  std::vector<Index> degree(static_cast<std::size_t>(n), 0);
  for (Index b = 0; b < t.packing.pairs.rows(); ++b)
    for (int s = 0; s < 2; ++s) ++degree[static_cast<std::size_t>(t.packing.pairs(b, s))];
  std::vector<double> nearest(static_cast<std::size_t>(n), 1e30),
      overlap(static_cast<std::size_t>(n), 0.0);
  for (Index p = 0; p < n; ++p)
    for (Index q = t.bond_offset[static_cast<std::size_t>(p)];
         q < t.bond_offset[static_cast<std::size_t>(p + 1)]; ++q) {
      const Index o = t.other_end(t.bond_list[static_cast<std::size_t>(q)], p);
      const double d = (t.packing.position.row(p) - t.packing.position.row(o)).norm() /
                       (t.packing.radius[p] + t.packing.radius[o]);
      nearest[static_cast<std::size_t>(p)] = std::min(nearest[static_cast<std::size_t>(p)], d);
      overlap[static_cast<std::size_t>(p)] =
          std::max(overlap[static_cast<std::size_t>(p)],
                   ((t.packing.radius[p] + t.packing.radius[o]) -
                    (t.packing.position.row(p) - t.packing.position.row(o)).norm()) /
                       std::min(t.packing.radius[p], t.packing.radius[o]));
    }
  std::vector<Band> band(5);
  std::vector<std::uint8_t> deep_of(static_cast<std::size_t>(n), 0);
  for (Index p = 0; p < n; ++p) {
    const Point3 x = t.packing.position.row(p).transpose();
    const Index e = t.element[static_cast<std::size_t>(p)];
    double to_boundary = 1e30, to_seam = 1e30;
    for (Index a = 0; a < mesh.elements.cols(); ++a) {
      const Index node = mesh.elements(e, a);
      for (Index k = nodes_of.node_offset[static_cast<std::size_t>(node)];
           k < nodes_of.node_offset[static_cast<std::size_t>(node + 1)]; ++k) {
        const Index m = nodes_of.node_elements[static_cast<std::size_t>(k)];
        for (int f = 0; f < adj.faces_per_element; ++f) {
          if (adj.across(m, f) < 0)
            to_boundary = std::min(to_boundary, face_distance(mesh, m, f, x));
          else if (seam(m, f))
            to_seam = std::min(to_seam, face_distance(mesh, m, f, x));
        }
      }
    }
    deep_of[static_cast<std::size_t>(p)] = to_boundary >= 4.0 * rbar;
    if (to_boundary < 3.0 * rbar) continue;
    Index across = 0, later_partner = 0;
    for (Index q = t.bond_offset[static_cast<std::size_t>(p)];
         q < t.bond_offset[static_cast<std::size_t>(p + 1)]; ++q) {
      const Index o = t.other_end(t.bond_list[static_cast<std::size_t>(q)], p);
      if (tile_of[static_cast<std::size_t>(t.element[static_cast<std::size_t>(o)])] !=
          tile_of[static_cast<std::size_t>(e)]) {
        ++across;
        if (o > p) ++later_partner;
      }
    }
    Band& b = band[static_cast<std::size_t>(std::min(4.0, std::floor(to_seam / rbar)))];
    ++b.count;
    b.z += static_cast<double>(degree[static_cast<std::size_t>(p)]);
    b.nearest +=
        nearest[static_cast<std::size_t>(p)] < 1e29 ? nearest[static_cast<std::size_t>(p)] : 0.0;
    b.overlap = std::max(b.overlap, overlap[static_cast<std::size_t>(p)]);
    b.across += static_cast<double>(across);
    if (later_partner > 0) {
      ++b.earlier;
      b.z_earlier += static_cast<double>(degree[static_cast<std::size_t>(p)]);
    }
  }
  // Bonds across faces per unit area: seam faces and faces inside a tile.
  double seam_area = 0, inner_area = 0;
  for (Index e = 0; e < mesh.num_elements(); ++e)
    for (int f = 0; f < adj.faces_per_element; ++f)
      if (const Index nb = adj.across(e, f); nb > e)
        (seam(e, f) ? seam_area : inner_area) += face_area(mesh, e, f);
  Index seam_bonds = 0, inner_bonds = 0;
  for (Index b = 0; b < t.packing.pairs.rows(); ++b) {
    const Index ea = t.element[static_cast<std::size_t>(t.packing.pairs(b, 0))];
    const Index eb = t.element[static_cast<std::size_t>(t.packing.pairs(b, 1))];
    if (ea == eb) continue;
    bool across_face = false;
    for (int f = 0; f < adj.faces_per_element; ++f) across_face |= adj.across(ea, f) == eb;
    if (!across_face) continue;
    (tile_of[static_cast<std::size_t>(ea)] != tile_of[static_cast<std::size_t>(eb)]
         ? seam_bonds
         : inner_bonds)++;
  }

  std::printf(
      "template: %s%s, %lld spheres, %lld bonds (mean coordination %.3f), gap factor %.4f\n",
      whole ? "whole mesh" : "on demand, all tiles",
      whole ? "" : (shuffled ? " in shuffled order" : " in ascending order"),
      static_cast<long long>(n), static_cast<long long>(t.packing.num_bonds()),
      2.0 * static_cast<double>(t.packing.num_bonds()) / static_cast<double>(n), t.gap_factor);
  if (!whole)
    std::printf("tiles: %lld of edge %.4g m\n", static_cast<long long>(t.tiles.num_tiles()),
                t.tiles.size);
  std::printf("packing: %.3f s (%.3g spheres/s), peak memory %.1f MB\n", seconds,
              static_cast<double>(n) / seconds, static_cast<double>(ru.ru_maxrss) / 1024.0);
  std::printf("\n| distance to the nearest seam | spheres | mean coordination | of those bonded to "
              "a later tile | bonds into another tile | nearest / (r_i + r_j) | largest overlap / "
              "r |\n|---|---|---|---|---|---|---|\n");
  const char* names[] = {"0-1 r", "1-2 r", "2-3 r", "3-4 r", ">= 4 r (bulk)"};
  for (std::size_t k = 0; k < band.size(); ++k) {
    const Band& b = band[k];
    if (b.count == 0) continue;
    std::printf("| %s | %lld | %.3f | %.3f (%lld) | %.3f | %.4f | %.4f |\n", names[k],
                static_cast<long long>(b.count), b.z / static_cast<double>(b.count),
                b.earlier > 0 ? b.z_earlier / static_cast<double>(b.earlier) : 0.0,
                static_cast<long long>(b.earlier), b.across / static_cast<double>(b.count),
                b.nearest / static_cast<double>(b.count), b.overlap);
  }
  // Mean coordination the same spheres would have at other gap factors (all spheres, and
  // those at least 4 radii below the mesh's boundary).
  {
    const cooker::CellList cells(t.packing.position, 2.0 * 1.2 * t.packing.radius.maxCoeff());
    std::printf("\n| gap factor | mean coordination | in the bulk |\n|---|---|---|\n");
    for (const double eps : {0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.10, 0.12}) {
      double z = 0.0, zb = 0.0;
      Index nb = 0;
      for (Index p = 0; p < n; ++p) {
        const Vec3 xp = t.packing.position.row(p).transpose();
        Index k = 0;
        cells.for_each_near(xp, [&](Index q) {
          if (q != p && (xp - t.packing.position.row(q).transpose()).norm() <=
                            (1.0 + eps) * (t.packing.radius[p] + t.packing.radius[q]))
            ++k;
        });
        z += static_cast<double>(k);
        if (deep_of[static_cast<std::size_t>(p)]) {
          zb += static_cast<double>(k);
          ++nb;
        }
      }
      std::printf("| %.2f | %.3f | %.3f |\n", eps, z / static_cast<double>(n),
                  nb > 0 ? zb / static_cast<double>(nb) : 0.0);
    }
  }
  // The gap factor each tile would have set as the first one (its spheres, their
  // neighbours all there), against the one all spheres set.
  if (!whole) {
    const BoundaryShell body = extract_boundary_shell(mesh, adj, [&] {
      std::vector<Index> all(static_cast<std::size_t>(mesh.num_elements()));
      std::iota(all.begin(), all.end(), Index(0));
      return all;
    }());
    const cooker::ShellGeometry geometry(body.shell, "boundary");
    const cooker::ShellQuery query(geometry);
    std::vector<Index> all_e(static_cast<std::size_t>(mesh.num_elements()));
    std::iota(all_e.begin(), all_e.end(), Index(0));
    const std::vector<DepthVolumes> per = element_depth_volumes(mesh, query, rbar, cook.seed);
    const DepthVolumes f = depth_volumes_of(per, all_e);
    std::vector<double> per_tile;
    for (Index u = 0; u < t.tiles.num_tiles(); ++u) {
      std::vector<Index> ids, region(t.tiles.elements(u).begin(), t.tiles.elements(u).end());
      if (ring) {
        std::vector<std::uint8_t> in(static_cast<std::size_t>(mesh.num_elements()), 0);
        for (const Index e : region) in[static_cast<std::size_t>(e)] = 1;
        const std::size_t n0 = region.size();
        for (std::size_t i = 0; i < n0; ++i)
          for (Index a = 0; a < mesh.elements.cols(); ++a) {
            const Index node = mesh.elements(region[i], a);
            for (Index k = nodes_of.node_offset[static_cast<std::size_t>(node)];
                 k < nodes_of.node_offset[static_cast<std::size_t>(node + 1)]; ++k) {
              const Index m = nodes_of.node_elements[static_cast<std::size_t>(k)];
              if (!in[static_cast<std::size_t>(m)]) {
                in[static_cast<std::size_t>(m)] = 1;
                region.push_back(m);
              }
            }
          }
        std::sort(region.begin(), region.end());
      }
      for (const Index e : region)
        for (Index k = t.element_offset[static_cast<std::size_t>(e)];
             k < t.element_offset[static_cast<std::size_t>(e + 1)]; ++k)
          ids.push_back(t.element_members[static_cast<std::size_t>(k)]);
      if (ids.size() < 50) continue;
      per_tile.push_back(estimated_gap(t.packing.position, t.packing.radius, ids, query, rbar,
                                       depth_volumes_of(per, region), f, cook.coordination));
    }
    std::vector<Index> every(static_cast<std::size_t>(n));
    std::iota(every.begin(), every.end(), Index(0));
    std::sort(per_tile.begin(), per_tile.end());
    std::printf("\ngap factor set by one tile (the body's volume at each depth: ");
    for (const double x : f) std::printf("%.3g ", x);
    std::printf("): min %.4f, median %.4f, max %.4f over %zu tiles; by all spheres %.4f\n",
                per_tile.front(), per_tile[per_tile.size() / 2], per_tile.back(), per_tile.size(),
                estimated_gap(t.packing.position, t.packing.radius, every, query, rbar, f, f,
                              cook.coordination));
  }
  std::printf("\nbonds across element faces per mm^2: seams %.3f (%lld over %.1f mm^2), inside "
              "tiles %.3f (%lld over %.1f mm^2)\n",
              seam_area > 0 ? static_cast<double>(seam_bonds) / (seam_area * 1e6) : 0.0,
              static_cast<long long>(seam_bonds), seam_area * 1e6,
              inner_area > 0 ? static_cast<double>(inner_bonds) / (inner_area * 1e6) : 0.0,
              static_cast<long long>(inner_bonds), inner_area * 1e6);
  return 0;
}

} // namespace

int main(int argc, char** argv) {
  return fdem::run_main("bench_template_seams", argc, argv, run);
}
