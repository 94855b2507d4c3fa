#include "solver/remesh/packing_template.hpp"

#include "cooker/bonding.hpp"
#include "cooker/cell_list.hpp"
#include "cooker/shell_geometry.hpp"
#include "cooker/shell_inside.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "solver/dem/dem_model.hpp"
#include "solver/fem/element_locator.hpp"
#include "solver/fem/face_projection.hpp"
#include "solver/remesh/field_transfer.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <omp.h>
#include <optional>
#include <random>
#include <set>
#include <unordered_map>

namespace fdem {

namespace {

std::vector<Index> all_elements(const VolumeMesh& mesh) {
  std::vector<Index> all(static_cast<std::size_t>(mesh.num_elements()));
  std::iota(all.begin(), all.end(), Index(0));
  return all;
}

// The per-element and per-DE lists, from t.element and t.packing.pairs.
void index_template(PackingTemplate& t, Index num_elements) {
  const Index n = t.packing.num_particles();
  t.element_offset.assign(static_cast<std::size_t>(num_elements + 1), 0);
  for (const Index e : t.element) ++t.element_offset[static_cast<std::size_t>(e + 1)];
  std::partial_sum(t.element_offset.begin(), t.element_offset.end(), t.element_offset.begin());
  t.element_members.resize(static_cast<std::size_t>(n));
  {
    std::vector<Index> next(t.element_offset.begin(), t.element_offset.end() - 1);
    for (Index p = 0; p < n; ++p)
      t.element_members[static_cast<std::size_t>(
          next[static_cast<std::size_t>(t.element[static_cast<std::size_t>(p)])]++)] = p;
  }

  const MatX2i& pairs = t.packing.pairs;
  t.bond_offset.assign(static_cast<std::size_t>(n + 1), 0);
  for (Index b = 0; b < pairs.rows(); ++b) {
    ++t.bond_offset[static_cast<std::size_t>(pairs(b, 0) + 1)];
    ++t.bond_offset[static_cast<std::size_t>(pairs(b, 1) + 1)];
  }
  std::partial_sum(t.bond_offset.begin(), t.bond_offset.end(), t.bond_offset.begin());
  t.bond_list.resize(static_cast<std::size_t>(2 * pairs.rows()));
  {
    std::vector<Index> next(t.bond_offset.begin(), t.bond_offset.end() - 1);
    for (Index b = 0; b < pairs.rows(); ++b)
      for (int s = 0; s < 2; ++s)
        t.bond_list[static_cast<std::size_t>(next[static_cast<std::size_t>(pairs(b, s))]++)] = b;
  }
}

// Files every sphere of t.packing, a packing of all `elements` (the whole mesh), under the
// element holding its centre: every centre lies inside the shell, so inside (or, to
// round-off, on) an element.
void file_whole_packing(PackingTemplate& t, const VolumeMesh& mesh,
                        std::span<const Index> elements) {
  const ElementLocator locator(mesh, elements);
  const Index n = t.size();
  t.element.resize(static_cast<std::size_t>(n));
#pragma omp parallel for schedule(dynamic, 256)
  for (Index p = 0; p < n; ++p)
    t.element[static_cast<std::size_t>(p)] =
        locator.locate(t.packing.position.row(p).transpose()).element;
  index_template(t, mesh.num_elements());
}

Vec3 centroid(const VolumeMesh& mesh, Index e) {
  Vec3 c = Vec3::Zero();
  for (Index a = 0; a < mesh.elements.cols(); ++a)
    c += mesh.nodes.row(mesh.elements(e, a)).transpose();
  return c / static_cast<double>(mesh.elements.cols());
}

// Tiles from a tile id per element: ids renumbered by their lowest element, lists filled.
void number_tiles(TileLayout& l) {
  const std::size_t ne = l.tile_of.size();
  std::unordered_map<Index, Index> id;
  for (std::size_t e = 0; e < ne; ++e)
    id.emplace(l.tile_of[e], static_cast<Index>(id.size())); // first seen = lowest element
  for (Index& t : l.tile_of) t = id.at(t);
  const Index nt = static_cast<Index>(id.size());
  l.offset.assign(static_cast<std::size_t>(nt + 1), 0);
  for (const Index t : l.tile_of) ++l.offset[static_cast<std::size_t>(t + 1)];
  std::partial_sum(l.offset.begin(), l.offset.end(), l.offset.begin());
  l.members.resize(ne);
  std::vector<Index> next(l.offset.begin(), l.offset.end() - 1);
  for (std::size_t e = 0; e < ne; ++e)
    l.members[static_cast<std::size_t>(next[static_cast<std::size_t>(l.tile_of[e])]++)] =
        static_cast<Index>(e);
}

// How deep below a margin's outer faces its spheres are left for the next tile, in mean
// radii: the wall layer there is about two radii deep.
constexpr double margin_keep_radii = 2.5;
// A left sphere that overlaps a packed one by more than this fraction of a radius is
// stale (see tile_cook); the packings themselves leave at most 1 %.
constexpr double stale_overlap = 0.05;
constexpr int tile_max_sweeps = 1500;

void index_nodes(TileLayout& l, const VolumeMesh& mesh) {
  const Index ne = mesh.num_elements();
  const Index nn = mesh.num_nodes();
  l.node_offset.assign(static_cast<std::size_t>(nn + 1), 0);
  for (Index e = 0; e < ne; ++e)
    for (Index a = 0; a < mesh.elements.cols(); ++a)
      ++l.node_offset[static_cast<std::size_t>(mesh.elements(e, a) + 1)];
  std::partial_sum(l.node_offset.begin(), l.node_offset.end(), l.node_offset.begin());
  l.node_elements.resize(static_cast<std::size_t>(l.node_offset.back()));
  std::vector<Index> next(l.node_offset.begin(), l.node_offset.end() - 1);
  for (Index e = 0; e < ne; ++e)
    for (Index a = 0; a < mesh.elements.cols(); ++a)
      l.node_elements[static_cast<std::size_t>(
          next[static_cast<std::size_t>(mesh.elements(e, a))]++)] = e;
}

std::uint64_t tile_seed(std::uint64_t seed, Index tile) {
  // splitmix64's finaliser over (seed, tile): neighbouring tiles get unrelated streams.
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (static_cast<std::uint64_t>(tile) + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The depth of a point below the body's boundary, in the bins of `boundary_depth_bins`.
int depth_bin(const cooker::ShellQuery& boundary, const Vec3& x, double radius_mean) {
  const double deepest = boundary_depth_bins.back() * radius_mean;
  const cooker::ShellQuery::Closest cl = boundary.closest(x, deepest);
  if (!cl.found) return static_cast<int>(boundary_depth_bins.size());
  int k = 0;
  while (k + 1 < static_cast<int>(boundary_depth_bins.size()) &&
         cl.distance >= boundary_depth_bins[static_cast<std::size_t>(k)] * radius_mean)
    ++k;
  return k;
}

} // namespace

std::vector<DepthVolumes> element_depth_volumes(const VolumeMesh& mesh,
                                                const cooker::ShellQuery& boundary,
                                                double radius_mean, std::uint64_t seed) {
  // About 50,000 points over the body, at least 8 per element.
  double body = 0.0;
  for (Index e = 0; e < mesh.num_elements(); ++e) body += element_volume(mesh, e);
  std::vector<DepthVolumes> out(static_cast<std::size_t>(mesh.num_elements()), DepthVolumes{});
#pragma omp parallel for schedule(dynamic, 64)
  for (Index e = 0; e < mesh.num_elements(); ++e) {
    const double v = element_volume(mesh, e);
    const int n = std::max(8, static_cast<int>(std::lround(50000.0 * v / body)));
    std::mt19937_64 rng(seed + static_cast<std::uint64_t>(e));
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < n; ++k) {
      std::array<double, 3> xi{u(rng), u(rng), u(rng)};
      if (mesh.type == ElementType::T4) { // uniform in the simplex
        std::sort(xi.begin(), xi.end());
        xi = {xi[0], xi[1] - xi[0], xi[2] - xi[1]};
      } else {
        for (double& x : xi) x = 2.0 * x - 1.0;
      }
      out[static_cast<std::size_t>(e)][static_cast<std::size_t>(
          depth_bin(boundary, map_to_reference(mesh, e, xi), radius_mean))] += v / n;
    }
  }
  return out;
}

DepthVolumes depth_volumes_of(const std::vector<DepthVolumes>& per_element,
                              std::span<const Index> elements) {
  DepthVolumes out{};
  for (const Index e : elements)
    for (std::size_t k = 0; k < out.size(); ++k)
      out[k] += per_element[static_cast<std::size_t>(e)][k];
  return out;
}

double estimated_gap(const MatX3d& x, const Eigen::VectorXd& radius, std::span<const Index> counted,
                     const cooker::ShellQuery& boundary, double radius_mean,
                     const DepthVolumes& sample_volume, const DepthVolumes& body_volume,
                     double coordination) {
  const double widest = max_auto_gap_factor;
  const cooker::CellList cells(x, 2.0 * (1.0 + widest) * radius.maxCoeff());
  const std::size_t nb = body_volume.size();
  std::vector<std::vector<double>> gaps(nb);
  std::vector<Index> count(nb, 0);
  for (const Index p : counted) {
    const Vec3 xp = x.row(p).transpose();
    const auto k = static_cast<std::size_t>(depth_bin(boundary, xp, radius_mean));
    ++count[k];
    cells.for_each_near(xp, [&](Index q) {
      if (q == p) return;
      const double g = (xp - x.row(q).transpose()).norm() / (radius[p] + radius[q]) - 1.0;
      if (g <= widest) gaps[k].push_back(g);
    });
  }
  // The body's spheres at each depth: its volume there at the sample's sphere density
  // there; a depth the sample has no volume at takes the density of the nearest one.
  std::vector<double> density(nb, -1.0);
  for (std::size_t k = 0; k < nb; ++k)
    if (sample_volume[k] > 0.0) density[k] = static_cast<double>(count[k]) / sample_volume[k];
  std::vector<double> spheres(nb, 0.0);
  double total = 0.0;
  for (std::size_t k = 0; k < nb; ++k) {
    double d = density[k];
    for (std::size_t j = 1; d < 0.0 && j < nb; ++j) {
      if (k + j < nb && density[k + j] >= 0.0)
        d = density[k + j];
      else if (k >= j && density[k - j] >= 0.0)
        d = density[k - j];
    }
    spheres[k] = body_volume[k] * std::max(d, 0.0);
    total += spheres[k];
  }
  // Where the body has spheres at a depth the sample has none at, the nearest depth the
  // sample has stands in for it.
  for (std::size_t k = 0; k < nb; ++k) {
    if (count[k] > 0 || spheres[k] == 0.0) continue;
    for (std::size_t j = 1; j < nb; ++j) {
      if (k + j < nb && count[k + j] > 0) {
        spheres[k + j] += spheres[k];
        break;
      }
      if (k >= j && count[k - j] > 0) {
        spheres[k - j] += spheres[k];
        break;
      }
    }
    spheres[k] = 0.0;
  }
  std::vector<std::pair<double, double>> all; // (gap, its share of the mean coordination)
  for (std::size_t k = 0; k < nb; ++k)
    for (const double g : gaps[k])
      all.emplace_back(g, spheres[k] / (total * static_cast<double>(count[k])));
  if (all.empty() || !(total > 0.0))
    throw_input("packing template: no sphere to set the bond gap factor by");
  std::sort(all.begin(), all.end());
  double z = 0.0;
  for (const auto& [g, w] : all)
    if ((z += w) >= coordination - 1e-9) return std::max(g, 0.0);
  throw_input("packing template: a mean coordination of ", coordination,
              " would need bonds across gaps wider than ", widest,
              " (r_i + r_j); the part is too thin or the packing too loose for it (lower the "
              "radius or the coordination target)");
}

namespace {} // namespace

PackingTemplate make_packing_template(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                                      const CookConfig& cook_config) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Index> all = all_elements(mesh);
  const BoundaryShell boundary = extract_boundary_shell(mesh, adjacency, all);
  if (!boundary.manifold())
    throw_input("remesh.packing template: the mesh's boundary is not a closed 2-manifold near "
                "node ",
                boundary.nonmanifold_nodes.front(),
                " (elements touching only along an edge or at a corner); allowed: a mesh whose "
                "boundary one packing can fill, else remesh.packing per_region");
  CookResult r = cook(boundary.shell, cook_config);
  PackingTemplate t;
  t.packing = std::move(r.packing);
  t.gap_factor = r.quality.gap_factor;

