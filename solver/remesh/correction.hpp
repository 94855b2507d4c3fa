#pragma once
// The correction stage of an event (sec. 5.3): after the model update, the new DEs (from
// `first_new` on) are moved so the coupled ones sit on the FE faces
// (compatibility_correction.hpp, eq. 38–46). With `relax` they are also brought to the
// static equilibrium of their own beams between the coupled ones — a random lattice left
// in the FE's affine field is stiffer than in its own equilibrium and, relaxed dynamically,
// rang and broke beams (docs/remeshing.md, "Static relaxation of the new part") — and so
// are the old DEs at the junction (an end of a junction beam, or a coupling row that
// changed) and those up to `relax_depth` beams behind them: relaxed alone, the junction
// DEs would load the held DEs behind them instead.
//
// Each coupled DE is pinned at its row's point: its translation puts the point on the FE
// field and its rotation is solved for, so that with the relaxation the moment of its
// beams about the point is balanced too (held at the transferred rotation, coupled DEs
// spun up about their points after the event).
#include "solver/dem/dem_model.hpp"
#include "solver/model/coupled_model.hpp"
#include "solver/model/de_set.hpp"
#include "solver/remesh/compatibility_correction.hpp"

#include <span>
#include <utility>
#include <vector>

namespace fdem {

struct CorrectionSettings {
  bool relax = true;     // remesh.relax_new_des
  Index relax_depth = 4; // remesh.relax_depth
  bool lever_arm = true; // de.lever_arm: targets at the DE's point X*, not its centre
};

// A coupling row before the event: the DE (by its index after the event) and its point.
using CouplingRow = std::pair<Index, Vec3>;

// The DEs the correction may move: the new ones, and with `relax` the old DEs at the
// junction and up to settings.relax_depth intact beams behind them.
std::vector<std::uint8_t> movable_des(Index n, Index first_new, std::span<const Index> junction,
                                      const BeamSet& beams, const CouplingInterface& rows,
                                      std::span<const CouplingRow> old_rows,
                                      std::span<const double> radius,
                                      const CorrectionSettings& settings);

// Per dof (6 per DE) of a movable DE: 1 where a boundary condition prescribes it. The
// relaxation must not move those: the beams would stay strained against the condition.
std::vector<std::uint8_t> held_dofs(const DemModel& de, std::span<const std::uint8_t> movable);

// Clears `movable` for clusters of movable DEs that nothing holds (no coupled DE, no held
// dof, no intact beam to a DE kept as it is: a fragment the crack set free, a sphere
// without beams): they have no equilibrium to find, and the solve ran away on them.
void drop_unanchored(std::vector<std::uint8_t>& movable, std::span<const std::uint8_t> held,
                     const BeamSet& beams, const CouplingInterface& rows);

// The forces and torques (6 per DE) that the intact beams with a movable end exert, junction
// beams (whose rest state is not the reference) included; contacts are left out (the
// tangent has no contact stiffness to balance them with).
Eigen::VectorXd beam_residual(const DemModel& de, const BeamSet& beams,
                              std::span<const std::uint8_t> movable);

// Runs the stage on the model as replace() left it (`installed`: the set it was built
// from). Returns whether it relaxed the junction (then its beams need no rebonding).
bool correct_new_des(CoupledModel& model, const DeSet& installed, Index first_new,
                     std::span<const Index> junction_beams, std::span<const CouplingRow> old_rows,
                     const CorrectionSettings& settings);

} // namespace fdem
