#pragma once
// The boundary of a subset of a volume mesh's elements as a closed triangulated
// shell: what the cooker fills when a group of finite elements is replaced by
// discrete elements (the paper's sec. 3).
//
// A face of a subset element belongs to the boundary when no other element of
// the subset shares it. Such a face is either a free surface of the whole mesh
// or a face shared with an element outside the subset; the latter are the faces
// through which the new DE region will be coupled to the remaining FE (sec. 4).
// Faces are matched by their sorted node ids (conforming meshes).

#include "shared/mesh/shell.hpp"
#include "shared/mesh/volume_mesh.hpp"

#include <span>
#include <vector>

namespace fdem {

// Element-to-element adjacency through faces, built once per mesh and reused
// for every subset (O(elements) to build).
struct FaceAdjacency {
  int faces_per_element = 0;
  // neighbour[e * faces_per_element + f]: the element across local face f of
  // element e (h8_faces / t4_faces numbering), or -1 on the mesh's boundary.
  std::vector<Index> neighbour;

  Index across(Index element, int local_face) const {
    return neighbour[static_cast<std::size_t>(element * faces_per_element + local_face)];
  }
};

// Throws InputError (naming `what` and the elements) when a face is shared by
// more than two elements: the mesh is not a manifold volume.
FaceAdjacency build_face_adjacency(const VolumeMesh& mesh, const std::string& what = "mesh");

// One boundary face of an element subset.
struct SubsetFace {
  Index element = -1;         // element of the subset
  int local_face = -1;        // index into h8_faces / t4_faces
  Index outside_element = -1; // element outside the subset across the face; -1: free surface

  bool is_free_surface() const { return outside_element < 0; }
};

// The boundary faces of `subset` in subset order, then local face order. Subset
// ids out of range or repeated → InputError.
std::vector<SubsetFace> subset_boundary_faces(const VolumeMesh& mesh,
                                              const FaceAdjacency& adjacency,
                                              std::span<const Index> subset);

struct BoundaryShell {
  // Outward triangles over compactly numbered vertices. T4 faces give one
  // triangle, H8 faces two (split along the shorter diagonal).
  Shell shell;
  std::vector<Index> vertex_node;   // (V) mesh node of each shell vertex, ascending
  std::vector<SubsetFace> faces;    // as subset_boundary_faces
  std::vector<Index> triangle_face; // (T) index into faces of the face each triangle comes from
  // Mesh nodes where the shell is not a 2-manifold: on an edge used by more than
  // two triangles, or where two parts of the subset touch at a single vertex.
  // Ascending; empty when the shell is a closed 2-manifold (always closed: each
  // edge is used an even number of times). A subset whose elements touch only
  // along an edge or at a corner gives such nodes; the caller grows the subset
  // (or splits it) before packing.
  std::vector<Index> nonmanifold_nodes;

  bool manifold() const { return nonmanifold_nodes.empty(); }
  Index triangle_element(Index t) const { return face_of(t).element; }
  int triangle_local_face(Index t) const { return face_of(t).local_face; }
  const SubsetFace& face_of(Index t) const {
    return faces[static_cast<std::size_t>(triangle_face[static_cast<std::size_t>(t)])];
  }
};

// The boundary of `subset` as a shell with the maps above. An empty subset gives
// an empty shell. Disconnected subsets give one closed component per part.
BoundaryShell extract_boundary_shell(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                                     std::span<const Index> subset);
// Convenience: builds the adjacency first (prefer the overload above when
// extracting several subsets of one mesh).
BoundaryShell extract_boundary_shell(const VolumeMesh& mesh, std::span<const Index> subset);

} // namespace fdem
