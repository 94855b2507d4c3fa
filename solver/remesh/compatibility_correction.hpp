#pragma once
// Compatibility between the coupling and the field transfer (sec. 5.3, eq. 38–46).
//
// After a transfer, a coupled DE's point X* on the FE face moves with the FE field at the
// DE's centre extrapolated by its own rotation, not with the FE field at X*: the two
// differ by the strain times the lever arm (ε d, and ε̇ d for velocities), so the
// coupling starts from an incompatible state. The correction prescribes the coupled DEs'
// translations U_c so that their points X* sit where the FE face is, and moves the other
// dofs U_r (free DEs' translations, every rotation) so that the beam forces stay those of
// the transferred state, eq. 45–46:
//   K_rr U_r = F_r^t − K_rc U_c,   F^t = K U^t   ⇔   ΔU_r = K_rr⁻¹ K_rc (U_c^t − U_c),
// with K the beam network's tangent at the reference configuration (the one the
// calibrator assembles, shared/dem/beam_assembly.hpp). The same operator corrects the
// velocities. DEs outside `movable` (e.g. the old DEs of an extended region) keep their
// state and act as known dofs.
#include "shared/geometry/types.hpp"
#include "solver/dem/beam_set.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace fdem {

struct CompatibilityInput {
  const MatX3d* reference = nullptr;               // (N,3)
  const std::vector<Quat>* orientation0 = nullptr; // orientations at bonding (identity)
  const BeamSet* beams = nullptr;
  std::vector<std::uint8_t> movable; // (N) 1: a DE whose state the correction may change
  std::vector<Index> coupled;        // movable DEs whose translation is prescribed
  MatX3d target_displacement;        // (coupled, 3) U_c
  MatX3d target_velocity;            // (coupled, 3) V_c
};

struct CompatibilityResult {
  bool solved = false;             // false: K_rr singular (a movable cluster tied to nothing)
  double max_change = 0.0;         // largest |ΔU| of a translation (m)
  double max_coupled_change = 0.0; // largest |U_c^t − U_c| (m)
};

// Corrects (N,3) displacement/rotation-vector/velocity/angular-velocity fields in place.
CompatibilityResult correct_compatibility(const CompatibilityInput& in, MatX3d& displacement,
                                          MatX3d& rotation, MatX3d& velocity,
                                          MatX3d& angular_velocity);

} // namespace fdem
