#pragma once
// A bonded discrete element domain integrated in time (paper sec. 2.1 and 2.2.2): spheres
// joined by cohesive Euler–Bernoulli beams (shared/dem/beam_kernel.hpp, eq. 10) that break
// under a failure law (eq. 47/49 by default), contact between unbonded spheres, boundary
// conditions, local damping, and a full energy budget.
//
// TIME INTEGRATION (eq. 1–7), per step Δt, velocity form of the central difference:
//   v^{n+½} = v^n + Δt/2 a^n,  x^{n+1} = x^n + Δt v^{n+½}                      (3–5)
//   ω^{n+½} = ω^n + Δt/2 T^n/I, q^{n+1} = exp(Δt ω^{n+½}) q^n, renormalised     (spheres)
//   forces at t^{n+1} (beams, breakage, contacts, loads)                       (6)
//   v^{n+1} = v^{n+½} + Δt/2 a^{n+1},  ω^{n+1} likewise                         (7)
// Velocity-dependent forces (contact damping, friction, local damping) use v^{n+½}.
// Prescribed components follow their functions exactly: a displacement u(t) puts
// x_c^{n+1} = x0_c + u(t^{n+1}), a velocity V(t) uses v_c^{n+½} = V(t^{n+½}).
//
// LOCAL DAMPING (Cundall's non-viscous damping, for quasi-static work): per free dof,
// f_d = −α |f| sign(v), α in [0, 1); it does not change static equilibria.
//
// ENERGIES, every step: kinetic (translational ½ m v², rotational ½ I ω²), beam elastic,
// contact elastic, dissipated, external work. Dissipated: breakage — the elastic energy a
// beam held when it broke, plus the half step of work (Δt/2 f·v^{n+½}) its force no longer
// does because it drops to zero within the step; damping and contact — trapezoidal work of
// the dissipative forces over each step with v^{n+½}. External work: loads — trapezoidal;
// kinematic conditions — the work their reactions do (kinetic energy change of the
// prescribed dofs minus the work of the other forces on them). With these definitions
// K + E + D − W is constant up to the O(Δt²) error of the central-difference scheme.
//
// PARALLELISM (OpenMP) without races and bitwise identical for any thread count: beam and
// contact forces go to per-beam and per-pair buffers, then each particle gathers its own in
// a fixed (ascending) order; sums of energies are over fixed-size blocks added in block order.
//
// STABILITY: critical_time_step() bounds the highest eigenfrequency of the linearised
// system — beams at their reference state, a contact spring on every bonded pair (where crack
// faces form) and on every unbonded pair within contact range, stiffened by 1/(√(1+ζ²) − ζ)²
// for the dashpot, Hertz springs linearised at an overlap of 1 % of R* — with the block
// Gershgorin theorem on M^{-½} K M^{-½}, 6×6 blocks per DE: a guaranteed-stable step for the
// undamped bonded system, an estimate for contacts (whose stiffness depends on the
// overlap for Hertz). A step whose mechanical energy exceeds 10× everything
// that went in (initial energy, external work, and the one-step kinetic offset Δt²f²/(8m)
// of the applied loads) throws RuntimeError: the run is unstable.

#include "shared/dem/beam_kernel.hpp"
#include "shared/io/packing.hpp"
#include "solver/dem/beam_set.hpp"
#include "solver/dem/boundary_conditions.hpp"
#include "solver/dem/contact_detection.hpp"
#include "solver/dem/contact_law.hpp"
#include "solver/dem/failure_criterion.hpp"
#include "solver/dem/particle_state.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace fdem {

class StateArchive;

struct DemParameters {
  double density = 0.0;       // ρ of the spheres (kg/m³), > 0; m = ρ 4/3 π r³
  BeamMaterial beam;          // E_μ, ν_μ, r_μ
  FailureCriterion failure;   // default: beams never break
  double local_damping = 0.0; // Cundall α in [0, 1)
  bool contact = true;        // contact between spheres not joined by an intact beam
  // Linear law with stiffness 0 means "the mean axial stiffness E S/l of the beams": crack
  // faces then push back about as stiffly as the bonds they replace.
  ContactLaw contact_law;
  double contact_skin = 0.0; // Verlet skin (m); 0 → 0.25 × mean radius
};

