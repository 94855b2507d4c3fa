#include "solver/dem/failure_criterion.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <cmath>

namespace fdem {

double max_tensile_stress(const BeamLoad& load) {
  return load.axial_force / load.area +
         std::max(load.moment_i, load.moment_j) * load.radius / load.inertia;
}

FailureCriterion FailureCriterion::axial_strain(double max_strain) {
  if (!(max_strain > 0.0) || !std::isfinite(max_strain))
    throw_input("failure criterion axial_strain: threshold ", max_strain,
                " is not allowed (a strain > 0, e.g. 0.01 as in eq. 47)");
  return {Kind::axial_strain, max_strain};
}

FailureCriterion FailureCriterion::beam_stress(double max_stress) {
  if (!(max_stress > 0.0) || !std::isfinite(max_stress))
    throw_input("failure criterion beam_stress: threshold ", max_stress,
                " Pa is not allowed (a tensile stress > 0)");
  return {Kind::beam_stress, max_stress};
}

std::vector<std::string> FailureCriterion::names() {
  return {"none", "axial_strain", "beam_stress"};
}

FailureCriterion FailureCriterion::from_name(std::string_view name, double threshold) {
  if (name == "none") return none();
  if (name == "axial_strain") return axial_strain(threshold);
  if (name == "beam_stress") return beam_stress(threshold);
  throw_input("unknown beam failure criterion '", name,
              "' (allowed: none, axial_strain, beam_stress)");
}

std::string FailureCriterion::name() const {
  switch (kind_) {
  case Kind::axial_strain:
    return "axial_strain";
  case Kind::beam_stress:
    return "beam_stress";
  case Kind::none:
    break;
  }
  return "none";
}

std::string FailureCriterion::describe() const {
  switch (kind_) {
  case Kind::axial_strain:
    return cat("axial_strain: (l - l0)/l0 > ", threshold_);
  case Kind::beam_stress:
    return cat("beam_stress: N/S + max|M| r_b/I > ", threshold_, " Pa");
  case Kind::none:
    break;
  }
  return "none: beams never break";
}

} // namespace fdem
