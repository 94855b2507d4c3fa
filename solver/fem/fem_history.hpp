#pragma once
// Energy and reaction-force histories of the FE part, one record per step,
// in the layout of the results file's /history (docs/results_format.md). A record
// describes state.energy.time, one step behind the state (central_difference.hpp).

#include "solver/fem/fem_model.hpp"

#include <string>
#include <vector>

namespace fdem {

struct FemHistory {
  std::vector<double> time;
  std::vector<double> kinetic, strain, external_work, removed, initial;
  std::vector<std::string> reaction_names; // model.conditions order
  std::vector<std::vector<Vec3>> reaction; // [condition][record]

  // Appends the energies and reactions of the last step; nothing before the
  // first step (there is no record yet).
  void record(const FemModel& model, const FemState& state);
  std::size_t size() const { return time.size(); }
};

} // namespace fdem
