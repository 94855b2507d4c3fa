#include "shared/mesh/boundary_shell.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace fdem {

namespace {

// A face's nodes sorted ascending; T4 faces pad the fourth slot.
using FaceKey = std::array<Index, 4>;

struct FaceKeyHash {
  std::size_t operator()(const FaceKey& k) const {
    std::size_t h = 0;
    for (Index v : k) // boost::hash_combine's mixing
      h ^= std::hash<Index>{}(v) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    return h;
  }
};

struct EdgeHash {
  std::size_t operator()(const std::pair<Index, Index>& e) const {
    return std::hash<Index>{}(e.first) * 0x9e3779b97f4a7c15ULL ^ std::hash<Index>{}(e.second);
  }
};

FaceKey face_key(const VolumeMesh& mesh, Index e, int face) {
  FaceKey key = element_face(mesh, e, face);
  if (key[3] < 0) key[3] = std::numeric_limits<Index>::max(); // stays last
  std::sort(key.begin(), key.end());
  return key;
}

struct UnionFind {
  std::vector<std::size_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) {
    std::iota(parent.begin(), parent.end(), std::size_t{0});
  }
  std::size_t find(std::size_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(std::size_t a, std::size_t b) { parent[find(a)] = find(b); }
};

// Shell vertices where the triangles do not form a single disc: an edge used by
// more than two triangles, or a vertex whose triangle fan falls apart into
// several pieces (two parts touching at a point).
std::vector<Index> nonmanifold_vertices(const MatX3i& triangles, Index num_vertices) {
  const Index nt = triangles.rows();
  std::vector<char> bad(static_cast<std::size_t>(num_vertices), 0);
  std::unordered_map<std::pair<Index, Index>, int, EdgeHash> edge_uses;
  for (Index t = 0; t < nt; ++t)
    for (int c = 0; c < 3; ++c) {
      const Index a = triangles(t, c), b = triangles(t, (c + 1) % 3);
      ++edge_uses[{std::min(a, b), std::max(a, b)}];
    }
  for (const auto& [edge, uses] : edge_uses)
    if (uses != 2) {
      bad[static_cast<std::size_t>(edge.first)] = 1;
      bad[static_cast<std::size_t>(edge.second)] = 1;
    }

  // Triangles around each vertex (CSR), then union the ones sharing an edge at it.
  std::vector<Index> start(static_cast<std::size_t>(num_vertices + 1), 0);
  for (Index t = 0; t < nt; ++t)
    for (int c = 0; c < 3; ++c) ++start[static_cast<std::size_t>(triangles(t, c) + 1)];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<Index> fan(static_cast<std::size_t>(3 * nt));
  std::vector<Index> fill(start.begin(), start.end() - 1);
  for (Index t = 0; t < nt; ++t)
    for (int c = 0; c < 3; ++c) fan[static_cast<std::size_t>(fill[triangles(t, c)]++)] = t;

  std::vector<std::pair<Index, std::size_t>> spokes; // (other vertex, position in fan)
  for (Index v = 0; v < num_vertices; ++v) {
    const auto begin = static_cast<std::size_t>(start[static_cast<std::size_t>(v)]);
    const auto end = static_cast<std::size_t>(start[static_cast<std::size_t>(v) + 1]);
    if (bad[static_cast<std::size_t>(v)] || end - begin < 2) continue;
    spokes.clear();
    for (std::size_t p = begin; p < end; ++p)
      for (int c = 0; c < 3; ++c) {
        const Index w = triangles(fan[p], c);
        if (w != v) spokes.emplace_back(w, p - begin);
      }
    std::sort(spokes.begin(), spokes.end());
    UnionFind pieces(end - begin);
    for (std::size_t s = 1; s < spokes.size(); ++s)
      if (spokes[s].first == spokes[s - 1].first)
        pieces.unite(spokes[s].second, spokes[s - 1].second);
    for (std::size_t p = 1; p < end - begin; ++p)
      if (pieces.find(p) != pieces.find(0)) {
        bad[static_cast<std::size_t>(v)] = 1;
        break;
      }
  }
  std::vector<Index> out;
  for (Index v = 0; v < num_vertices; ++v)
    if (bad[static_cast<std::size_t>(v)]) out.push_back(v);
  return out;
}

} // namespace

FaceAdjacency build_face_adjacency(const VolumeMesh& mesh, const std::string& what) {
  FaceAdjacency adj;
  adj.faces_per_element = faces_per_element(mesh.type);
  const Index ne = mesh.num_elements();
  adj.neighbour.assign(static_cast<std::size_t>(ne * adj.faces_per_element), -1);
  std::unordered_map<FaceKey, Index, FaceKeyHash> first_owner; // key → e * F + f
  first_owner.reserve(static_cast<std::size_t>(ne * adj.faces_per_element));
  for (Index e = 0; e < ne; ++e)
    for (int f = 0; f < adj.faces_per_element; ++f) {
      const Index slot = e * adj.faces_per_element + f;
      const auto [it, inserted] = first_owner.try_emplace(face_key(mesh, e, f), slot);
      if (inserted) continue;
      const Index other = it->second;
      const Index other_element = other / adj.faces_per_element;
      const Index partner = adj.neighbour[static_cast<std::size_t>(other)];
      if (partner >= 0)
        throw_input(what, ": a face of element ", e, " is also a face of elements ", other_element,
                    " and ", partner, " (a face may be shared by at most two elements)");
      adj.neighbour[static_cast<std::size_t>(other)] = e;
      adj.neighbour[static_cast<std::size_t>(slot)] = other_element;
    }
  return adj;
}