  file_whole_packing(t, mesh, all);
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return t;
}

namespace {

// Face-connected groups of the elements with one label: a group id per element.
Index face_connected_groups(const FaceAdjacency& adjacency, const std::vector<Index>& label,
                            std::vector<Index>& group) {
  const Index ne = static_cast<Index>(label.size());
  group.assign(static_cast<std::size_t>(ne), -1);
  Index ng = 0;
  for (Index seed = 0; seed < ne; ++seed) {
    if (group[static_cast<std::size_t>(seed)] >= 0) continue;
    std::vector<Index> stack{seed};
    group[static_cast<std::size_t>(seed)] = ng;
    while (!stack.empty()) {
      const Index e = stack.back();
      stack.pop_back();
      for (int f = 0; f < adjacency.faces_per_element; ++f) {
        const Index nb = adjacency.across(e, f);
        if (nb >= 0 && group[static_cast<std::size_t>(nb)] < 0 &&
            label[static_cast<std::size_t>(nb)] == label[static_cast<std::size_t>(e)]) {
          group[static_cast<std::size_t>(nb)] = ng;
          stack.push_back(nb);
        }
      }
    }
    ++ng;
  }
  return ng;
}

std::vector<std::vector<Index>> members_of(const std::vector<Index>& tile, Index nt) {
  std::vector<std::vector<Index>> m(static_cast<std::size_t>(nt));
  for (std::size_t e = 0; e < tile.size(); ++e)
    m[static_cast<std::size_t>(tile[e])].push_back(static_cast<Index>(e));
  return m;
}

// The tile across e's faces it shares most faces with (the lowest on a tie), or -1.
Index best_neighbour_tile(const FaceAdjacency& adjacency, const std::vector<Index>& tile,
                          std::span<const Index> elements, Index own) {
  std::map<Index, Index> shared;
  for (const Index e : elements)
    for (int f = 0; f < adjacency.faces_per_element; ++f)
      if (const Index nb = adjacency.across(e, f);
          nb >= 0 && tile[static_cast<std::size_t>(nb)] != own)
        ++shared[tile[static_cast<std::size_t>(nb)]];
  Index best = -1;
  for (const auto& [u, count] : shared)
    if (best < 0 || count > shared[best]) best = u;
  return best;
}

// Moves the elements at the places where a tile's boundary is not a 2-manifold (elements of
// one tile touching along an edge or at a corner only, common where a cube cuts a T4 mesh)
// to the neighbour tile they share most faces with; a few rounds mend nearly all.
void mend_nonmanifold_tiles(const VolumeMesh& mesh, const FaceAdjacency& adjacency, TileLayout& l,
                            Index nt) {
  std::vector<Index>& tile = l.tile_of;
  for (int round = 0; round < 8; ++round) {
    bool moved = false;
    const std::vector<std::vector<Index>> members = members_of(tile, nt);
    for (Index t = 0; t < nt; ++t) {
      const auto& mt = members[static_cast<std::size_t>(t)];
      if (mt.empty()) continue;
      const BoundaryShell b = extract_boundary_shell(mesh, adjacency, mt);
      for (const Index node : b.nonmanifold_nodes)
        for (Index q = l.node_offset[static_cast<std::size_t>(node)];
             q < l.node_offset[static_cast<std::size_t>(node + 1)]; ++q) {
          const Index e = l.node_elements[static_cast<std::size_t>(q)];
          if (tile[static_cast<std::size_t>(e)] != t) continue;
          const Index u = best_neighbour_tile(adjacency, tile, std::span(&e, 1), t);
          if (u < 0) continue;
          tile[static_cast<std::size_t>(e)] = u;
          moved = true;
        }
    }
    if (!moved) break;
  }
}

} // namespace

TileLayout make_tile_layout(const VolumeMesh& mesh, const FaceAdjacency& adjacency, double size) {
  if (!(size > 0.0) || !std::isfinite(size))
    throw_input("remesh.template_tile_size: ", size, " m (allowed: > 0, or 0 for automatic)");
  const Index ne = mesh.num_elements();
  TileLayout l;
  l.size = size;
  index_nodes(l, mesh);
  if (size == whole_mesh_tile) { // one tile
    l.tile_of.assign(static_cast<std::size_t>(ne), 0);
    number_tiles(l);
    return l;
  }
  const Vec3 lo = mesh.nodes.colwise().minCoeff().transpose();
  std::map<std::array<std::int64_t, 3>, Index> cube_id;
  std::vector<Index> cube(static_cast<std::size_t>(ne));
  for (Index e = 0; e < ne; ++e) {
    const Vec3 c = (centroid(mesh, e) - lo) / size;
    const std::array<std::int64_t, 3> key{static_cast<std::int64_t>(std::floor(c.x())),
                                          static_cast<std::int64_t>(std::floor(c.y())),
                                          static_cast<std::int64_t>(std::floor(c.z()))};
    cube[static_cast<std::size_t>(e)] =
        cube_id.emplace(key, static_cast<Index>(cube_id.size())).first->second;
  }
  std::vector<Index>& tile = l.tile_of;
  tile = cube;
  mend_nonmanifold_tiles(mesh, adjacency, l, static_cast<Index>(cube_id.size()));
  std::vector<Index> group;
  Index nt = face_connected_groups(adjacency, tile, group);
  tile = group;
  // Groups too small to hold a bulk join the neighbour they share most faces with, until
  // none is left. (A tile's boundary need not be a 2-manifold: the region it is packed in,
  // with its margin, is made one, pack_tile.)
  std::vector<std::vector<Index>> members = members_of(tile, nt);
  std::vector<double> volume(static_cast<std::size_t>(nt), 0.0);
  for (Index e = 0; e < ne; ++e)
    volume[static_cast<std::size_t>(tile[static_cast<std::size_t>(e)])] += element_volume(mesh, e);
  const double min_volume = size * size * size / 4.0;
  std::vector<std::uint8_t> good(static_cast<std::size_t>(nt), 0);
  for (bool changed = true; changed;) {
    changed = false;
    for (Index t = 0; t < nt; ++t) {
      auto& mt = members[static_cast<std::size_t>(t)];
      if (mt.empty() || good[static_cast<std::size_t>(t)]) continue;
      if (volume[static_cast<std::size_t>(t)] >= min_volume) {
        good[static_cast<std::size_t>(t)] = 1;
        continue;
      }
      const Index best = best_neighbour_tile(adjacency, tile, mt, t);
      if (best < 0) continue; // a component of the mesh alone
      auto& mb = members[static_cast<std::size_t>(best)];
      for (const Index e : mt) tile[static_cast<std::size_t>(e)] = best;
      mb.insert(mb.end(), mt.begin(), mt.end());
      std::sort(mb.begin(), mb.end());
      volume[static_cast<std::size_t>(best)] += volume[static_cast<std::size_t>(t)];
      good[static_cast<std::size_t>(best)] = 0;
      mt.clear();
      changed = true;
    }
  }
  number_tiles(l);
  return l;
}

double automatic_tile_size(const VolumeMesh& mesh, const CookConfig& cook) {
  std::vector<double> v(static_cast<std::size_t>(mesh.num_elements()));
  double total = 0.0;
  for (Index e = 0; e < mesh.num_elements(); ++e)
    total += v[static_cast<std::size_t>(e)] = element_volume(mesh, e);
  if (mesh.type == ElementType::T4 ||
      cook.volume_fraction * total / cook.radii.mean_volume() <= whole_template_spheres)
    return whole_mesh_tile;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  const auto edge_for = [&](double spheres) {
    return std::cbrt(spheres * cook.radii.mean_volume() / cook.volume_fraction);
  };
  return std::min(std::max(3.0 * std::cbrt(v[v.size() / 2]), edge_for(tile_spheres_at_least)),
                  edge_for(tile_spheres_at_most));
}

PackingTemplate make_tiled_template(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                                    const CookConfig& cook_config, double tile_size,
                                    std::optional<double> gap_factor) {
  validate(cook_config);
  PackingTemplate t;
  t.tiles = make_tile_layout(mesh, adjacency, tile_size);
  // A tile too large to pack is refused now, before any output is written.
  for (Index u = 0; u < t.tiles.num_tiles(); ++u) {
    double v = 0.0;
    for (const Index e : t.tiles.elements(u)) v += element_volume(mesh, e);
    const double spheres = cook_config.volume_fraction * v / cook_config.radii.mean_volume();
    if (spheres > static_cast<double>(cook_config.max_particles))
      throw_input("remesh.packing template on demand: tile ", u, " (", t.tiles.elements(u).size(),
                  " elements) needs about ", std::llround(spheres), " spheres; the limit is ",
                  cook_config.max_particles,
                  " (a tile holds whole elements: raise de.radius_mean or refine the mesh)");
  }
  t.tile_packed.assign(static_cast<std::size_t>(t.tiles.num_tiles()), 0);
  t.cook = cook_config;
  t.cook.bond_gap_factor = gap_factor;
  // Rings of elements around a tile for a margin at least 6 mean radii deep.
  std::vector<double> v(static_cast<std::size_t>(mesh.num_elements()));
  for (Index e = 0; e < mesh.num_elements(); ++e)
    v[static_cast<std::size_t>(e)] = element_volume(mesh, e);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  const double h = v.empty() ? 1.0 : std::cbrt(v[v.size() / 2]);
  t.margin_rings = std::clamp(static_cast<int>(std::ceil(6.0 * cook_config.radii.mean / h)), 1, 3);
  if (t.tiles.num_tiles() == 1) {
    t.probe_tile = 0;
  } else if (!gap_factor) {
    // The probe: the tile whose volume lies at the depths below the body's boundary in the
    // proportions the whole body's does, so that ε does not depend on where events start.
    const BoundaryShell body = extract_boundary_shell(mesh, adjacency, all_elements(mesh));
    const cooker::ShellGeometry geometry(body.shell, "the mesh's boundary");
    const cooker::ShellQuery query(geometry);
    t.depth_volumes = element_depth_volumes(mesh, query, cook_config.radii.mean, cook_config.seed);
    const auto profile = [](const DepthVolumes& volumes) {
      DepthVolumes p = volumes;
      double sum = 0.0;
      for (const double x : volumes) sum += x;
      for (double& x : p) x /= sum > 0.0 ? sum : 1.0;
      return p;
    };
    const DepthVolumes whole = profile(depth_volumes_of(t.depth_volumes, all_elements(mesh)));
    double best = std::numeric_limits<double>::infinity();
    for (Index u = 0; u < t.tiles.num_tiles(); ++u) {
      const DepthVolumes p = profile(depth_volumes_of(t.depth_volumes, t.tiles.elements(u)));
      double d = 0.0;
      for (std::size_t k = 0; k < p.size(); ++k) d += std::abs(p[k] - whole[k]);
      if (d < best) {
        best = d;
        t.probe_tile = u;
      }
    }
  }
  t.gap_factor = gap_factor.value_or(0.0);
  t.packing.position.resize(0, 3);
  t.packing.radius.resize(0);
  t.packing.pairs.resize(0, 2);
  t.margin_position.resize(0, 3);
  t.margin_radius.resize(0);
  index_template(t, mesh.num_elements());
  return t;
}

namespace {

// f(m) for every element m sharing a node with e (e itself included; some more than once).
template <class F>
void for_each_around(const TileLayout& l, const VolumeMesh& mesh, Index e, F&& f) {
  for (Index a = 0; a < mesh.elements.cols(); ++a) {
    const Index node = mesh.elements(e, a);
    for (Index q = l.node_offset[static_cast<std::size_t>(node)];
         q < l.node_offset[static_cast<std::size_t>(node + 1)]; ++q)
      f(l.node_elements[static_cast<std::size_t>(q)]);
  }
}

bool packed_at(const PackingTemplate& t, Index e) {
  return t.tile_packed[static_cast<std::size_t>(t.tiles.tile_of[static_cast<std::size_t>(e)])] != 0;
}

// The region a tile is packed in: the tile and a margin of the elements not packed yet
// around it, a few radii deep, so that the wall layer the packing forms at its outer faces
// lies beyond the tile (docs/remeshing.md, "A template made on demand"). Ascending.
std::vector<Index> tile_region(const PackingTemplate& t, const VolumeMesh& mesh, Index tile) {
  const std::span<const Index> elements = t.tiles.elements(tile);
  std::vector<Index> region(elements.begin(), elements.end());
  std::vector<std::uint8_t> taken(static_cast<std::size_t>(mesh.num_elements()), 0);
  for (const Index e : region) taken[static_cast<std::size_t>(e)] = 1;
  std::vector<Index> ring(region);
  for (int k = 0; k < t.margin_rings; ++k) {
    std::vector<Index> next;
    for (const Index e : ring)
      for_each_around(t.tiles, mesh, e, [&](Index m) {
        if (taken[static_cast<std::size_t>(m)] || packed_at(t, m)) return;
        taken[static_cast<std::size_t>(m)] = 1;
        next.push_back(m);
      });
    region.insert(region.end(), next.begin(), next.end());
    ring.swap(next);
  }
  std::sort(region.begin(), region.end());
  return region;
}

// The packed spheres within reach of the region: those of the packed tiles it touches,
// within 2 r_max of its box. Ascending.
std::vector<Index> fixed_near(const PackingTemplate& t, const VolumeMesh& mesh,
                              std::span<const Index> region) {
  const TileLayout& l = t.tiles;
  std::vector<Index> near;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Index e : region) {
    for (Index a = 0; a < mesh.elements.cols(); ++a) {
      lo = lo.cwiseMin(mesh.nodes.row(mesh.elements(e, a)).transpose());
      hi = hi.cwiseMax(mesh.nodes.row(mesh.elements(e, a)).transpose());
    }
    for_each_around(l, mesh, e, [&](Index m) {
      if (packed_at(t, m)) near.push_back(l.tile_of[static_cast<std::size_t>(m)]);
    });
  }
  std::sort(near.begin(), near.end());
  near.erase(std::unique(near.begin(), near.end()), near.end());
  lo.array() -= 2.0 * t.cook.radii.r_max();
  hi.array() += 2.0 * t.cook.radii.r_max();
  std::vector<Index> fixed;
  for (const Index u : near)
    for (const Index e : l.elements(u))
      for (Index k = t.element_offset[static_cast<std::size_t>(e)];
           k < t.element_offset[static_cast<std::size_t>(e + 1)]; ++k) {
        const Index p = t.element_members[static_cast<std::size_t>(k)];
        const Vec3 x = t.packing.position.row(p).transpose();
        if ((x.array() >= lo.array()).all() && (x.array() <= hi.array()).all()) fixed.push_back(p);
      }
  std::sort(fixed.begin(), fixed.end());
  return fixed;
}

// The cooker's configuration for a tile: its seed, the fixed spheres, the faces towards
// packed tiles open, and the spheres earlier margins left in the region to start from.
CookConfig tile_cook(const PackingTemplate& t, const VolumeMesh& mesh, Index tile,
                     const BoundaryShell& boundary, std::span<const Index> fixed,
                     const std::vector<std::uint8_t>& in_region) {
  CookConfig c = t.cook;
  c.seed = t.tiles.num_tiles() == 1 ? t.cook.seed : tile_seed(t.cook.seed, tile);
  // The run's thread count when the tile is packed, not when the template was set up
  // (before the run chose it); the packing is the same for any count.
  c.threads = omp_get_max_threads();
  c.quality_samples = 0; // the template's own measures are its bonds and ε
  // A tile relaxes in a few hundred sweeps; one that jams (the largest overlap stuck at a
  // few per cent of r) went on to the cooker's 20,000 before its jammed spheres were taken
  // out (16 s for one Kalthoff tile at r = 0.3 mm, seed 3; 3.6 s capped here): they are
  // taken out sooner.
  // (One tile is the whole mesh, packed as the cooker packs it.)
  if (t.tiles.num_tiles() > 1) c.max_sweeps = std::min(c.max_sweeps, tile_max_sweeps);
  const Index nf = static_cast<Index>(fixed.size());
  c.around = fixed_spheres(t.packing.position, t.packing.radius, fixed);
  const Index nt = boundary.shell.triangles.rows();
  // Open: the faces towards packed tiles, and the inner faces that touch one at a node or
  // an edge, where the packed spheres reach past the corner; walled there too, the new
  // spheres were squeezed between the wall and them and the relaxation jammed.
  c.around.open_triangle.assign(static_cast<std::size_t>(nt), 0);
  for (Index k = 0; k < nt; ++k) {
    const SubsetFace& f = boundary.face_of(k);
    if (f.outside_element < 0) continue;
    bool open = packed_at(t, f.outside_element);
    for (const Index node : element_face(mesh, f.element, f.local_face)) {
      if (open || node < 0) break;
      for (Index q = t.tiles.node_offset[static_cast<std::size_t>(node)];
           !open && q < t.tiles.node_offset[static_cast<std::size_t>(node + 1)]; ++q)
        open = packed_at(t, t.tiles.node_elements[static_cast<std::size_t>(q)]);
    }
    c.around.open_triangle[static_cast<std::size_t>(k)] = open ? 1 : 0;
  }
  // Spheres a margin left before a neighbour was packed may lie in that neighbour's spheres
  // (they were not there to pack against): those that overlap a fixed one by more than a
  // few per cent of a radius are dropped, as jammed spheres the relaxation cannot free.
  std::optional<cooker::CellList> near;
  if (nf > 0) near.emplace(c.around.fixed_position, 2.0 * t.cook.radii.r_max());
  const auto clear_of_fixed = [&](Index k) {
    if (!near) return true;
    const Vec3 x = t.margin_position.row(k).transpose();
    const double r = t.margin_radius[k];
    bool clear = true;
    near->for_each_near(x, [&](Index j) {
      const double rj = c.around.fixed_radius[j];
      if ((x - c.around.fixed_position.row(j).transpose()).norm() <
          r + rj - stale_overlap * std::min(r, rj))
        clear = false;
    });
    return clear;
  };
  std::vector<Index> candidates;
  for (Index k = 0; k < static_cast<Index>(t.margin_element.size()); ++k)
    if (in_region[static_cast<std::size_t>(t.margin_element[static_cast<std::size_t>(k)])] &&
        clear_of_fixed(k))
      candidates.push_back(k);
  // Margins of two packings meet at an element face, each dense on its side: where their
  // spheres overlap by more than a few per cent, the later packing's stay (it was made
  // against the tiles packed since the earlier one).
  std::stable_sort(candidates.begin(), candidates.end(), [&](Index a, Index b) {
    return t.margin_source[static_cast<std::size_t>(a)] >
           t.margin_source[static_cast<std::size_t>(b)];
  });
  std::vector<Index> start;
  if (!candidates.empty()) {
    MatX3d x(static_cast<Index>(candidates.size()), 3);
    for (std::size_t k = 0; k < candidates.size(); ++k)
      x.row(static_cast<Index>(k)) = t.margin_position.row(candidates[k]);
    const cooker::CellList cells(x, 2.0 * t.cook.radii.r_max());
    std::vector<std::uint8_t> taken(candidates.size(), 0);
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      const Index a = candidates[k];
      const double ra = t.margin_radius[a];
      bool clear = true;
      cells.for_each_near(x.row(static_cast<Index>(k)).transpose(), [&](Index j) {
        if (!taken[static_cast<std::size_t>(j)]) return;
        const Index b = candidates[static_cast<std::size_t>(j)];
        const double rb = t.margin_radius[b];
        if ((x.row(static_cast<Index>(k)) - x.row(j)).norm() <
            ra + rb - stale_overlap * std::min(ra, rb))
          clear = false;
      });
      if (!clear) continue;
      taken[k] = 1;
      start.push_back(a);
    }
    std::sort(start.begin(), start.end());
  }
  cooker::Surroundings started = fixed_spheres(t.margin_position, t.margin_radius, start);
  c.start_position = std::move(started.fixed_position);
  c.start_radius = std::move(started.fixed_radius);
  return c;
}

