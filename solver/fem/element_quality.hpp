#pragma once
// Inverted elements: the solver's kinematics are linear (small strain), so nothing in the
// element kernels notices when the deformed shape folds over. A fold means the run has lost
// its meaning (a divergence, or loads far beyond the model), so the divergence guard
// (solver/run/run_case.cpp) checks the deformed Jacobian: the smallest det J(X + u) over the
// element's Gauss points is <= 0 for an inverted element.
#include "solver/fem/fem_model.hpp"

namespace fdem {

struct WorstElement {
  Index element = -1;          // −1 when no element is active
  double jacobian_ratio = 0.0; // min det J(X+u) / min det J(X) over its Gauss points
};

// The active element with the smallest ratio (NaN counts as smallest).
WorstElement worst_element(const FemModel& model, const FemState& state);

} // namespace fdem
