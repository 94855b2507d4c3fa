#pragma once
// Volume meshes of linear hexahedra (H8) or tetrahedra (T4), one type per mesh.
//
// Node ordering follows Gmsh/VTK. H8: nodes 0-3 the bottom face (ζ = -1)
// counter-clockwise seen from +ζ, 4-7 the top face above them, reference
// coordinates (ξ,η,ζ) of node a = (∓1, ∓1, ∓1) as in h8_reference_nodes().
// T4: nodes 0,1,2 counter-clockwise seen from node 3 (positive volume).
// Local faces (h8_faces / t4_faces) are listed with outward orientation.

#include "shared/geometry/types.hpp"

#include <array>
#include <map>
#include <string>
#include <vector>

namespace fdem {

enum class ElementType { H8, T4 };

constexpr int nodes_per_element(ElementType t) {
  return t == ElementType::H8 ? 8 : 4;
}
constexpr int faces_per_element(ElementType t) {
  return t == ElementType::H8 ? 6 : 4;
}
constexpr int nodes_per_face(ElementType t) {
  return t == ElementType::H8 ? 4 : 3;
}
const char* to_string(ElementType t);

// Outward-oriented local faces (counter-clockwise seen from outside).
inline constexpr std::array<std::array<int, 4>, 6> h8_faces{{
    {0, 3, 2, 1}, // ζ = -1
    {4, 5, 6, 7}, // ζ = +1
    {0, 1, 5, 4}, // η = -1
    {1, 2, 6, 5}, // ξ = +1
    {2, 3, 7, 6}, // η = +1
    {3, 0, 4, 7}, // ξ = -1
}};
inline constexpr std::array<std::array<int, 3>, 4> t4_faces{{
    {0, 2, 1},
    {0, 1, 3},
    {1, 2, 3},
    {0, 3, 2},
}};
inline constexpr std::array<std::array<double, 3>, 8> h8_reference_nodes{{
    {-1, -1, -1},
    {1, -1, -1},
    {1, 1, -1},
    {-1, 1, -1},
    {-1, -1, 1},
    {1, -1, 1},
    {1, 1, 1},
    {-1, 1, 1},
}};

struct VolumeMesh {
  ElementType type = ElementType::H8;
  MatX3d nodes;   // (n, 3) reference coordinates
  MatXi elements; // (e, 8) or (e, 4)
  // Named groups (Gmsh physical groups, generator faces such as "xmin").
  std::map<std::string, std::vector<Index>> node_groups;
  std::map<std::string, std::vector<Index>> element_groups;

  Index num_nodes() const { return nodes.rows(); }
  Index num_elements() const { return elements.rows(); }
};

// Signed element volume (exact for T4, 2×2×2 Gauss for H8; the Gauss rule is
// exact for the trilinear H8 map, whose Jacobian determinant is a polynomial of
// degree ≤ 2 in each reference coordinate).
double element_volume(const VolumeMesh& mesh, Index element);
double mesh_volume(const VolumeMesh& mesh);
// Box of all nodes (empty for a mesh without nodes).
Box3 mesh_bbox(const VolumeMesh& mesh);
// Mean of the element's node coordinates.
Point3 element_centroid(const VolumeMesh& mesh, Index element);
// Whether `node` is one of the element's nodes.
bool element_has_node(const VolumeMesh& mesh, Index element, Index node);
// Whether two elements share at least one node (a face, an edge or a corner).
bool elements_touch(const VolumeMesh& mesh, Index a, Index b);

// Mesh node ids of local face `face` of `element`, in the outward order of
// h8_faces / t4_faces; for T4 the fourth entry is -1.
std::array<Index, 4> element_face(const VolumeMesh& mesh, Index element, int face);

// Throws InputError if an index is out of range, an element is degenerate or
// inverted (non-positive volume), or a group names a missing node or element.
// The message starts with `what` (a file name, "generated box") and names the
// element, node or group. Also rejected: an element table whose width does not
// match the type, non-finite coordinates, an element repeating a node, and an
// H8 whose Jacobian determinant is non-positive at a Gauss point (an inverted
// corner can hide behind a positive total volume).
void check_mesh(const VolumeMesh& mesh, const std::string& what);

} // namespace fdem