struct DemEnergies {
  double kinetic_translational = 0.0;
  double kinetic_rotational = 0.0;
  double beam_elastic = 0.0;
  double contact_elastic = 0.0;
  double dissipated_breakage = 0.0; // energy taken by breaking beams (see above)
  double dissipated_damping = 0.0;  // local (Cundall) damping
  double dissipated_contact = 0.0;  // contact dashpot, clamp and friction
  double work_loads = 0.0;          // applied forces and torques
  double work_boundary = 0.0;       // reactions of kinematic conditions (and velocity resets)
  double work_coupling = 0.0;       // interface forces of an FE–DE coupling (solver/coupling)

  double kinetic() const { return kinetic_translational + kinetic_rotational; }
  double elastic() const { return beam_elastic + contact_elastic; }
  double dissipated() const {
    return dissipated_breakage + dissipated_damping + dissipated_contact;
  }
  double external_work() const { return work_loads + work_boundary + work_coupling; }
  // Conserved: K + E + D − W.
  double total() const { return kinetic() + elastic() + dissipated() - external_work(); }
};

// m_total / Σ 4/3 π r³: the density that gives the spheres a chosen total mass (the
// paper's "automatic" density).
double automatic_density(double total_mass, const Eigen::VectorXd& radius);

class DemModel {
public:
  // Builds the DEs (identity orientations, at rest) and bonds every pair of the packing.
  // Throws InputError with the particle or bond id for bad input.
  DemModel(const Packing& packing, const DemParameters& parameters);
  // `grown_from`: a model this one extends (see extends()), whose beams are then not
  // bonded again (make_beams); the result is the same.
  DemModel(const MatX3d& position, const Eigen::VectorXd& radius, const MatX2i& pairs,
           const DemParameters& parameters, std::vector<std::uint8_t> on_boundary = {},
           const DemModel* grown_from = nullptr);

  // Whether this model's first particles are `previous`'s (same reference positions and
  // radii), its first beams are previous's, no other beam joins two of those particles,
  // and the beam material is the same: a DE set grown by a remeshing event.
  bool extends(const DemModel& previous) const;

  Index num_particles() const { return state_.size(); }
  Index num_beams() const { return beams_.size(); }
  Index num_broken_beams() const { return num_broken_; }
  Index num_contacts() const { return num_contacts_; } // touching pairs, last evaluation
  Index num_contact_candidates() const { return candidates_.size(); }

  const ParticleState& particles() const { return state_; }
  const BeamSet& beams() const { return beams_; }
  const std::vector<std::uint8_t>& on_boundary() const { return on_boundary_; }
  const DemParameters& parameters() const { return params_; }
  const ContactModel& contact_model() const { return contact_model_; }

  // ---- boundary conditions (indices into the model's lists) ----
  // A dof may be prescribed by one condition only (InputError otherwise).
  Index add_boundary_condition(KinematicBC bc);
  Index add_load(LoadBC load);
  // Forces that depend on the state (contact with a rigid impactor, solver/model/impactor.hpp):
  // called at every force evaluation with the particles' state, it fills the particles it
  // pushes and their forces. Their work counts with the loads'.
  using StateForce = std::function<void(const ParticleState&, std::vector<Index>& particles,
                                        std::vector<Vec3>& forces)>;
  void set_state_force(StateForce f);
  const std::vector<KinematicBC>& boundary_conditions() const { return bcs_; }
  const std::vector<LoadBC>& loads() const { return loads_; }
  // Total reaction force the condition applies to its particles (prescribed components),
  // at the last step: m a − f summed over its dofs.
  Vec3 reaction(Index bc) const { return bc_reaction_[bc]; }
  double boundary_work(Index bc) const { return bc_work_[bc]; }

