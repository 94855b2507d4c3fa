#pragma once
// Surface loads on the free faces of the FE mesh, and a body force.
//
// A traction t(τ) = t̂ s(τ) or a pressure p(τ) acts on the faces whose nodes a selector
// takes all of, and which no other element shares (the mesh's free surface). Each face
// gets its consistent nodal forces f_a = ∫ N_a t dA at a load scale of 1, with N_a the
// face's shape functions: 2×2 Gauss points on a bilinear quadrilateral (H8 faces), the
// exact A/3 on a linear triangle (T4 faces). A pressure acts along −n dA of the reference
// face, a fixed direction (no follower load): f_a = −p ∫ N_a (x_ξ × x_η) dξ dη, exact for
// any bilinear face, flat or warped. A traction's f_a is exact on flat faces (|x_ξ × x_η|
// is then bilinear).
//
// The forces act only while the face's element is active. When it is substituted, the
// coupled model hands the face's resultant to the DEs at the face
// (solver/model/coupled_model.hpp), so the resultant a load applies does not change
// through an event. Their work enters the FE external work like every f_ext
// (central_difference.hpp).
//
// The body force b (per unit mass) acts as m_i b on each active node, with the lumped
// nodal mass of the active elements, and as m_p b on each DE.

#include "shared/geometry/types.hpp"
#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "solver/common/time_function.hpp"
#include "solver/fem/node_selector.hpp"

#include <array>
#include <string>
#include <vector>

namespace fdem {

struct LoadedFace {
  Index element = -1;
  int local_face = -1;
  std::array<Index, 4> nodes{-1, -1, -1, -1}; // outward order; the fourth is −1 on a T4
  int num_nodes = 0;
  std::array<Vec3, 4> force{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  Vec3 resultant = Vec3::Zero(); // Σ f_a at scale 1
  Vec3 centroid = Vec3::Zero();  // mean of the nodes (reference)
  Vec3 normal = Vec3::Zero();    // outward unit normal (of the area vector)
  double area = 0.0;
};

struct SurfaceLoad {
  enum class Kind { traction, pressure };
  std::string name;
  Kind kind = Kind::traction;
  Vec3 traction = Vec3::Zero();                     // traction: Pa at scale 1
  TimeFunction scale = TimeFunction::constant(1.0); // traction: a factor; pressure: p [Pa]
  std::vector<LoadedFace> faces;                    // resolved by resolve_surface_load

  // Σ of the faces' resultants at scale 1 over the faces `take` accepts.
  template <class Take>
  Vec3 resultant_if(Take&& take) const {
    Vec3 r = Vec3::Zero();
    for (const LoadedFace& f : faces)
      if (take(f)) r += f.resultant;
    return r;
  }
};

// Fills `load.faces`: the free faces of `mesh` whose nodes `selector` all takes, with their
// nodal forces at scale 1. InputError naming `load.name` when there is none, or for a
// traction of zero.
void resolve_surface_load(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                          const NodeSelector& selector, SurfaceLoad& load);

// Consistent nodal forces of one face under a unit traction `t` (pressure: t unused, p = 1).
LoadedFace loaded_face(const VolumeMesh& mesh, Index element, int local_face,
                       SurfaceLoad::Kind kind, const Vec3& t);

} // namespace fdem
