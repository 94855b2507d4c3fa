#pragma once
// Where a point lies in a mesh, and the nodal fields there: the inverse isoparametric map
// of one element, point location among a set of elements, interpolation and gradients of
// nodal fields. Used by the FE → DE transfer (sec. 5.1), the junction's relaxed ends and
// the coupling rows' extrapolation.
//
// POINT LOCATION. An R-tree of the candidate elements' bounding boxes gives the elements
// whose box holds the point; for each, in ascending element id, the inverse isoparametric
// map: H8 by Newton on x(ξ) = Σ N_a(ξ) x_a from ξ = 0 (trilinear, converged to 1e-12 of
// the element size or better), T4 exactly by barycentric coordinates. The first element
// that holds the point within 1e-10 in local coordinates wins (on a shared face both
// neighbours give the same interpolated value; the gradient is the first one's).
//
// POINTS OUTSIDE EVERY CANDIDATE. A DE centre can lie outside the replaced elements: by up
// to ~1 % of a radius where the cooker's overlap tolerance lets it, or at a curved (warped
// H8) boundary that the packing's triangulated shell cuts. Such a point takes the nearest
// candidate element — the one whose surface is closest (closest point of each Q4 face by
// Newton, of each T3 face exactly, shared with the coupling's face projection) — and its
// shape functions are evaluated at the local coordinates of that closest point, i.e. at ξ
// clamped onto the reference element. The fields there are then constant extrapolations
// along the normal: first-order accurate in the (tiny) distance, and a rigid motion or a
// uniform gradient still transfers with the gradient of that element.
//
// LOCAL COORDINATES. H8: (ξ, η, ζ) ∈ [−1, 1]³ with the node order of volume_mesh.hpp.
// T4: (λ₁, λ₂, λ₃), the barycentric coordinates of nodes 1–3; N₀ = 1 − λ₁ − λ₂ − λ₃.
// The shape functions are those of solver/fem/shape_functions.hpp.
#include "shared/geometry/types.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "solver/fem/fem_model.hpp"

#include <array>
#include <memory>
#include <span>

namespace fdem {

struct ElementPoint {
  Index element = -1;
  std::array<double, 3> xi{0.0, 0.0, 0.0};
  bool inside = false;   // the point lies in the element (else: its closest point)
  double distance = 0.0; // from the point to the element; 0 when inside
};

// x(ξ) = Σ N_a(ξ) x_a of `element` in the mesh's reference coordinates.
Point3 map_to_reference(const VolumeMesh& mesh, Index element, const std::array<double, 3>& xi);

// Local coordinates of `p` in one element: inside when within 1e-10 of the reference
// element, else the element's closest point (see the top of this file). An H8 Newton
// iteration that does not converge (only possible outside the element, where the trilinear
// map may fold) is treated as outside.
ElementPoint local_coordinates(const VolumeMesh& mesh, Index element, const Point3& p);

// Point location among a fixed set of candidate elements. Keeps a reference to `mesh`:
// the mesh must outlive the locator. InputError for an element id out of range, and on
// locate() when the set is empty.
class ElementLocator {
public:
  ElementLocator(const VolumeMesh& mesh, std::span<const Index> elements);
  ~ElementLocator();
  ElementLocator(ElementLocator&&) noexcept;
  ElementLocator& operator=(ElementLocator&&) noexcept;
  ElementLocator(const ElementLocator&) = delete;
  ElementLocator& operator=(const ElementLocator&) = delete;

  // Thread-safe (const queries of the tree).
  ElementPoint locate(const Point3& p) const;

private:
  struct Tree;
  const VolumeMesh* mesh_;
  std::unique_ptr<Tree> tree_;
};

// One-off convenience: builds a locator for a single query.
ElementPoint locate(const VolumeMesh& mesh, std::span<const Index> elements, const Point3& p);

// Σ N_a(ξ) f_a of a nodal field (n, 3).
Vec3 interpolate(const VolumeMesh& mesh, const MatX3d& field, Index element,
                 const std::array<double, 3>& xi);

// ∇f (entry (i, j) = ∂f_i/∂X_j) of a nodal field (n, 3) at ξ of `element`, with respect to
// the reference coordinates.
Mat3 field_gradient(const VolumeMesh& mesh, const MatX3d& field, Index element,
                    const std::array<double, 3>& xi);
inline Mat3 displacement_gradient(const FemModel& model, const MatX3d& u_field, Index element,
                                  const std::array<double, 3>& xi) {
  return field_gradient(model.mesh, u_field, element, xi);
}

// J = ∂x/∂ξ of `element` at ξ (columns: the derivatives along ξ, η, ζ).
Mat3 reference_jacobian(const VolumeMesh& mesh, Index element, const std::array<double, 3>& xi);

} // namespace fdem
