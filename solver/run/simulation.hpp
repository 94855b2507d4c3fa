#pragma once
// One run of a case: the coupled model (solver/model/coupled_model.hpp) and the remesher
// that substitutes DE regions for FE elements in it (solver/remesh/remesher.hpp), made from
// a resolved case file by the model factory (model_factory.hpp). The time loop
// (run_case.cpp) steps it, asks it for events, frames, history rows and checkpoints.
#include "solver/model/coupled_model.hpp"
#include "solver/output/model_output.hpp"
#include "solver/remesh/remesher.hpp"
#include "solver/run/case_file.hpp"

#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace fdem {

class StateArchive;

class Simulation {
public:
  // Builds the FE model, the remesher, the packing template when the case uses one, and the
  // initial DE region if any. InputError for a case that cannot run (naming the keys).
  Simulation(CaseFile c, std::filesystem::path case_dir);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const CaseFile& config() const { return c_; }
  const CoupledModel& model() const { return *model_; }
  const Remesher& remesher() const { return *remesher_; }

  const FemModel& fe() const { return model_->fe(); }
  const FemState& fe_state() const { return model_->fe_state(); }
  const DemModel* de() const { return model_->de(); }
  Index fe_active() const { return model_->fe_active(); }
  bool coupled() const { return model_->coupled(); }
  const LagrangeCoupling& coupling() const { return model_->coupling(); }
  const std::vector<Index>& element_region() const { return model_->element_region(); }
  const std::vector<Index>& de_region_of_particles() const { return model_->de_region(); }
  const std::vector<Index>& de_template_ids() const { return model_->de_template_ids(); }
  const PackingTemplate* packing_template() const { return remesher_->packing_template(); }

  double stable_step() const; // time.safety × min(dt_FE, dt_DE)
  double dt_fe() const { return model_->dt_fe(); }
  double dt_de() const { return model_->dt_de(); }

  // Before the first step (and after an event): coupling forces at the current time.
  void start(double dt) { model_->start(dt); }
  void step(double dt) { model_->step(dt); }
  double time() const { return model_->time(); }

  // The events the criterion asks for now, run.
  std::vector<EventRecord> remesh_if_needed(double dt) { return remesher_->apply(*model_, dt); }
  // One event on these elements now, whatever the criterion says (tests, scripted events).
  EventRecord substitute_now(std::span<const Index> elements, double dt) {
    return remesher_->substitute_now(*model_, elements, dt);
  }

  EnergyBudget budget() const { return model_->budget(); }
  double mechanical_energy_now() const { return model_->mechanical_energy_now(); }
  FrameData frame() const { return frame_of(*model_); }
  HistoryRow history_row() const { return history_row_of(*model_, condition_names_, probes_); }

  double pack_seconds() const { return remesher_->pack_seconds(); }
  Index template_des_packed() const { return remesher_->template_des_packed(); }
  double coupling_seconds() const { return model_->coupling_seconds(); }
  Index num_events() const { return remesher_->num_events(); }
  const std::vector<double>& event_times() const { return remesher_->event_times(); }
  double worst_energy_jump() const { return remesher_->worst_energy_jump(); }

  // Checkpoints (checkpoint.hpp): the model's and the remesher's state under "sim/". A
  // Simulation built from the same case and then restored continues bitwise as the saved
  // one would have (between steps only). InputError if the archive does not fit the case.
  void save_state(StateArchive& archive) const;
  void restore_state(const StateArchive& archive);

private:
  CaseFile c_;
  std::unique_ptr<CoupledModel> model_;
  std::unique_ptr<Remesher> remesher_;
  std::vector<std::string> condition_names_;
  std::vector<ProbePoint> probes_;
};

} // namespace fdem
