#pragma once
// DE → DE field transfer when DE regions coalesce in "repack" mode (sec. 5.2):
// the old DE centres, in the reference configuration, are tetrahedralised (CGAL Delaunay),
// every new DE centre is located in a tetrahedron and the old fields are interpolated there
// with the T4 shape functions, i.e. the barycentric coordinates
//   N_i(p) = V_i(p) / Σ_j V_j(p),   V_i = signed volume of the tetrahedron with vertex i
//                                         replaced by p,
// so that a field linear in the reference position is transferred exactly. The paper then
// continues as for an FE → DE transfer (sec. 5.1): the interpolated displacement, half-step
// velocity and rotation become the new DEs' state.
//
// A query outside the convex hull of the old centres, or one that only lands in a flat
// (zero-volume) tetrahedron, takes the value of the nearest old centre instead (weight 1):
// the new region covers the old one only up to the packing's wall layer, so this happens
// for a thin layer of new DEs; num_outside_last() says how many.
//
// Deterministic: the same old centres and queries give the same weights on every run (CGAL
// inserts in a spatial-sort order from a fixed-seed shuffle and walks with a fixed-seed
// generator; the queries are visited in their own fixed spatial-sort order).
// Coincident old centres are inserted once: only the one CGAL keeps is ever named.
#include "shared/geometry/types.hpp"

#include <array>
#include <memory>
#include <vector>

namespace fdem {

class DeInterpolator {
public:
  // old_reference: (N_old, 3) reference positions of the old DE centres, N_old ≥ 1, finite.
  // With fewer than 4 centres or all of them coplanar there is no tetrahedron and every
  // query falls back to the nearest centre.
  explicit DeInterpolator(const MatX3d& old_reference);
  ~DeInterpolator();
  DeInterpolator(DeInterpolator&&) noexcept;
  DeInterpolator& operator=(DeInterpolator&&) noexcept;
  DeInterpolator(const DeInterpolator&) = delete;
  DeInterpolator& operator=(const DeInterpolator&) = delete;

  // Interpolation stencil of one query. Inside: the 4 old DEs of the containing tetrahedron
  // and their T4 shape-function values (≥ 0 up to rounding, sum 1; a query at an old centre
  // gets exactly weight 1 on it). Fallback (inside = false): index[0] is the nearest old
  // centre with weight 1; the other slots repeat it with weight 0, so every slot is a valid
  // old index.
  struct Weights {
    std::array<Index, 4> index;
    std::array<double, 4> weight;
    bool inside;
  };

  // query: (N_new, 3) reference positions, finite. Not safe to call concurrently on one
  // object (it records num_outside_last()).
  std::vector<Weights> weights(const MatX3d& query) const;

  // Number of fallbacks (inside = false) in the last call to weights().
  Index num_outside_last() const { return num_outside_last_; }

  Index num_old() const { return num_old_; }
  // 3 when the old centres span a volume; lower means every query falls back.
  int dimension() const;

private:
  struct Triangulation;
  std::unique_ptr<Triangulation> tri_;
  Index num_old_ = 0;
  mutable Index num_outside_last_ = 0;
};

// (N_new, k) = Σ_a N_a · old_values.row(index_a) for each stencil; old_values is (N_old, k).
Eigen::MatrixXd interpolate(const std::vector<DeInterpolator::Weights>& weights,
                            const Eigen::MatrixXd& old_values);

// Orientations: the old quaternions are mapped to rotation vectors (log, angle in [0, π]),
// interpolated as above and mapped back (exp). This is the small-rotation model of the
// FE → DE transfer (θ = ½ ∇×u, field_transfer.hpp): blending rotation vectors is only meaningful
// while the rotations are far from π (at π the log jumps between θ and −θ) and close to one
// another across a tetrahedron; a field of rotation vectors linear in the reference position
// is then reproduced exactly. Large rigid rotations of a region are not handled correctly.
std::vector<Quat> interpolate_rotations(const std::vector<DeInterpolator::Weights>& weights,
                                        const std::vector<Quat>& old_orientation);

} // namespace fdem
