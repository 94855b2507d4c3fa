#pragma once
// The coupled FE + DE model of a run (sec. 2–4): the FE model of the whole body with the
// state of its still-computed part, one DE model for all DE regions (disconnected ones
// included) with the DeSet data it was built from, the region map (which DE region stands
// for each replaced element), the Lagrange coupling between the two and the energy ledger
// that survives remeshing events.
//
// CALL ORDER of a topology change (in the manner of deal.II's prepare → execute → setup):
// the remesher (solver/remesh/remesher.hpp) reads the model through its const accessors,
// builds the new DeSet, then calls replace() — the one place where the topology changes:
// the replaced elements are deactivated keeping the nodes' vⁿ, the DE model is rebuilt
// from the new set (the old model's energy books are retired into the ledger), its
// boundary conditions are selected anew, the interface is found and the coupling
// operator factorised (lagrange_coupling.hpp). After replace() only the state may be edited
// (set_de_state, rebond_beams: the compatibility correction of sec. 5.3), then start() solves the
// coupling forces for the current state. Nothing else changes elements, DEs or beams.
#include "shared/mesh/boundary_shell.hpp"
#include "solver/coupling/coupled_step.hpp"
#include "solver/dem/dem_model.hpp"
#include "solver/fem/fem_model.hpp"
#include "solver/model/de_set.hpp"
#include "solver/model/impactor.hpp"

#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace fdem {

class StateArchive;

struct EnergyBudget {
  double kinetic = 0, elastic = 0, dissipated = 0, external = 0, coupling = 0;
  double residual = 0; // of the current models since their start, plus the retired ones'
  double total() const { return kinetic + elastic; }
};

// The DE side of the boundary conditions: for a DE set's reference positions and radii,
// per condition of the case (in order), the condition holding its DEs, or none.
using DeConditionFactory = std::function<std::vector<std::optional<KinematicBC>>(
    const MatX3d& reference, const Eigen::VectorXd& radius)>;

struct CouplingSettings {
  // Where a row reads the FE field, from the face point (0) to the DE centre (1):
  // docs/coupling.md, "Where a row reads the FE field".
  double point_fraction = 0.5;
  bool lever_arm = true; // rows on the DE's material point X* (v + ω × d), eq. 24 with d
};

class CoupledModel {
public:
  CoupledModel(FemModel fe, DemParameters de_parameters, DeConditionFactory de_conditions,
               CouplingSettings coupling);
  ~CoupledModel();
  CoupledModel(const CoupledModel&) = delete;
  CoupledModel& operator=(const CoupledModel&) = delete;

  const FemModel& fe() const { return fe_; }
  const FemState& fe_state() const { return fs_; }
  const FaceAdjacency& adjacency() const { return adjacency_; }
  Index fe_active() const { return fe_active_; }
  const DemModel* de() const { return de_.get(); }
  bool coupled() const { return de_ && fe_active_ > 0; }
  const LagrangeCoupling& coupling() const { return coupling_; }
  const DemParameters& de_parameters() const { return de_params_; }
  // Per FE element: the DE region standing for it, or −1.
  const std::vector<Index>& element_region() const { return element_region_; }
  // Per DE: its region, its packing-template id (−1: packed on its own).
  const std::vector<Index>& de_region() const { return de_region_; }
  const std::vector<Index>& de_template_ids() const { return de_template_; }
  const std::vector<BeamRest>& beam_rest() const { return beam_rest_; }
  // Per case boundary condition: its index in the DE model, or −1.
  Index de_condition(std::size_t k) const { return de_bc_index_[k]; }
  // The force surface load k (fe().surface_loads) applies now: its FE faces whose elements
  // are active and the DEs that took over the others.
  Vec3 load_resultant(std::size_t k) const;

  // Rigid impactors (impactor.hpp), stepped with the parts. InputError for a shape out of
  // range or an impactor that starts inside the body (an FE node or a DE within it).
  void add_impactor(Impactor impactor);
  const std::vector<Impactor>& impactors() const { return impactors_; }
  double time() const { return time_; }

