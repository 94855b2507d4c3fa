#pragma once
// FE → DE field transfer at a substitution (paper sec. 5.1, eq. 26–27).
//
// Each new DE sits at its reference position X_d (the packing is made in the mesh's
// reference frame). It takes the fields of the element that contains X_d:
//   u_d = Σ_a N_a(ξ_d) u_a                      eq. 26
//   v_d = Σ_a N_a(ξ_d) v_a^n                    the FE full-step velocity: our DEM stores
//                                               full-step velocities between steps (eq. 27
//                                               builds the half-step one from U^n − U^{n−1})
//   θ_d = ½ ∇×u = axial(∇u)(ξ_d),  q_d = exp(θ_d)
//   ω_d = ½ ∇×v = axial(∇v)(ξ_d)
// The infinitesimal rotation keeps the ½ that the paper's eq. 31 and 35–37 drop (there a
// rigid rotation would come out doubled). ∇u = Σ_a u_a ⊗ (J⁻ᵀ ∂N_a/∂ξ) at ξ_d.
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
#include "solver/coupling/coupling_interface.hpp"
#include "solver/fem/fem_model.hpp"

#include <array>
#include <memory>
#include <span>
#include <string>
#include <vector>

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

struct TransferredFields {
  MatX3d displacement;           // (N, 3) u, eq. 26
  MatX3d velocity;               // (N, 3) v^n
  std::vector<Quat> orientation; // exp(θ), θ = ½ ∇×u
  MatX3d angular_velocity;       // (N, 3) ω = ½ ∇×v
  std::vector<Index> element;    // containing (or nearest) element per point
  Index outside = 0;             // points outside every candidate element
  double max_outside_distance = 0.0;
};

// Fields at `points` (N, 3, reference positions) from the state's u and v, using only
// `elements` (the replaced set). InputError for wrong field sizes, an element id out of
// range, or points with no candidate element.
TransferredFields transfer_from_fe(const FemModel& model, const FemState& state,
                                   std::span<const Index> elements, const MatX3d& points);

// Moves every row of `iface` from its face point X* towards its DE centre X_p (reference
// positions `de_reference`), to X° = X* + fraction (X_p − X*): the row then reads the FE
// velocity of fe_element extrapolated to first order from X*,
//   v(X°) ≈ Σ_a (N_a(ξ*) + ∇N_a(ξ*)·(X° − X*)) v_a   over all of fe_element's nodes,
// and the lever arm that LagrangeCoupling takes from the point is X° − X_p. Exact for any
// linear field (rigid motions and uniform strains, H8 and T4). fraction 1 (the centre): the
// DE follows the FE strain over the whole slab between face and centre; 0.5 (the solver's
// default): the row is first-order exact in that slab's compliance (docs/coupling.md).
// InputError if fraction is outside [0, 1], a row's fe_element is out of range or its
// particle has no reference position.
void extrapolate_to_centres(const VolumeMesh& mesh, CouplingInterface& iface,
                            const MatX3d& de_reference, double fraction = 1.0);
// The fraction of de.coupling_point: face 0, midpoint 0.5, centre 1; InputError otherwise.
double coupling_point_fraction(const std::string& point);

} // namespace fdem
