#pragma once
// The state of one run: the FE mesh for the whole body, the FE part still computed, one
// DE model for all DE regions (disconnected ones included), the coupling between them,
// and the bookkeeping that survives remeshing events (energy of retired DE models,
// events). run_case.cpp drives it; the substitution is Simulation::substitute().
//
// An event (sec. 3, 5), given the new elements and the regions they merge with:
//   extend  pack the new elements (cooker, reference configuration); old DEs keep their
//           state and broken beams; pairs facing the junction are bonded, smallest gap
//           first, up to the beam density of a plane inside the packings
//           (junction_bonds); new DE fields come from the FE (field_transfer.hpp);
//   repack  pack the merged region anew; DEs inside old regions take the old DE fields
//           through a Delaunay tetrahedralisation of the old centres (de_interpolation),
//           the others the FE fields; the old crack is lost (the paper's way).
// Then: a uniform velocity correction so the new DEs carry exactly the momentum of what
// they replace; the compatibility correction of sec. 5.3 (optional); the replaced
// elements are removed; a new DE model is built (beams rest in the reference
// configuration, so transferred displacements load them); the interface is found and L
// refactorised; the coupling forces are solved for the current state.
#include "solver/coupling/coupled_step.hpp"
#include "solver/output/results_writer.hpp"
#include "solver/remesh/packing_template.hpp"
#include "solver/remesh/region_packing.hpp"
#include "solver/run/case_file.hpp"

#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace fdem {

class SubstitutionCriterion;
class StateArchive;

struct EnergyBudget {
  double kinetic = 0, elastic = 0, dissipated = 0, external = 0, coupling = 0;
  double residual = 0; // of the current models since their start, plus the retired ones'
  double total() const { return kinetic + elastic; }
};

class Simulation {
public:
  // Parses nothing: the case is resolved already. Builds the FE model, the initial DE
  // region if any, its coupling.
  Simulation(CaseFile c, std::filesystem::path case_dir);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const CaseFile& config() const { return c_; }
  const FemModel& fe() const { return fe_; }
  const FemState& fe_state() const { return fs_; }
  const DemModel* de() const { return de_.get(); }
  Index fe_active() const { return fe_active_; }
  bool coupled() const { return de_ && fe_active_ > 0; }
  const LagrangeCoupling& coupling() const { return coupling_; }
  // Per FE element: the DE region id standing for it, or −1.
  const std::vector<Index>& element_region() const { return element_region_; }

  double stable_step() const; // safety × min(dt_FE, dt_DE)
  double dt_fe() const;
  double dt_de() const;

  // Before the first step (and after an event): coupling forces at the current time.
  void start(double dt);
  void step(double dt);
  double time() const { return time_; }

  // Elements meeting the substitution criterion grouped into regions; empty if none.
  // Runs an event per region plan and returns the events' records (time, counts, timings).
  std::vector<EventRecord> remesh_if_needed(double dt);
  // One event on these elements now (they must form one region, with the DE regions it
  // touches), whatever the criterion says: for tests and scripted substitutions.
  EventRecord substitute_now(std::span<const Index> elements, double dt);
  const std::vector<Index>& de_region_of_particles() const { return de_region_; }
  // remesh.packing template: the packing parts are cut from (null before the first event),
  // and each DE's id in it (−1: packed on its own).
  const PackingTemplate* packing_template() const { return template_ ? &*template_ : nullptr; }
  const std::vector<Index>& de_template_ids() const { return de_template_; }

  // Energies of the whole run. The coupling work is split out of the external work (FE
  // side tracked to t^{n+1}, the FE's own books to t^n: one step of coupling power apart).
  EnergyBudget budget() const;
  FrameData frame() const;
  // History row without time (filled by the caller): energies, reactions, series.
  HistoryRow history_row() const;

  double pack_seconds() const { return pack_seconds_; }
  double coupling_seconds() const { return coupling_seconds_; }
  Index num_events() const { return num_events_; }
  const std::vector<double>& event_times() const { return event_times_; }
  double worst_energy_jump() const { return worst_energy_jump_; }