// Which packed sphere is the tile's (kept), and which the margin leaves for the tiles
// around (left): those at least the wall layer's depth below its outer faces.
struct TileSplit {
  std::vector<ElementPoint> where; // per packed sphere
  std::vector<Index> kept, left;
};

TileSplit split_packed(const PackingTemplate& t, const VolumeMesh& mesh, Index tile,
                       std::span<const Index> region, const BoundaryShell& boundary,
                       const Packing& out, const std::vector<std::uint8_t>& in_region) {
  const TileLayout& l = t.tiles;
  const ElementLocator locator(mesh, region);
  const Index n = out.num_particles();
  TileSplit s;
  s.where.resize(static_cast<std::size_t>(n));
  std::vector<std::uint8_t> deep(static_cast<std::size_t>(n), 1);
  // The outer faces' triangles, filed under their element.
  std::vector<std::vector<Index>> outer(region.size());
  const auto at = [&](Index e) {
    return static_cast<std::size_t>(std::lower_bound(region.begin(), region.end(), e) -
                                    region.begin());
  };
  const MatX3i& tri = boundary.shell.triangles;
  for (Index k = 0; k < tri.rows(); ++k)
    if (const SubsetFace& f = boundary.face_of(k);
        f.outside_element >= 0 && !packed_at(t, f.outside_element))
      outer[at(f.element)].push_back(k);
  const MatX3d& v = boundary.shell.vertices;
  const double keep2 = std::pow(margin_keep_radii * t.cook.radii.mean, 2);
#pragma omp parallel for schedule(dynamic, 256)
  for (Index p = 0; p < n; ++p) {
    const Vec3 x = out.position.row(p).transpose();
    const ElementPoint w = locator.locate(x);
    s.where[static_cast<std::size_t>(p)] = w;
    if (!w.inside || l.tile_of[static_cast<std::size_t>(w.element)] == tile) continue;
    for_each_around(l, mesh, w.element, [&](Index m) {
      if (!in_region[static_cast<std::size_t>(m)]) return;
      for (const Index k : outer[at(m)])
        if (cooker::closest_point_on_triangle(x, v.row(tri(k, 0)).transpose(),
                                              v.row(tri(k, 1)).transpose(),
                                              v.row(tri(k, 2)).transpose())
                .distance2 < keep2)
          deep[static_cast<std::size_t>(p)] = 0;
    });
  }
  for (Index p = 0; p < n; ++p) {
    const ElementPoint& w = s.where[static_cast<std::size_t>(p)];
    if (!w.inside) continue;
    if (l.tile_of[static_cast<std::size_t>(w.element)] == tile)
      s.kept.push_back(p);
    else if (deep[static_cast<std::size_t>(p)])
      s.left.push_back(p);
  }
  return s;
}