std::vector<SubsetFace> subset_boundary_faces(const VolumeMesh& mesh,
                                              const FaceAdjacency& adjacency,
                                              std::span<const Index> subset) {
  const Index ne = mesh.num_elements();
  FDEM_ASSERT(adjacency.neighbour.size() ==
              static_cast<std::size_t>(ne * faces_per_element(mesh.type)));
  std::vector<char> in_subset(static_cast<std::size_t>(ne), 0);
  for (Index e : subset) {
    if (e < 0 || e >= ne)
      throw_input("element subset: element ", e, " does not exist (allowed 0 to ", ne - 1, ")");
    if (in_subset[static_cast<std::size_t>(e)])
      throw_input("element subset: element ", e, " is listed twice");
    in_subset[static_cast<std::size_t>(e)] = 1;
  }
  std::vector<SubsetFace> faces;
  for (Index e : subset)
    for (int f = 0; f < adjacency.faces_per_element; ++f) {
      const Index other = adjacency.across(e, f);
      if (other >= 0 && in_subset[static_cast<std::size_t>(other)]) continue;
      faces.push_back({e, f, other});
    }
  return faces;
}

BoundaryShell extract_boundary_shell(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                                     std::span<const Index> subset) {
  BoundaryShell out;
  out.faces = subset_boundary_faces(mesh, adjacency, subset);
  const int fn = nodes_per_face(mesh.type);

  for (const SubsetFace& face : out.faces) {
    const auto nodes = element_face(mesh, face.element, face.local_face);
    out.vertex_node.insert(out.vertex_node.end(), nodes.begin(), nodes.begin() + fn);
  }
  std::sort(out.vertex_node.begin(), out.vertex_node.end());
  out.vertex_node.erase(std::unique(out.vertex_node.begin(), out.vertex_node.end()),
                        out.vertex_node.end());
  auto vertex_of = [&](Index node) {
    return static_cast<Index>(
        std::lower_bound(out.vertex_node.begin(), out.vertex_node.end(), node) -
        out.vertex_node.begin());
  };

  const auto nv = static_cast<Index>(out.vertex_node.size());
  out.shell.vertices.resize(nv, 3);
  for (Index v = 0; v < nv; ++v)
    out.shell.vertices.row(v) = mesh.nodes.row(out.vertex_node[static_cast<std::size_t>(v)]);

  const Index triangles_per_face = mesh.type == ElementType::H8 ? 2 : 1;
  out.shell.triangles.resize(static_cast<Index>(out.faces.size()) * triangles_per_face, 3);
  out.triangle_face.reserve(out.faces.size() * static_cast<std::size_t>(triangles_per_face));
  Index t = 0;
  for (std::size_t fi = 0; fi < out.faces.size(); ++fi) {
    const SubsetFace& face = out.faces[fi];
    std::array<Index, 4> v = element_face(mesh, face.element, face.local_face);
    for (int a = 0; a < fn; ++a)
      v[static_cast<std::size_t>(a)] = vertex_of(v[static_cast<std::size_t>(a)]);
    if (mesh.type == ElementType::T4) {
      out.shell.triangles.row(t++) << v[0], v[1], v[2];
    } else {
      // The shorter diagonal gives the better triangles on a warped face; ties
      // (flat rectangles) take 0–2.
      const auto& x = out.shell.vertices;
      const double d02 = (x.row(v[0]) - x.row(v[2])).squaredNorm();
      const double d13 = (x.row(v[1]) - x.row(v[3])).squaredNorm();
      if (d13 < d02 * (1.0 - 1e-12)) {
        out.shell.triangles.row(t++) << v[0], v[1], v[3];
        out.shell.triangles.row(t++) << v[1], v[2], v[3];
      } else {
        out.shell.triangles.row(t++) << v[0], v[1], v[2];
        out.shell.triangles.row(t++) << v[0], v[2], v[3];
      }
    }
    for (Index k = 0; k < triangles_per_face; ++k)
      out.triangle_face.push_back(static_cast<Index>(fi));
  }

  for (Index v : nonmanifold_vertices(out.shell.triangles, nv))
    out.nonmanifold_nodes.push_back(out.vertex_node[static_cast<std::size_t>(v)]);
  return out;
}

BoundaryShell extract_boundary_shell(const VolumeMesh& mesh, std::span<const Index> subset) {
  return extract_boundary_shell(mesh, build_face_adjacency(mesh), subset);
}

} // namespace fdem
