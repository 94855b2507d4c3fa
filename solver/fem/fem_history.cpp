#include "solver/fem/fem_history.hpp"

namespace fdem {

void FemHistory::record(const FemModel& model, const FemState& state) {
  if (state.step == 0) return;
  if (reaction_names.empty() && !model.conditions.empty()) {
    for (const auto& bc : model.conditions) reaction_names.push_back(bc.name);
    reaction.resize(model.conditions.size());
  }
  const FemEnergy& e = state.energy;
  time.push_back(e.time);
  kinetic.push_back(e.kinetic);
  strain.push_back(e.strain);
  external_work.push_back(e.external_work);
  removed.push_back(e.removed);
  initial.push_back(e.initial);
  for (std::size_t k = 0; k < reaction.size(); ++k) reaction[k].push_back(state.reaction[k]);
}

} // namespace fdem
