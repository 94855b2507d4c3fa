#include "solver/run/simulation.hpp"

#include "shared/util/error.hpp"
#include "solver/run/model_factory.hpp"

#include <algorithm>

namespace fdem {

namespace {

Vec3 vec(const std::array<double, 3>& a) {
  return Vec3(a[0], a[1], a[2]);
}

// The elements of de.initial_region: all, or those whose centroid lies in the box.
std::vector<Index> initial_elements(const DeSection& d, const VolumeMesh& mesh) {
  std::vector<Index> elements;
  Box3 box;
  box.lo = vec(d.region_lo);
  box.hi = vec(d.region_hi);
  for (Index e = 0; e < mesh.num_elements(); ++e)
    if (d.initial_region == InitialRegion::all || box.contains(element_centroid(mesh, e)))
      elements.push_back(e);
  if (elements.empty())
    throw_input("de.region_lo/region_hi: the box [", box.lo.transpose(), "] - [",
                box.hi.transpose(), "] contains no element centroid");
  return elements;
}

} // namespace

Simulation::Simulation(CaseFile c, std::filesystem::path case_dir) : c_(std::move(c)) {
  FemModel fe_model = make_fe_model(c_, case_dir);
  const std::optional<DeCalibration> calibration = look_up_calibration(c_, case_dir);
  model_ = make_coupled_model(c_, std::move(fe_model), calibration);
  remesher_ = make_remesher(c_, calibration);
  for (const BoundarySection& b : c_.boundary_conditions) condition_names_.push_back(b.name);
  for (const ProbeSection& p : c_.probes) probes_.push_back({p.name, vec(p.point)});

  // The template is made before the run, so that a body too large to pack whole is refused
  // before any output is written.
  if (c_.remesh.coalescence == Coalescence::extend &&
      c_.remesh.packing == PartSource::packing_template &&
      (c_.remesh.enabled || c_.de.initial_region != InitialRegion::none))
    remesher_->make_template(*model_);
  if (c_.de.initial_region != InitialRegion::none)
    remesher_->initial_region(*model_, initial_elements(c_.de, model_->fe().mesh));
  for (const ImpactorSection& s : c_.impactors) model_->add_impactor(impactor_of(s));

  // Conditions that hold nothing in either part are mistakes.
  for (std::size_t k = 0; k < c_.boundary_conditions.size(); ++k) {
    bool fe_holds = false;
    for (const ConstrainedDof& cd : fe().constrained)
      if (cd.condition == static_cast<int>(k) &&
          fe_state().node_active[static_cast<std::size_t>(cd.node)])
        fe_holds = true;
    const bool de_holds = de() && model_->de_condition(k) >= 0;
    if (!fe_holds && !de_holds)
      throw_input("boundary condition '", c_.boundary_conditions[k].name,
                  "': selects no node of an active element and no DE");
  }
  if (!c_.probes.empty() && !coupled())
    throw_input("probes: '", c_.probes.front().name,
                "' needs an FE-DE interface, and this case has none at the start");
}

Simulation::~Simulation() = default;

double Simulation::stable_step() const {
  return c_.time.safety * std::min(dt_fe(), dt_de());
}

void Simulation::save_state(StateArchive& a) const {
  model_->save_state(a);
  remesher_->save_state(a);
}

void Simulation::restore_state(const StateArchive& a) {
  remesher_->restore_state(a, *model_);
  model_->restore_state(a);
}

} // namespace fdem
