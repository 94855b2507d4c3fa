#pragma once
// A shell prepared for distance queries: unit face normals and the
// angle-weighted pseudonormals of edges and vertices (Bærentzen & Aanæs, "Signed
// distance computation using the angle weighted pseudonormal", IEEE TVCG 11(3),
// 2005). With them the side of a point follows exactly from its closest surface
// point: p is inside iff (p − c)·n(c) < 0, n being the pseudonormal of the
// feature (face, edge or vertex) that holds c. No Embree here.

#include "shared/geometry/types.hpp"
#include "shared/mesh/shell.hpp"

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

namespace fdem::cooker {

// Where on a triangle its closest point to a query lies.
enum class Feature : std::uint8_t { face, vertex0, vertex1, vertex2, edge01, edge12, edge20 };

struct TrianglePoint {
  Vec3 point;       // closest point on the triangle
  double distance2; // squared distance to the query
  Feature feature;
};

// Closest point on triangle (a, b, c) to p, with the feature that holds it
// (Ericson, Real-Time Collision Detection, 2005, sec. 5.1.5).
TrianglePoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

class ShellGeometry {
public:
  // Checks what distance queries rely on and throws InputError naming `what` and
  // the face, edge or vertex at fault: indices in range, finite coordinates,
  // no zero-area face, every edge shared by exactly two faces running it in
  // opposite directions (closed, consistently oriented), non-zero volume. A
  // negative volume (inside-out shell) is turned outward and reported through
  // `reoriented`.
  ShellGeometry(const Shell& shell, std::string_view what, bool* reoriented = nullptr);

  const MatX3d& vertices() const { return vertices_; }
  const MatX3i& triangles() const { return triangles_; }
  Index num_triangles() const { return triangles_.rows(); }
  Vec3 vertex(Index v) const { return vertices_.row(v).transpose(); }
  Vec3 corner(Index t, int k) const { return vertices_.row(triangles_(t, k)).transpose(); }

  double volume() const { return volume_; }
  double area() const { return area_; }
  Box3 bbox() const { return bbox_; }

  TrianglePoint closest_on_triangle(Index t, const Vec3& p) const {
    return closest_point_on_triangle(p, corner(t, 0), corner(t, 1), corner(t, 2));
  }
  // Outward unit pseudonormal of the feature `f` of triangle t.
  const Vec3& pseudonormal(Index t, Feature f) const;
  // A key naming the feature globally: faces, edges and vertices shared between
  // triangles get the same key from each of them.
  std::uint64_t feature_key(Index t, Feature f) const;
  // How many triangles hold the feature (1 for a face, 2 for an edge, the
  // valence for a vertex): the closest point c of a triangle is a local minimum
  // of the distance over the whole surface iff every such triangle reports it.
  int feature_multiplicity(Index t, Feature f) const;

private:
  MatX3d vertices_;
  MatX3i triangles_;
  std::vector<Vec3> face_normal_;
  std::vector<std::array<Vec3, 3>> edge_normal_; // local edge k runs corner k → k+1
  std::vector<std::array<Index, 3>> edge_id_;
  std::vector<Vec3> vertex_normal_;
  std::vector<int> vertex_valence_;
  double volume_ = 0.0;
  double area_ = 0.0;
  Box3 bbox_;
};

} // namespace fdem::cooker
