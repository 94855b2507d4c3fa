#pragma once
// Which DEs are glued to which FE faces (sec. 4.2). The coupling faces of a DE region are
// the faces between an element it replaced and an element that is still FE; faces on the
// mesh's free surface are not coupled. Each DE flagged `on_boundary` by the cooker is
// projected onto the nearest face of the region's boundary (coupling or free, in the
// reference configuration, where the packing was made); it is coupled when that nearest
// face is a coupling face, with the Q4 (H8) or T3 (T4) shape values at its projection
// (face_projection.hpp) as its row of the constraint matrix (eq. 24).
#include "shared/geometry/types.hpp"
#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/volume_mesh.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace fdem {

struct CouplingPoint {
  Index particle = -1;
  Index de_element = -1; // replaced element whose face the DE faces
  int local_face = -1;   // of de_element (h8_faces / t4_faces)
  Index fe_element = -1; // active element across that face
  // The row's FE nodes and coefficients: the face's 4 (Q4) or 3 (T3) nodes in element_face
  // order with the shape values at X*, or, once extrapolated to the DE centre
  // (extrapolate_to_centres, field_transfer.hpp), fe_element's 8 (H8) or 4 (T4) nodes.
  int num_nodes = 4;
  std::array<Index, 8> nodes{-1, -1, -1, -1, -1, -1, -1, -1};
  std::array<double, 8> shape{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  // Where the row reads the FE velocity, in the reference configuration: the projection X*
  // on the face, or the DE centre once extrapolated.
  Point3 point = Point3::Zero();
  Point3 face_point = Point3::Zero(); // the projection X*, in both cases
  double distance = 0.0;              // |X_DE − X*| in the reference configuration
};

struct CouplingInterface {
  std::vector<CouplingPoint> points; // ascending particle ids
  Index coupling_faces = 0;
  Index coupling_faces_without_point = 0;
  Index boundary_particles = 0;  // DEs flagged on_boundary
  Index unmatched_particles = 0; // flagged ones with no region face within reach
};

// `de_elements`: the elements the DE model stands for (any number of regions);
// `element_active`: the FE elements still computed. The DE arrays are the reference
// centres, radii and on_boundary flags of the DE model. A flagged DE looks for faces
// within 2 r of its centre.
//
// InputError (one line) when the interface is not usable: coupling faces exist but no DE
// couples to them, or more than 10 % of the flagged DEs lie on no face of the region
// (the packing does not fill these elements; with `check_unmatched` false this is allowed:
// after a coalescence, DEs flagged at an old region's boundary can be inside the merged one).
//
// `de_element` (optional, per DE, −1 where unknown): the element that holds the DE's
// centre. A DE then only couples to a face that touches that element (shares a node with
// it): a face beyond another element of the region would glue the DE to the FE through
// that element's DEs, and across whatever crack they hold (docs/remeshing.md: on the
// notched plate such a DE was glued across the open crack).
CouplingInterface
find_coupling_interface(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                        std::span<const Index> de_elements,
                        std::span<const std::uint8_t> element_active, const MatX3d& de_reference,
                        const Eigen::VectorXd& de_radius, std::span<const std::uint8_t> on_boundary,
                        bool check_unmatched = true, std::span<const Index> de_element = {});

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
// Where a coupling row reads the FE field (de.coupling_point), and its fraction for
// extrapolate_to_centres: face 0, midpoint 0.5, centre 1.
enum class CouplingPointRule { face, midpoint, centre };
double coupling_point_fraction(CouplingPointRule rule);
// The rule named "face", "midpoint" or "centre"; InputError otherwise.
CouplingPointRule coupling_point_rule(const std::string& name);

} // namespace fdem
