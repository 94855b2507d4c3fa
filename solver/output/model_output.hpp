#pragma once
// What the results files show of a coupled model (solver/model/coupled_model.hpp): a frame
// (the active FE part compactly numbered, the DEs, the beams) and a history row (energies,
// reactions, series), built from the model through its const accessors only.
//
// History rows record, at the model's time: energies (FE + DE; the FE part's energies and
// reactions are those the central difference knows at tⁿ, one step behind, see
// solver/fem/central_difference.hpp), one reaction per boundary condition (FE nodes + DEs
// it holds), the coupling work (FE side + DE side: zero up to round-off when the interface
// is fixed), `energy_residual`, `fe_de_counts` (active elements, DEs, broken beams),
// `interface_gap` = (max over coupled DEs of |u_FE(X*) − u_DE(X*)|, max |u_FE(X*)|) where
// u_DE(X*) is the displacement of the DE's material point at its projection X*, and per
// probe the two sides' displacements at the coupled point X* nearest the probe (the
// paper's X*_M and X*_m, Figure 15).
#include "solver/model/coupled_model.hpp"
#include "solver/output/results_writer.hpp"

#include <span>
#include <string>

namespace fdem {

struct ProbePoint {
  std::string name;
  Vec3 point = Vec3::Zero();
};

FrameData frame_of(const CoupledModel& model);

// condition_names: one per boundary condition of the case, in order.
HistoryRow history_row_of(const CoupledModel& model, std::span<const std::string> condition_names,
                          std::span<const ProbePoint> probes);

} // namespace fdem