// The template's ε from its probe tile (estimated_gap), over the tile's spheres and those
// its margin leaves: a wider sample depends less on the tile (over the Kalthoff plate's 81
// tiles, 0.032–0.052 against 0.026–0.057 from the tile alone, docs/remeshing.md).
double first_tile_gap(const PackingTemplate& t, const VolumeMesh& mesh,
                      const FaceAdjacency& adjacency, std::span<const Index> region,
                      const CookConfig& c, const Packing& out, const TileSplit& s) {
  const BoundaryShell body = extract_boundary_shell(mesh, adjacency, all_elements(mesh));
  const cooker::ShellGeometry geometry(body.shell, "the mesh's boundary");
  const cooker::ShellQuery query(geometry);
  const Index nf = c.around.fixed_radius.size(), n = out.num_particles();
  MatX3d x(nf + n, 3);
  Eigen::VectorXd radius(nf + n);
  x.topRows(nf) = c.around.fixed_position;
  x.bottomRows(n) = out.position;
  radius.head(nf) = c.around.fixed_radius;
  radius.tail(n) = out.radius;
  std::vector<Index> counted;
  for (const Index k : s.kept) counted.push_back(nf + k);
  for (const Index k : s.left) counted.push_back(nf + k);
  return estimated_gap(x, radius, counted, query, t.cook.radii.mean,
                       depth_volumes_of(t.depth_volumes, region),
                       depth_volumes_of(t.depth_volumes, all_elements(mesh)), c.coordination);
}

