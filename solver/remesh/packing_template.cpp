#include "solver/remesh/packing_template.hpp"

#include "shared/util/error.hpp"
#include "solver/dem/dem_model.hpp"
#include "solver/fem/face_projection.hpp"
#include "solver/remesh/field_transfer.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <numeric>
#include <set>
#include <unordered_map>

namespace fdem {

PackingTemplate make_packing_template(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                                      const CookConfig& cook_config) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Index> all(static_cast<std::size_t>(mesh.num_elements()));
  std::iota(all.begin(), all.end(), Index(0));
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
  const Index n = t.packing.num_particles();

  // Every centre lies inside the shell, so inside (or, to round-off, on) an element.
  const ElementLocator locator(mesh, all);
  t.element.resize(static_cast<std::size_t>(n));
#pragma omp parallel for schedule(dynamic, 256)
  for (Index p = 0; p < n; ++p)
    t.element[static_cast<std::size_t>(p)] =
        locator.locate(t.packing.position.row(p).transpose()).element;

  const Index ne = mesh.num_elements();
  t.element_offset.assign(static_cast<std::size_t>(ne + 1), 0);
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
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return t;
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
