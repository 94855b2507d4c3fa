#pragma once
// Checkpoints of the FE state: every evolving member of a FemState under a prefix of a
// StateArchive (solver/common/state_archive.hpp). The model (mesh, material, conditions)
// comes from the case, so only the state is stored; a state restored into one made from
// the same model continues bitwise as the saved one would have.
#include "solver/fem/fem_model.hpp"

#include <string>

namespace fdem {

class StateArchive;

void save_state(const FemState& state, StateArchive& archive, const std::string& prefix);
// `state` must come from the same model (its sizes are checked against the archive's):
// InputError when they differ.
void restore_state(const StateArchive& archive, const std::string& prefix, FemState& state);

} // namespace fdem
