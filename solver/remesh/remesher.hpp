#pragma once
// The remesher (sec. 3, 5): asks the substitution criterion which elements to replace and
// runs one event per region, in stages with typed inputs and outputs (docs/architecture.md):
//
//   criterion   SubstitutionCriterion::elements_meeting          (substitution.hpp)
//   selection   select_regions, extend_pieces, plan_event         (substitution.hpp,
//   event_plan.hpp) filler      fill_from_template | fill_with_cooker             (filler.hpp)
//   transfer    transfer_fields, match_momentum, new_des          (transfer.hpp)
//   junction    template_junction | gap_junction, fe_relaxed_ends (junction.hpp)
//   model       CoupledModel::replace                             (solver/model)
//   correction  correct_new_des, corrected_junction_rests         (correction.hpp, junction.hpp)
//   record      EventRecord                                       (event_record.hpp)
//
// It owns what persists between events: the criterion, the packing template, the packing
// seed, the region counter and the event books. A region the filler cannot pack is grown
// by one element layer at a time and tried again (up to four extra layers).
#include "solver/model/coupled_model.hpp"
#include "solver/remesh/correction.hpp"
#include "solver/remesh/event_plan.hpp"
#include "solver/remesh/event_record.hpp"
#include "solver/remesh/filler.hpp"
#include "solver/remesh/packing_template.hpp"
#include "solver/remesh/substitution.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace fdem {

class StateArchive;

// How new parts are packed: the calibration recipe's radius law and coordination, and the
// bond gap rule of extensions.
struct PackingSettings {
  std::string radius_distribution = "uniform";
  double radius_mean = 0.0, radius_spread = 0.25;
  std::uint64_t seed = 1;            // the template's, and the first per-region packing's
  double coordination_target = 6.2;  // of the calibration recipe
  bool calibrated_bond_rule = true;  // de.bond_rule calibrated (else coordination)
  double calibrated_gap_factor = 0.; // ε of the calibration entry
  double fe_density = 0.0;           // the DEs get the mass of the FE volume they replace
};

// The cooker's configuration for packings with these settings and seed.
CookConfig cook_config_of(const PackingSettings& packing, std::uint64_t seed);

// What packing DEs with these settings costs, for the run's memory estimate before anything
// is packed (solver/run/memory_estimate.hpp): spheres per m³ of body and cook()'s peak bytes
// per sphere (cooker/resource_guard.hpp), and whether the on-demand template of `mesh` in
// tiles of `tile_size` (0: automatic_tile_size) is one tile. InputError for a radius law
// the cooker refuses.
struct PackingCost {
  double spheres_per_volume = 0.0;
  double bytes_per_sphere = 0.0;
  bool one_tile = false;
};
PackingCost packing_cost(const PackingSettings& packing, const VolumeMesh& mesh, double tile_size);

struct RemeshSettings {
  Coalescence coalescence = Coalescence::extend;
  PartSource source = PartSource::packing_template;
  // The template packed tile by tile where events need it (else the whole mesh at once),
  // in tiles of this edge (0: automatic_tile_size).
  bool template_on_demand = true;
  double template_tile_size = 0.0;
  int grow_layers = 0;
  Index max_events = 1000;
  bool compatibility_correction = true;
  CorrectionSettings correction;
  PackingSettings packing;
};

class Remesher {
public:
  // criterion: none when the case does not substitute during the run (only its initial
  // region, if any, is made by the remesher).
  Remesher(RemeshSettings settings, std::optional<SubstitutionCriterion> criterion);

  // The packing template (with PartSource::packing_template), made before the run: on
  // demand, its tiles (nothing packed yet); else one packing of the whole mesh, so a body
  // too large to pack whole is refused before any output is written. InputError when the
  // mesh cannot be packed whole.
  void make_template(CoupledModel& model);
  const PackingTemplate* packing_template() const { return template_ ? &*template_ : nullptr; }

  // The DE region a case declares at the start: its errors are the case's (InputError).
  EventRecord initial_region(CoupledModel& model, const std::vector<Index>& elements);
  // Every event the criterion asks for now (up to 16 rounds, max_events in all).
  std::vector<EventRecord> apply(CoupledModel& model, double dt);
  // One event on these elements now (they must form one region, with the DE regions it
  // touches), whatever the criterion says: for tests and scripted substitutions.
  EventRecord substitute_now(CoupledModel& model, std::span<const Index> elements, double dt);

  double pack_seconds() const { return pack_seconds_; }
  Index num_events() const { return num_events_; }
  const std::vector<double>& event_times() const { return event_times_; }
  double worst_energy_jump() const { return worst_energy_jump_; }

  // Template spheres packed so far.
  Index template_des_packed() const { return template_ ? template_->size() : 0; }

  void save_state(StateArchive& archive) const;
  // Packs the template's tiles again in the order saved (bitwise the same spheres), and
  // points the model at them; before the model restores its DEs.
  void restore_state(const StateArchive& archive, CoupledModel& model);

private:
  // The plan's region (one face-connected part or several pieces) as events.
  std::vector<EventRecord> substitute_plan(CoupledModel& model, const RegionPlan& plan, double dt,
                                           bool stop_at_unpackable_piece);
  // The stages of one event on one packable part.
  EventRecord substitute(CoupledModel& model, const std::vector<Index>& new_elements,
                         const std::vector<Index>& merged_regions, double dt, bool initial);
  Filling fill(CoupledModel& model, const EventPlan& plan, const DeSet& old, bool initial);
  // The junction stage: its beams appended to `all` with their rest states; their ids.
  std::vector<Index> add_junction(const CoupledModel& model, const EventPlan& plan,
                                  const Filling& filling, std::span<const Index> element_region,
                                  Index region, Index first_new, DeSet& all) const;
  CookConfig cook_config(std::uint64_t seed) const;

  RemeshSettings s_;
  std::optional<SubstitutionCriterion> criterion_;
  std::optional<PackingTemplate> template_;
  std::uint64_t pack_seed_ = 1;
  double bond_gap_factor_ = 0.0; // ε of the region packings so far (largest)
  Index next_region_ = 0;
  double pack_seconds_ = 0.0;
  Index num_events_ = 0;
  std::vector<double> event_times_;
  double worst_energy_jump_ = 0.0;
};

} // namespace fdem
