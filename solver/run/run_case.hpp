#pragma once
// `solver run`: one case file → results.h5, results.xdmf, summary.json
// (docs/results_format.md).
// The time loop drives FE only, DE only, or both coupled (solver/coupling), with one
// global step dt = safety × min(dt_FE, dt_DE).
//
// History rows record, at the current time t^{n+1}: energies (FE + DE; the FE part's
// energies and reactions are those the central difference knows at t^n, one step behind,
// see solver/fem/central_difference.hpp), one reaction per boundary condition (FE nodes
// + DEs it holds), the coupling work (FE side + DE side: zero up to round-off when the
// interface is fixed), `interface_gap` = (max over coupled DEs of |u_FE(X*) − u_DE(X*)|,
// max |u_FE(X*)|) where u_DE(X*) is the displacement of the DE's material point at its
// projection X*, and per probe the two sides' displacements at the coupled point X*
// nearest the probe (the paper's X*_M and X*_m, Figure 15).
#include "solver/run/case_file.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace fdem {

struct RunOptions {
  std::filesystem::path case_file;
  std::filesystem::path output;
  std::vector<std::string> overrides; // --set path=value
  bool progress = true;
  int threads = 0; // > 0: exactly; 0: automatic (1 for small runs, else the idle cores)
  // Simulated time between checkpoints (<output>/checkpoint.h5, solver/run/checkpoint.hpp);
  // 0: none. The last state is checkpointed too.
  double checkpoint_every = 0.0;
  // Continue the run whose checkpoint is in `output` (or `resume_from` if set): the case
  // comes from the checkpoint; case_file and overrides are not used.
  bool resume = false;
  std::filesystem::path resume_from;
  // Replace a checkpoint of another case in `output` (run), or results of another case
  // than the checkpoint's (resume), instead of refusing (solver/run/output_dir.hpp).
  bool overwrite = false;
};

struct RunSummary {
  Index steps = 0;
  double dt = 0.0;
  double wall_seconds = 0.0;
  double energy_balance_error = 0.0;
  Index n_fe = 0, n_de = 0, n_beams = 0, n_beams_broken = 0;
  Index n_events = 0;
  double worst_energy_jump = 0.0;
};

// InputError for a bad case (file:line for case-file problems, the section and name for
// the rest), RuntimeError for a failure during the run; results are written only by a
// run that finishes. A run diverges (RuntimeError "divergence at step ...", naming the
// worst node, element and DE) when an energy is not finite, when the mechanical energy
// exceeds 10 times what went in (initial energy and the magnitudes of external and
// coupling work), when an FE element inverts (checked every 50 steps) or when the DE
// model's own stability check fires; it then leaves <output>/last_good.h5, a checkpoint
// of the state at most 100 steps earlier.
RunSummary run_case(const RunOptions& options);

// The resolved case (defaults filled, overrides applied) as YAML, for `solver check`.
std::string resolve_case(const std::filesystem::path& case_file,
                         const std::vector<std::string>& overrides);

// Markdown reference of every case-file key (docs/case_file.md).
std::string case_file_reference();

} // namespace fdem