  // ---- velocity fields (initial conditions; later calls count the kinetic energy they add
  // as boundary work) ----
  void set_velocity(const std::vector<Index>& set, const Vec3& v);
  void set_angular_velocity(const std::vector<Index>& set, const Vec3& omega);
  // v = v0 + ω × (x − centre) and spin ω: a rigid-body motion.
  void set_rigid_velocity(const std::vector<Index>& set, const Vec3& v0, const Vec3& omega,
                          const Vec3& centre);
  void set_velocity_field(const std::vector<Index>& set,
                          const std::function<Vec3(const Vec3& x)>& field);

  // Places the DEs (e.g. a field transferred from the FE part, field_transfer.hpp) before the first
  // step; the beams keep their bonding state, so this loads them. Throws InputError for
  // wrong sizes and RuntimeError once stepping has started.
  void set_configuration(const MatX3d& position, const std::vector<Quat>& orientation);
  // Per-particle density (DEs packed at different times each get the density that gives
  // them the mass of what they replace); before the first step only.
  void set_densities(const Eigen::VectorXd& density);
  // The time the model starts at (before its first step; default 0): the time its
  // conditions' and loads' functions are read at. A model built at an event starts at the
  // event's time.
  void set_time(double t);
  // Every particle's velocity and angular velocity at once, (N,3) each (a state transferred
  // from another discretisation); like the other setters, once running the kinetic energy
  // change counts as boundary work.
  void set_velocities(const MatX3d& velocity, const MatX3d& angular_velocity);

  // Bonds beam b anew with its ends relaxed at (x_i, q_i) and (x_j, q_j) instead of the
  // particles' reference positions and identity orientations (a beam across a junction of
  // two DE regions, relaxed where the FE field puts its ends); before the first step only
  // (RuntimeError after), InputError for b out of range or a non-finite configuration.
  void rebond_beam(Index b, const Vec3& x_i, const Quat& q_i, const Vec3& x_j, const Quat& q_j);

  // Breaks beam b now (pre-cracks); its elastic energy counts as dissipated.
  void break_beam(Index b);

  // Starts the contact candidates from those of `previous` when this model extends it.
  // Then only pairs with an added particle are searched (extend_contact_candidates), and the forces
  // come out as a full search gives them, the list being a superset of the pairs that touch.
  // Otherwise it does nothing and the first force evaluation searches every pair. Call it once the
  // added particles are placed (set_configuration), before the first step.
  void continue_contact_candidates(const DemModel& previous);

  // ---- time integration ----
  // The stable step of the rows of the DEs from `first_new` on and of every DE that shares
  // a beam or an unbonded contact candidate with one of them (all rows for 0): after new
  // DEs join a network whose step is known, the other rows hold the pairs they held, so the
  // smaller of the two steps is the step of the whole (solver/model/coupled_model.hpp).
  double critical_time_step(Index first_new = 0) const;
  void step(double dt); // begin_step(dt) then end_step()
  // A coupled step (solver/coupling) goes begin_step(dt): kick, drift and forces at
  // t^{n+1}, leaving v^{n+½} in particles().velocity; then add_coupling_force() for the
  // interface forces at t^{n+1}; then end_step(): second kick. prepare() computes the
  // forces at the start (idempotent) so coupling forces can be added before the first step.
  // Coupling forces act like loads over the half steps around t^{n+1} and their work is
  // DemEnergies::work_coupling (trapezoidal, like the loads).
  void prepare();
  void begin_step(double dt);
  void add_coupling_force(Index p, const Vec3& f, const Vec3& torque = Vec3::Zero());
  void end_step();
  // Whether translation component c (or the rotation) of particle p follows a kinematic
  // condition (its inertia then does not take part in a coupling constraint).
  bool translation_prescribed(Index p, int c) const { return (mask_[p] >> c) & 1u; }
  bool rotation_prescribed(Index p) const { return (mask_[p] >> 3) & 1u; }
  double time() const { return time_; }
  Index step_count() const { return steps_; }
  const DemEnergies& energies() const { return energies_; }
  // K + E + D − W now minus its value at the start.
  double energy_balance_residual() const { return energies_.total() - total_at_start_; }

