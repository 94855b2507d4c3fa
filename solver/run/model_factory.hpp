#pragma once
// From a resolved case file to the objects a run is made of: the FE model (mesh from the
// case's generator or Gmsh file, boundary conditions, initial velocity), the DE parameters
// from the calibration cache (the entry keyed by the case's recipe, ν_μ, E and ν), the
// coupled model with the DE side of the conditions, and the remesher's settings. Cross-key
// rules (a threshold required when substituting, a radius when there are DEs, a recipe
// that matches the radius law) are checked here, each as one InputError naming the keys.
#include "solver/model/coupled_model.hpp"
#include "solver/remesh/remesher.hpp"
#include "solver/run/case_file.hpp"

#include <filesystem>
#include <memory>
#include <optional>

namespace fdem {

VolumeMesh build_mesh(const MeshSection& mesh, const std::filesystem::path& case_dir);

// The FE model of the whole body: mesh, boundary conditions, initial velocity. InputError
// for a name used twice among conditions and probes, or a condition that cannot be built.
FemModel make_fe_model(const CaseFile& c, const std::filesystem::path& case_dir);

// What the case's calibration entry gives the DE side.
struct DeCalibration {
  DemParameters parameters;
  double coordination_target = 6.2;  // of the entry's recipe
  double calibrated_gap_factor = 0.; // the entry's bond gap factor ε (negative: none)
};
// None when the case has no DEs (no initial region, no substitution). InputError when a
// key the DEs need is missing, or the cache has no entry that can serve the case.
std::optional<DeCalibration> look_up_calibration(const CaseFile& c,
                                                 const std::filesystem::path& case_dir);

// The coupled model before any DE region exists, with the DE side of the case's conditions.
// The impactor a case declares (solver/model/impactor.hpp).
Impactor impactor_of(const ImpactorSection& s);

std::unique_ptr<CoupledModel> make_coupled_model(const CaseFile& c, FemModel fe,
                                                 const std::optional<DeCalibration>& calibration);

// The remesher's settings and criterion (none unless remesh.enabled).
std::unique_ptr<Remesher> make_remesher(const CaseFile& c,
                                        const std::optional<DeCalibration>& calibration);

} // namespace fdem