  double dt_fe() const; // ∞ without an FE part
  // ∞ without DEs. Examined in full for the first DEs, then after each replace() only
  // around the DEs it added (DemModel::critical_time_step(first_new)), the smaller of that
  // and the step before: a step of the whole network per event cost as much as the
  // coupled steps between events.
  double dt_de() const;

  // Coupling forces at the current time (before the first step, after a topology change).
  void start(double dt);
  void step(double dt);

  // The DEs as data (density from the masses, m = ρ 4/3 π r³).
  DeSet de_set() const;
  // ½ Σ m v² + ½ u·f_int of the active FE part as it is now (f_int recomputed).
  double fe_mechanical_energy();
  // K + E of the whole model from its state as it is now, without recomputing forces: at
  // the start of a run, before the FE's own books hold anything (they are kept from the
  // first step on), this is the energy an initial velocity puts in.
  double mechanical_energy_now() const;
  // Energies of the whole run. The coupling work is split out of the external work (FE
  // side tracked to t^{n+1}, the FE's own books to t^n: one step of coupling power apart).
  EnergyBudget budget() const;

  // The one topology change (see the top of this file). `removed`: FE elements replaced
  // now; `element_region`: the region map after the event; `des`: every DE of the model
  // after it, those from `first_new` on new (des.size(): none). Returns the seconds spent
  // rebuilding the DE model and the coupling. `initial`: the DE region a case declares at
  // the start (every DE flagged for coupling must find a face; not counted as an event).
  double replace(std::span<const Index> removed, std::vector<Index> element_region,
                 const DeSet& des, Index first_new, bool initial);
  Index num_replacements() const { return replacements_; } // events, the initial region aside
  // State edits between replace() and start(): DE configuration and velocities, and new
  // rest states for beams (each rebonded; the rest list takes them).
  void set_de_state(const MatX3d& position, const std::vector<Quat>& orientation,
                    const MatX3d& velocity, const MatX3d& angular_velocity);
  void rebond_beams(std::span<const BeamRest> rests);

  // The packing template's element of each of its DEs, so the coupling finds the element
  // holding a template DE without a search. The span must outlive the model (the remesher
  // owns the template).
  void use_template_elements(std::span<const Index> element_of_template_de);

  double coupling_seconds() const { return coupling_seconds_; }

  // Checkpoints under "sim/": FE state, region map, DE set and model, the coupling's last
  // forces, the energy ledger. A model built from the same case and restored continues
  // bitwise as the saved one would have (between steps). InputError when the archive does
  // not fit the case.
  void save_state(StateArchive& archive) const;
  void restore_state(const StateArchive& archive);

private:
  void install_de(const DeSet& des);
  void install_de_loads(const DeSet& des);
  void install_state_forces();
  Vec3 force_on_impactor(const Impactor& impactor) const; // −Σ of the parts' contact forces, anew
  void install_coupling(const DeSet& des, bool strict_interface);

  FemModel fe_;
  FemState fs_;
  FaceAdjacency adjacency_;
  Index fe_active_ = 0;
  DemParameters de_params_;
  DeConditionFactory de_conditions_;
  std::vector<Index> de_load_index_; // per surface load: its load in the DE model, or −1
  std::vector<Impactor> impactors_;
  CouplingSettings coupling_settings_;
  std::unique_ptr<DemModel> de_;
  std::vector<Index> de_bc_index_;
  std::vector<Index> de_region_, de_template_;
  std::vector<BeamRest> beam_rest_;
  std::vector<Index> element_region_;
  std::span<const Index> template_element_;
  LagrangeCoupling coupling_;
  CouplingWork work_;
  double time_ = 0.0;
  // Energy of DE models retired by events (their dissipation and work stay in the budget).
  double retired_dissipated_ = 0.0, retired_external_ = 0.0, retired_coupling_ = 0.0,
         retired_residual_ = 0.0;
  Index replacements_ = 0;
  double coupling_seconds_ = 0.0;
  // The DE stable step, and the first DE added since it was last examined (−1: none).
  mutable double dt_de_ = std::numeric_limits<double>::infinity();
  mutable Index dt_de_from_ = -1;
};

} // namespace fdem