  // Checkpoints (solver/run/checkpoint.hpp): the whole evolving state under "sim/". A
  // Simulation built from the same case and then restored continues bitwise as the saved
  // one would have (between steps only). InputError if the archive does not fit the case.
  void save_state(StateArchive& archive) const;
  void restore_state(const StateArchive& archive);

private:
  // A beam relaxed elsewhere than at its ends' reference positions and identity
  // orientations: a junction beam of the extend mode, relaxed where the FE field put its
  // old end (see substitute()).
  struct BeamRest {
    Index beam = 0;
    Vec3 x_i, x_j;
    Quat q_i, q_j;
  };
  struct DeArrays {
    MatX3d reference, position, velocity, angular_velocity;
    Eigen::VectorXd radius, density;
    std::vector<std::uint8_t> on_boundary;
    std::vector<Quat> orientation;
    MatX2i pairs;
    std::vector<std::uint8_t> broken;
    std::vector<Index> region;      // per DE
    std::vector<Index> template_id; // per DE: its id in the packing template, or −1
    std::vector<BeamRest> rest;     // ascending beam
  };
  DeArrays current_de() const;
  void install_de(const DeArrays& a, bool strict_interface); // install_model + install_coupling
  void install_model(const DeArrays& a);
  void install_coupling(const DeArrays& a, bool strict_interface);
  EventRecord substitute(const std::vector<Index>& new_elements,
                         const std::vector<Index>& merged_regions, double dt, bool initial);
  CookConfig cook_config(std::uint64_t seed) const;
  void make_template(); // remesh.packing template
  // Moves the DEs from first_new on so the coupled ones sit on the FE faces (sec. 5.3),
  // keeping the forces of the beams on them except the junction beams'; with
  // remesh.relax_new_des, relaxes them, the old DEs at the junction (an end of a junction
  // beam, or a coupling row that `old_rows`, the rows before the event, does not have) and
  // the old DEs up to remesh.relax_depth beams from those to the equilibrium of all their
  // beams instead.
  // Returns whether it relaxed the junction (then its beams need no rebonding).
  bool correct_new_des(const DeArrays& installed, Index first_new,
                       std::span<const Index> junction_beams,
                       const std::vector<std::pair<Index, Vec3>>& old_rows);

  CaseFile c_;
  std::filesystem::path case_dir_;
  FemModel fe_;
  FemState fs_;
  FaceAdjacency adjacency_;
  Index fe_active_ = 0;
  DemParameters de_params_;
  double coordination_target_ = 6.2;   // of the calibration recipe
  double calibrated_gap_factor_ = 0.0; // ε of the calibration entry (extensions, de.bond_rule)
  double bond_gap_factor_ = 0.0;       // ε of the region packings so far (largest), for extensions
  std::unique_ptr<SubstitutionCriterion> criterion_;
  std::unique_ptr<DemModel> de_;
  std::vector<Index> de_bc_index_; // per case BC: index in the DEM, or −1
  std::vector<Index> de_region_;   // per DE
  std::vector<Index> de_template_; // per DE: template id or −1
  // remesh.packing template: one packing of the whole mesh, made at the first event.
  std::optional<PackingTemplate> template_;
  std::vector<BeamRest> beam_rest_; // of the installed model
  std::vector<Index> element_region_;
  Index next_region_ = 0;
  LagrangeCoupling coupling_;
  CouplingWork work_;
  double time_ = 0.0;
  // Energy of DE models retired by events (their dissipation and work stay in the budget).
  double retired_dissipated_ = 0.0, retired_external_ = 0.0, retired_coupling_ = 0.0,
         retired_residual_ = 0.0;
  double pack_seconds_ = 0.0, coupling_seconds_ = 0.0;
  Index num_events_ = 0;
  std::vector<double> event_times_;
  double worst_energy_jump_ = 0.0;
  std::uint64_t pack_seed_ = 1;
  double fe_density_ = 0.0;
};

} // namespace fdem
