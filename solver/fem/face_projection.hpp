#pragma once
// Closest point of a DE centre on an FE face (sec. 4.2, eq. 24–25): the bilinear Q4 face
// of an H8 element or the flat T3 face of a T4. The shape-function values at the closest
// point are the coefficients of the face's nodes in the coupling constraint.
//
// Q4: x(ξ, η) = Σ_a N_a(ξ, η) x_a, N_a = ¼ (1 + ξ_a ξ)(1 + η_a η) with the corners in the
// face's cyclic order at (ξ_a, η_a) = (−1,−1), (1,−1), (1,1), (−1,1) (q4_shape of
// solver/fem/shape_functions.hpp, as is T3's t3_shape). The closest point
// minimises |x(ξ, η) − p|² over [−1, 1]²: Newton on the stationarity conditions (full
// Hessian, including the twist term of a warped face), steps clamped to the square, then
// the edges if the minimum sits on one. T3: exact, with barycentric coordinates.
#include "shared/geometry/types.hpp"

#include <array>

namespace fdem {

struct FaceProjection {
  Point3 point = Point3::Zero();                   // closest point on the face
  double distance = 0.0;                           // |p − point|
  std::array<double, 2> local{0.0, 0.0};           // (ξ, η) for Q4; (λ₁, λ₂) for T3
  std::array<double, 4> shape{0.0, 0.0, 0.0, 0.0}; // N_a at the point; T3 uses three
  // Whether the unconstrained closest point of the face's surface lies within the face
  // (up to `tolerance` in local coordinates): false when the point was clamped to an edge.
  bool inside = false;
};

FaceProjection project_onto_q4(const std::array<Point3, 4>& corners, const Point3& p,
                               double tolerance = 1e-9);
FaceProjection project_onto_t3(const std::array<Point3, 3>& corners, const Point3& p,
                               double tolerance = 1e-9);

} // namespace fdem