  // Forces and energies at the current configuration (step() calls it; exposed for tests
  // and for couplings that need forces without advancing).
  void compute_forces();

  Vec3 linear_momentum() const;
  // Σ x × m v + I ω about `origin`.
  Vec3 angular_momentum(const Vec3& origin = Vec3::Zero()) const;
  // The response of beam b at the current configuration (zero if broken).
  BeamResponse beam_response(Index b) const;

  // Checkpoints (solver/common/state_archive.hpp): every member that evolves in time, under
  // the name prefix. restore_state() takes a model built the same way (particles, beams,
  // conditions), between steps, and continues bitwise as the saved one would; InputError
  // if the sizes differ.
  void save_state(StateArchive& archive, const std::string& prefix) const;
  void restore_state(const StateArchive& archive, const std::string& prefix);

private:
  struct PrescribedDof {
    Index particle = 0;
    int component = 0;
    Index bc = 0;
    double v_start = 0.0; // v^n
    double pending = 0.0; // −(½ m v_n² + work of other forces so far) in this step
  };

  void initialize();
  void apply_prescribed_half(double dt);
  void finish_prescribed(double dt, double& kinetic_prescribed, double& contact_dissipation);
  double load_power_half(double t, double half_dt) const;
  double coupling_power_half(double half_dt) const;
  template <FailureCriterion::Kind kind>
  void beam_pass();
  template <bool kDamped, bool kContact>
  void first_half(double dt);
  template <bool kDamped, bool kContact>
  void second_half(double dt);
  void contact_pass();
  // Pairs within r_i + r_j + skin now: those with a flagged end (a search of their
  // neighbourhoods), or all (the contact law's list while it is valid, else a search).
  ContactPairs pairs_within_skin(std::span<const std::uint8_t> flagged) const;
  ContactPairs all_pairs_within_skin() const;
  void gather_beams();
  void update_rotation_matrices();
  void change_velocities(const std::vector<Index>& set, const std::function<void()>& change);

  DemParameters params_;
  ParticleState state_;
  BeamSet beams_;
  std::vector<std::uint8_t> on_boundary_;
  ContactModel contact_model_;
  double skin_ = 0.0;
  double axial_stiffness_sum_ = 0.0; // Σ E S/l of the beams as bonded, before any rebond

  std::vector<Mat3> rotation_;            // R(q) per particle, refreshed each drift
  MatX3d damping_force_, damping_torque_; // Cundall forces at the current time
  MatX3d contact_dissipative_force_, contact_dissipative_torque_;
  Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor> beam_out_;     // F_i, T_i, T_j
  Eigen::Matrix<double, Eigen::Dynamic, 12, Eigen::RowMajor> contact_out_; // F_i, Fd_i, T_i, T_j
  std::vector<std::uint8_t> contact_touching_; // row k of contact_out_ holds a force
  ContactCandidates candidates_;
  std::vector<double> block_a_, block_b_, block_c_; // per-block partial sums
  std::vector<Index> block_count_;

  std::vector<KinematicBC> bcs_;
  std::vector<LoadBC> loads_;
  StateForce state_force_;
  std::vector<Index> state_force_particles_; // of the last force evaluation
  std::vector<Vec3> state_forces_;
  std::vector<std::uint8_t>
      mask_; // bits 0–2: translation component prescribed; bit 3: rotation held
  std::vector<PrescribedDof> prescribed_;
  std::vector<Vec3> bc_reaction_;
  std::vector<double> bc_work_;

  DemEnergies energies_;
  double total_at_start_ = 0.0;
  double input_scale_ = 0.0; // mechanical energy at the start, for the divergence check
  double time_ = 0.0;
  double current_dt_ = 0.0; // friction regularisation of the step being taken
  Index steps_ = 0;
  Index num_broken_ = 0;
  Index num_contacts_ = 0;
  bool initialized_ = false;
  bool in_step_ = false;
  std::vector<Index> coupling_particles_; // coupling forces acting since the last begin_step
  std::vector<Vec3> coupling_forces_;
  std::vector<Vec3> coupling_torques_;
};

} // namespace fdem
