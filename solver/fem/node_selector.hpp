#pragma once
// Which nodes a boundary condition, load or initial condition acts on: a named
// node group of the mesh, or a geometric selector (box, plane) evaluated on the
// reference coordinates.

#include "shared/geometry/types.hpp"
#include "shared/mesh/volume_mesh.hpp"

#include <string>
#include <vector>

namespace fdem {

struct NodeSelector {
  enum class Kind { all, group, box, plane };

  Kind kind = Kind::all;
  std::string group;             // group
  Box3 box;                      // box, closed
  Point3 point = Point3::Zero(); // plane: a point on it
  Vec3 normal = Vec3::UnitX();   // plane: its normal (any length > 0)
  double tolerance = 0.0;        // box, plane; 0 = 1e-9 × mesh bounding-box diagonal

  static NodeSelector all_nodes();
  static NodeSelector named(std::string group);
  static NodeSelector in_box(const Box3& box, double tolerance = 0.0);
  static NodeSelector on_plane(const Point3& point, const Vec3& normal, double tolerance = 0.0);

  std::string describe() const;
};

// Sorted node indices selected on `mesh`. Throws InputError naming `context`
// (e.g. "boundary condition 'clamp'") for a group the mesh does not have (the
// message lists the groups it has), a zero plane normal, or an empty selection.
std::vector<Index> select_nodes(const VolumeMesh& mesh, const NodeSelector& selector,
                                const std::string& context);

} // namespace fdem