// Appends the tile's spheres, with the bonds of the template's one gap rule among them and
// to the packed ones next to them (across its seams), and puts the margin's spheres in
// place of those earlier margins left in the region.
void append_tile(PackingTemplate& t, std::span<const Index> fixed, const CookConfig& c,
                 const Packing& out, const TileSplit& s, double gap,
                 const std::vector<std::uint8_t>& in_region) {
  const Index nf = static_cast<Index>(fixed.size()), n = static_cast<Index>(s.kept.size());
  MatX3d x(nf + n, 3);
  Eigen::VectorXd radius(nf + n);
  x.topRows(nf) = c.around.fixed_position;
  radius.head(nf) = c.around.fixed_radius;
  for (Index k = 0; k < n; ++k) {
    x.row(nf + k) = out.position.row(s.kept[static_cast<std::size_t>(k)]);
    radius[nf + k] = out.radius[s.kept[static_cast<std::size_t>(k)]];
  }
  const Bonding bonds = bond_neighbours(x, radius, c.coordination, gap, c.threads);
  const Index n0 = t.size();
  const auto id = [&](Index k) {
    return k < nf ? fixed[static_cast<std::size_t>(k)] : n0 + k - nf;
  };
  Packing& all = t.packing;
  all.position.conservativeResize(n0 + n, 3);
  all.position.bottomRows(n) = x.bottomRows(n);
  all.radius.conservativeResize(n0 + n);
  all.radius.tail(n) = radius.tail(n);
  Index m = all.pairs.rows();
  all.pairs.conservativeResize(m + (bonds.pairs.col(1).array() >= nf).count(), 2);
  for (Index b = 0; b < bonds.pairs.rows(); ++b)
    if (bonds.pairs(b, 1) >= nf) all.pairs.row(m++) << id(bonds.pairs(b, 0)), id(bonds.pairs(b, 1));
  for (const Index p : s.kept) t.element.push_back(s.where[static_cast<std::size_t>(p)].element);

  std::vector<Index> stay;
  for (Index k = 0; k < static_cast<Index>(t.margin_element.size()); ++k)
    if (!in_region[static_cast<std::size_t>(t.margin_element[static_cast<std::size_t>(k)])])
      stay.push_back(k);
  const Index ns = static_cast<Index>(stay.size()), nl = static_cast<Index>(s.left.size());
  MatX3d mp(ns + nl, 3);
  Eigen::VectorXd mr(ns + nl);
  std::vector<Index> me(static_cast<std::size_t>(ns + nl)), ms(me.size());
  const Index source = static_cast<Index>(t.tile_order.size()); // this packing's place
  for (Index k = 0; k < ns + nl; ++k) {
    const bool old = k < ns;
    const Index q =
        old ? stay[static_cast<std::size_t>(k)] : s.left[static_cast<std::size_t>(k - ns)];
    mp.row(k) = old ? Vec3(t.margin_position.row(q).transpose()).transpose()
                    : Vec3(out.position.row(q).transpose()).transpose();
    mr[k] = old ? t.margin_radius[q] : out.radius[q];
    me[static_cast<std::size_t>(k)] = old ? t.margin_element[static_cast<std::size_t>(q)]
                                          : s.where[static_cast<std::size_t>(q)].element;
    ms[static_cast<std::size_t>(k)] = old ? t.margin_source[static_cast<std::size_t>(q)] : source;
  }
  t.margin_position.swap(mp);
  t.margin_radius.swap(mr);
  t.margin_element.swap(me);
  t.margin_source.swap(ms);
}

} // namespace

