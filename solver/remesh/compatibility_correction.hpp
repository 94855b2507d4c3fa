#pragma once
// Compatibility between the coupling and the field transfer (sec. 5.3, eq. 38–46).
//
// After a transfer, a coupled DE's point X* on the FE face moves with the FE field at the
// DE's centre extrapolated by its own rotation, not with the FE field at X*: the two
// differ by the strain times the lever arm (ε d, and ε̇ d for velocities), so the
// coupling starts from an incompatible state. The correction prescribes the coupled DEs'
// translations U_c so that their points X* sit where the FE face is, and moves the other
// dofs U_r (free DEs' translations, every rotation) so that the beam forces on them stay
// those of the transferred state, eq. 45–46:
//   K_rr U_r = F_r^t − K_rc U_c,   F^t = K U^t   ⇔   K_rr ΔU_r = −K_rc ΔU_c,
// ΔU_c = U_c − U_c^t the prescribed change, with K the beam network's tangent at the
// reference configuration (the one the calibrator assembles, shared/dem/beam_assembly.hpp).
// The same operator corrects the velocities. DEs outside `movable` (e.g. the old DEs of an
// extended region) keep their state and act as known dofs.
//
// With `hold_coupled_rotations` the coupled DEs' rotations are prescribed too (kept as
// transferred): the targets U_c = u_FE(X*) − θ × d are built with the transferred θ, so a
// rotation the solve changed afterwards would move X* off the face by Δθ × d (1.5–2 µm on
// the Kalthoff case, where the targets are a few µm from the transferred state). With
// `pin_arm` they are solved for instead and the translations follow them, U = U_c − Δθ × d,
// which keeps X* on the face exactly and, relaxed, balances the moment of the beams about
// X* (held, it was not: the coupled DEs then spun up about their points after the event).
// The solved unknowns q map to dof changes through a sparse T (Δ = T q + ΔU_p), and the
// system is Tᵀ K T q = Tᵀ f.
//
// Movable DEs tied to nothing prescribed (a sphere without beams, a cluster bonded only to
// itself) have no equilibrium to keep: a relative diagonal shift of 1e-10 on K_rr gives
// them ΔU = 0 and leaves the others unchanged to that order (without it such a sphere makes
// K_rr singular).
#include "shared/geometry/types.hpp"
#include "solver/dem/beam_set.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace fdem {

struct CompatibilityInput {
  const MatX3d* reference = nullptr;               // (N,3)
  const std::vector<Quat>* orientation0 = nullptr; // orientations at bonding (identity)
  const BeamSet* beams = nullptr;
  std::vector<std::uint8_t> movable;   // (N) 1: a DE whose state the correction may change
  std::vector<std::uint8_t> held;      // (6N: x y z θx θy θz per DE) or empty: dofs of
                                       // movable DEs kept as they are (boundary conditions)
  std::vector<Index> coupled;          // movable DEs whose translation is prescribed
  MatX3d target_displacement;          // (coupled, 3) U_c
  MatX3d target_velocity;              // (coupled, 3) V_c
  bool hold_coupled_rotations = false; // the coupled DEs' rotations are prescribed (kept) too
  // (coupled, 3) or empty: pin each coupled DE at its point instead, the arm d from its
  // centre to the point: its rotation is solved for like a free dof and its translation
  // follows, U = U_c − Δθ × d, so the point stays on the target (the moment of the beams
  // about the point is then balanced or kept, like the forces on the free DEs). Excludes
  // hold_coupled_rotations.
  MatX3d pin_arm;
  // (coupled) or empty (all): which coupled DEs pin_arm pins; the others keep their
  // rotations as with hold_coupled_rotations. A DE pinned with nothing but other pinned DEs
  // around it can turn with them about the line through their points at no cost (two
  // pinned DEs bonded only to each other: a mechanism, and a runaway solve).
  std::vector<std::uint8_t> pinned;
  // (coupled) or empty: the largest |U_c − U_c^t| a target may ask. A coupled DE asked more
  // is not prescribed but solved for like the free ones (counted in `left_free`): its FE
  // face and its place in the transferred state then disagree by more than a correction of
  // small misalignments is for (solver/remesh/correction.hpp).
  std::vector<double> target_reach;
  // Also bring the solved dofs to the network's equilibrium (K_rr ΔU_r = −(K U^t)_r −
  // K_rc ΔU_c for displacements; velocities as without): the non-affine relaxation of the
  // transferred state between the prescribed DEs, done statically at the event.
  bool relax = false;
  // (6N: force and torque per DE) or empty: the forces on the DEs in the given state, which
  // the relaxation balances (beams whose rest state is not the reference, e.g. junction
  // beams, and contacts count as they act); empty: the linear forces −K U of the beams.
  Eigen::VectorXd residual_force;
};

struct CompatibilityResult {
  bool solved = false;             // false: the solve failed (non-finite or runaway values)
  double max_change = 0.0;         // largest |ΔU| of a translation (m)
  double max_coupled_change = 0.0; // largest |U_c^t − U_c| (m) of the prescribed ones
  Index left_free = 0;             // coupled DEs beyond their target_reach
  std::string failure;             // why the solve failed (empty when solved)
};

// Corrects (N,3) displacement/rotation-vector/velocity/angular-velocity fields in place.
CompatibilityResult correct_compatibility(const CompatibilityInput& in, MatX3d& displacement,
                                          MatX3d& rotation, MatX3d& velocity,
                                          MatX3d& angular_velocity);

} // namespace fdem