void pack_tile(PackingTemplate& t, const VolumeMesh& mesh, const FaceAdjacency& adjacency,
               Index tile) {
  const auto t0 = std::chrono::steady_clock::now();
  if (tile < 0 || tile >= t.tiles.num_tiles() || t.tile_packed[static_cast<std::size_t>(tile)])
    throw_input("packing template: tile ", tile, " of ", t.tiles.num_tiles(),
                " (allowed: one not packed yet)");
  std::vector<Index> region = tile_region(t, mesh, tile);
  BoundaryShell boundary = extract_boundary_shell(mesh, adjacency, region);
  // Where the region touches itself only along an edge or at a corner, the elements not
  // packed yet around that node join it (the margin takes them).
  for (int round = 0; round < 4 && !boundary.manifold(); ++round) {
    for (const Index node : boundary.nonmanifold_nodes)
      for (Index q = t.tiles.node_offset[static_cast<std::size_t>(node)];
           q < t.tiles.node_offset[static_cast<std::size_t>(node + 1)]; ++q)
        if (const Index m = t.tiles.node_elements[static_cast<std::size_t>(q)]; !packed_at(t, m))
          region.push_back(m);
    std::sort(region.begin(), region.end());
    region.erase(std::unique(region.begin(), region.end()), region.end());
    boundary = extract_boundary_shell(mesh, adjacency, region);
  }
  // A pinch the packed tiles close in: the margin's elements at it leave the region.
  for (int round = 0; round < 8 && !boundary.manifold(); ++round) {
    std::vector<std::uint8_t> drop(static_cast<std::size_t>(mesh.num_elements()), 0);
    for (const Index node : boundary.nonmanifold_nodes)
      for (Index q = t.tiles.node_offset[static_cast<std::size_t>(node)];
           q < t.tiles.node_offset[static_cast<std::size_t>(node + 1)]; ++q)
        if (const Index m = t.tiles.node_elements[static_cast<std::size_t>(q)];
            t.tiles.tile_of[static_cast<std::size_t>(m)] != tile)
          drop[static_cast<std::size_t>(m)] = 1;
    std::erase_if(region, [&](Index e) { return drop[static_cast<std::size_t>(e)] != 0; });
    boundary = extract_boundary_shell(mesh, adjacency, region);
  }
  if (!boundary.manifold())
    throw_input("packing template, tile ", tile,
                ": the region it is packed in touches itself "
                "only along an edge or at a corner near node ",
                boundary.nonmanifold_nodes.front(),
                ", where the packed tiles leave no element to mend it (allowed: set "
                "remesh.template_tile_size larger, or remesh.template whole)");
  std::vector<std::uint8_t> in_region(static_cast<std::size_t>(mesh.num_elements()), 0);
  for (const Index e : region) in_region[static_cast<std::size_t>(e)] = 1;
  const std::vector<Index> fixed = fixed_near(t, mesh, region);
  CookConfig c = tile_cook(t, mesh, tile, boundary, fixed, in_region);
  // A small tile closed in by packed ones on most sides can jam at the bulk fraction (the
  // largest overlap stays at 10–15 % of r): a little looser, with more sweeps.
  CookResult cooked;
  for (int attempt = 0;; ++attempt) {
    try {
      cooked = cook(boundary.shell, c);
      log::info("packing template, tile ", tile, ": ", cooked.packing.num_particles(), " spheres (",
                c.start_radius.size(), " from margins, ", c.around.fixed_radius.size(),
                " fixed around) in ", cooked.relaxation.sweeps, " sweeps, ", cooked.seconds.total,
                " s");
      for (const std::string& w : cooked.warnings)
        log::info("packing template, tile ", tile, ": ", w);
      break;
    } catch (const RuntimeError& e) {
      if (attempt == 2) throw;
      log::info("packing template, tile ", tile, ": ", e.what(), "; retrying at a volume fraction ",
                c.volume_fraction - 0.01);
      c.volume_fraction -= 0.01;
      c.max_sweeps *= 2;
    }
  }
  if (t.tiles.num_tiles() == 1 && !c.bond_gap_factor) {
    // One tile: the whole mesh in one packing, its bonds by the cooker's automatic ε.
    t.packing = std::move(cooked.packing);
    file_whole_packing(t, mesh, region);
    t.gap_factor = cooked.quality.gap_factor;
    t.cook.bond_gap_factor = t.gap_factor;
    t.tile_packed[0] = 1;
    t.tile_order.push_back(0);
    t.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return;
  }
  const TileSplit split = split_packed(t, mesh, tile, region, boundary, cooked.packing, in_region);
  const double gap = c.bond_gap_factor
                         ? *c.bond_gap_factor
                         : first_tile_gap(t, mesh, adjacency, region, c, cooked.packing, split);
  append_tile(t, fixed, c, cooked.packing, split, gap, in_region);
  t.gap_factor = gap;
  t.cook.bond_gap_factor = gap;
  t.tile_packed[static_cast<std::size_t>(tile)] = 1;
  t.tile_order.push_back(tile);
  index_template(t, mesh.num_elements());
  t.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<Index> pack_tiles_for(PackingTemplate& t, const VolumeMesh& mesh,
                                  const FaceAdjacency& adjacency, std::span<const Index> elements) {
  std::vector<Index> need;
  if (!t.on_demand()) return need;
  const TileLayout& l = t.tiles;
  for (const Index e : elements) {
    if (e < 0 || e >= mesh.num_elements())
      throw_input("packing template: element ", e, " of ", mesh.num_elements());
    for_each_around(l, mesh, e, [&](Index m) {
      if (!packed_at(t, m)) need.push_back(l.tile_of[static_cast<std::size_t>(m)]);
    });
  }
  std::sort(need.begin(), need.end());
  need.erase(std::unique(need.begin(), need.end()), need.end());
  // The probe sets ε: it comes first.
  if (!need.empty() && !t.cook.bond_gap_factor && t.probe_tile >= 0 &&
      !t.tile_packed[static_cast<std::size_t>(t.probe_tile)]) {
    need.erase(std::remove(need.begin(), need.end(), t.probe_tile), need.end());
    need.insert(need.begin(), t.probe_tile);
  }
  for (const Index u : need) pack_tile(t, mesh, adjacency, u);
  return need;
}

PackedRegion cut_from_template(const PackingTemplate& t, const VolumeMesh& mesh,
                               const FaceAdjacency& adjacency, std::span<const Index> elements,
                               double fe_density, const std::string& what, std::vector<Index>& ids,
                               const std::function<bool(Index)>& coupled_across) {
  if (elements.empty()) throw_input(what, ": no element to fill");
  if (!(fe_density > 0.0)) throw_input(what, ": FE density ", fe_density, " (allowed > 0)");
  PackedRegion out;
  out.elements.assign(elements.begin(), elements.end());
  std::sort(out.elements.begin(), out.elements.end());
  ids.clear();
  for (const Index e : out.elements) {
    if (e < 0 || e + 1 >= static_cast<Index>(t.element_offset.size()))
      throw_input(what, ": element ", e, " is not in the template's mesh");
    for (Index k = t.element_offset[static_cast<std::size_t>(e)];
         k < t.element_offset[static_cast<std::size_t>(e + 1)]; ++k)
      ids.push_back(t.element_members[static_cast<std::size_t>(k)]);
    out.volume += element_volume(mesh, e);
  }
  if (ids.empty())
    throw_input(what, ": the ", out.elements.size(),
                " elements hold no DE of the template (they are smaller than the spheres)");
  std::sort(ids.begin(), ids.end());
  const Index n = static_cast<Index>(ids.size());
  std::unordered_map<Index, Index> local;
  local.reserve(ids.size());
  for (Index k = 0; k < n; ++k) local.emplace(ids[static_cast<std::size_t>(k)], k);

  Packing& pk = out.packing;
  pk.position.resize(n, 3);
  pk.radius.resize(n);
  for (Index k = 0; k < n; ++k) {
    pk.position.row(k) = t.packing.position.row(ids[static_cast<std::size_t>(k)]);
    pk.radius[k] = t.packing.radius[ids[static_cast<std::size_t>(k)]];
  }
  std::vector<std::array<Index, 2>> pairs;
  for (Index k = 0; k < n; ++k) {
    const Index p = ids[static_cast<std::size_t>(k)];
    for (Index q = t.bond_offset[static_cast<std::size_t>(p)];
         q < t.bond_offset[static_cast<std::size_t>(p + 1)]; ++q) {
      const Index b = t.bond_list[static_cast<std::size_t>(q)];
      if (t.packing.pairs(b, 0) != p) continue; // each bond once, from its lower end
      const auto it = local.find(t.packing.pairs(b, 1));
      if (it != local.end()) pairs.push_back({k, it->second});
    }
  }
  pk.pairs.resize(static_cast<Index>(pairs.size()), 2);
  for (std::size_t b = 0; b < pairs.size(); ++b)
    pk.pairs.row(static_cast<Index>(b)) << pairs[b][0], pairs[b][1];

  // On the part's boundary: within (1 + ε) r of one of its boundary faces (the cooker's
  // touch rule against a wall, here against a cut).
  const std::set<Index> in_part(out.elements.begin(), out.elements.end());
  std::vector<std::vector<std::array<Point3, 4>>> faces_of(out.elements.size());
  const int npf = nodes_per_face(mesh.type);
  for (const SubsetFace& f : subset_boundary_faces(mesh, adjacency, out.elements)) {
    const auto at = std::lower_bound(out.elements.begin(), out.elements.end(), f.element);
    const std::array<Index, 4> nodes = element_face(mesh, f.element, f.local_face);
    std::array<Point3, 4> c;
    for (int a = 0; a < npf; ++a)
      c[static_cast<std::size_t>(a)] =
          mesh.nodes.row(nodes[static_cast<std::size_t>(a)]).transpose();
    faces_of[static_cast<std::size_t>(at - out.elements.begin())].push_back(c);
  }
  // A centre near its element's corner can be closest to a boundary face of a neighbour
  // in the part: every boundary face of the part's elements around it counts.
  pk.on_boundary.assign(static_cast<std::size_t>(n), 0);
  const double touch = 1.0 + t.gap_factor;
  for (Index k = 0; k < n; ++k) {
    const Point3 x = pk.position.row(k).transpose();
    const double reach = touch * pk.radius[k];
    const Index e = t.element[static_cast<std::size_t>(ids[static_cast<std::size_t>(k)])];
    std::vector<Index> near{e};
    for (int lf = 0; lf < adjacency.faces_per_element; ++lf) {
      const Index nb = adjacency.across(e, lf);
      if (nb >= 0 && in_part.count(nb)) near.push_back(nb);
    }
    double depth = std::numeric_limits<double>::infinity();
    for (const Index m : near) {
      const auto at = std::lower_bound(out.elements.begin(), out.elements.end(), m);
      for (const auto& c : faces_of[static_cast<std::size_t>(at - out.elements.begin())]) {
        const FaceProjection pr =
            npf == 4 ? project_onto_q4(c, x) : project_onto_t3({c[0], c[1], c[2]}, x);
        depth = std::min(depth, pr.distance);
      }
    }
    bool flagged = depth <= reach;
    // So is a DE bonded in the template into an element across the part's boundary that
    // stays FE and touches its own element (the coupling, which stands in for the bond the
    // cut took, only glues a DE to a face that touches its element: coupling_interface.hpp).
    // Left free, the layer under the cut is soft (docs/remeshing.md, "Parts cut from one
    // packing"); where its rows read the FE field is de.coupling_point (docs/coupling.md).
    const Index p = ids[static_cast<std::size_t>(k)];
    for (Index q = t.bond_offset[static_cast<std::size_t>(p)];
         !flagged && q < t.bond_offset[static_cast<std::size_t>(p + 1)]; ++q) {
      const Index other = t.other_end(t.bond_list[static_cast<std::size_t>(q)], p);
      const Index oe = t.element[static_cast<std::size_t>(other)];
      flagged = !in_part.count(oe) && elements_touch(mesh, e, oe) &&
                (!coupled_across || coupled_across(oe));
    }
    pk.on_boundary[static_cast<std::size_t>(k)] = flagged ? 1 : 0;
  }
  out.report.quality.gap_factor = t.gap_factor;
  out.density = automatic_density(fe_density * out.volume, pk.radius);
  return out;
}

} // namespace fdem
