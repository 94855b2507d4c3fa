// DemModel::save_state / restore_state: every member that evolves in time. What is built
// from the construction arguments (beam sections and frames, masks, conditions) is not
// stored; restore_state() is given a model built the same way and checks the sizes.
#include "shared/util/error.hpp"
#include "solver/common/state_archive.hpp"
#include "solver/dem/dem_model.hpp"

namespace fdem {

namespace {

using Rows9 = Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor>;
using Rows4 = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;

void put_vec3s(StateArchive& a, const std::string& name, const std::vector<Vec3>& v) {
  MatX3d m(static_cast<Index>(v.size()), 3);
  for (std::size_t k = 0; k < v.size(); ++k) m.row(static_cast<Index>(k)) = v[k].transpose();
  a.put_matrix(name, m);
}

std::vector<Vec3> get_vec3s(const StateArchive& a, const std::string& name) {
  const MatX3d m = a.matrix<MatX3d>(name);
  std::vector<Vec3> v(static_cast<std::size_t>(m.rows()));
  for (Index k = 0; k < m.rows(); ++k) v[static_cast<std::size_t>(k)] = m.row(k).transpose();
  return v;
}

template <class M>
M sized(const StateArchive& a, const std::string& name, Index rows) {
  M m = a.matrix<M>(name);
  if (m.rows() != rows) throw_bad_shape(name);
  return m;
}

std::vector<Index> indices(const StateArchive& a, const std::string& name) {
  const std::vector<std::int64_t> v = a.integers(name);
  return std::vector<Index>(v.begin(), v.end());
}

} // namespace

void DemModel::save_state(StateArchive& a, const std::string& p) const {
  const Index n = num_particles();
  a.put_index(p + "num_particles", n);
  a.put_index(p + "num_beams", num_beams());
  a.put_index(p + "num_conditions", static_cast<Index>(bcs_.size()));
  a.put_matrix(p + "position", state_.position);
  Rows4 q(n, 4);
  for (Index i = 0; i < n; ++i) {
    const Quat& o = state_.orientation[static_cast<std::size_t>(i)];
    q.row(i) << o.w(), o.x(), o.y(), o.z();
  }
  a.put_matrix(p + "orientation", q);
  a.put_matrix(p + "velocity", state_.velocity);
  a.put_matrix(p + "angular_velocity", state_.angular_velocity);
  a.put_matrix(p + "force", state_.force);
  a.put_matrix(p + "torque", state_.torque);
  a.put(p + "mass", std::span<const double>(state_.mass.data(), state_.mass.size()));
  a.put(p + "inertia", std::span<const double>(state_.inertia.data(), state_.inertia.size()));
  a.put(p + "beams/broken", std::span<const std::uint8_t>(beams_.broken));
  a.put(p + "beams/contact_distance",
        std::span<const double>(beams_.contact_distance.data(), beams_.contact_distance.size()));
  a.put_matrix(p + "damping_force", damping_force_);
  a.put_matrix(p + "damping_torque", damping_torque_);
  a.put_matrix(p + "contact_dissipative_force", contact_dissipative_force_);
  a.put_matrix(p + "contact_dissipative_torque", contact_dissipative_torque_);
  a.put_matrix(p + "beam_out", beam_out_);
  a.put(p + "candidates/first", std::span<const std::int64_t>(candidates_.first));
  a.put(p + "candidates/second", std::span<const std::int64_t>(candidates_.second));
  a.put(p + "candidates/beam", std::span<const std::int64_t>(candidates_.beam));
  a.put(p + "candidates/offset", std::span<const std::int64_t>(candidates_.offset));
  a.put(p + "candidates/entry", std::span<const std::int64_t>(candidates_.entry));
  a.put_matrix(p + "candidates/position_at_build", candidates_.position_at_build);
  a.put_scalar(p + "candidates/skin", candidates_.skin);
  std::vector<double> v_start, pending;
  for (const PrescribedDof& d : prescribed_) {
    v_start.push_back(d.v_start);
    pending.push_back(d.pending);
  }
  a.put(p + "prescribed/v_start", std::span<const double>(v_start));
  a.put(p + "prescribed/pending", std::span<const double>(pending));
  put_vec3s(a, p + "bc_reaction", bc_reaction_);
  a.put(p + "bc_work", std::span<const double>(bc_work_));
  const DemEnergies& e = energies_;
  const std::vector<double> energies{
      e.kinetic_translational, e.kinetic_rotational, e.beam_elastic,       e.contact_elastic,
      e.dissipated_breakage,   e.dissipated_damping, e.dissipated_contact, e.work_loads,
      e.work_boundary,         e.work_coupling};
  a.put(p + "energies", std::span<const double>(energies));
  a.put_scalar(p + "total_at_start", total_at_start_);
  a.put_scalar(p + "input_scale", input_scale_);
  a.put_scalar(p + "time", time_);
  a.put_scalar(p + "current_dt", current_dt_);
  a.put_index(p + "steps", steps_);
  a.put_index(p + "num_broken", num_broken_);
  a.put_index(p + "num_contacts", num_contacts_);
  a.put_index(p + "initialized", initialized_ ? 1 : 0);
  a.put(p + "coupling/particles", std::span<const std::int64_t>(coupling_particles_));
  put_vec3s(a, p + "coupling/forces", coupling_forces_);
  put_vec3s(a, p + "coupling/torques", coupling_torques_);
  a.put(p + "state_force/particles", std::span<const std::int64_t>(state_force_particles_));
  put_vec3s(a, p + "state_force/forces", state_forces_);
}

void DemModel::restore_state(const StateArchive& a, const std::string& p) {
  if (in_step_) throw_runtime("DEM restore_state() inside a step");
  const Index n = num_particles();
  if (a.index(p + "num_particles") != n || a.index(p + "num_beams") != num_beams() ||
      a.index(p + "num_conditions") != static_cast<Index>(bcs_.size()))
    throw_input("checkpoint: the DE model has ", a.index(p + "num_particles"), " particles, ",
                a.index(p + "num_beams"), " beams and ", a.index(p + "num_conditions"),
                " conditions; the case rebuilds ", n, ", ", num_beams(), " and ", bcs_.size());
  state_.position = sized<MatX3d>(a, p + "position", n);
  const Rows4 q = sized<Rows4>(a, p + "orientation", n);
  for (Index i = 0; i < n; ++i)
    state_.orientation[static_cast<std::size_t>(i)] = Quat(q(i, 0), q(i, 1), q(i, 2), q(i, 3));
  state_.velocity = sized<MatX3d>(a, p + "velocity", n);
  state_.angular_velocity = sized<MatX3d>(a, p + "angular_velocity", n);
  state_.force = sized<MatX3d>(a, p + "force", n);
  state_.torque = sized<MatX3d>(a, p + "torque", n);
  const std::vector<double> mass = a.doubles(p + "mass"), inertia = a.doubles(p + "inertia");
  if (static_cast<Index>(mass.size()) != n) throw_bad_shape(p + "mass");
  if (static_cast<Index>(inertia.size()) != n) throw_bad_shape(p + "inertia");
  state_.mass = Eigen::Map<const Eigen::VectorXd>(mass.data(), n);
  state_.inertia = Eigen::Map<const Eigen::VectorXd>(inertia.data(), n);
  beams_.broken = a.bytes(p + "beams/broken");
  const std::vector<double> cd = a.doubles(p + "beams/contact_distance");
  if (static_cast<Index>(beams_.broken.size()) != num_beams()) throw_bad_shape(p + "beams/broken");
  if (static_cast<Index>(cd.size()) != num_beams()) throw_bad_shape(p + "beams/contact_distance");
  beams_.contact_distance = Eigen::Map<const Eigen::VectorXd>(cd.data(), num_beams());
  damping_force_ = sized<MatX3d>(a, p + "damping_force", n);
  damping_torque_ = sized<MatX3d>(a, p + "damping_torque", n);
  contact_dissipative_force_ = a.matrix<MatX3d>(p + "contact_dissipative_force");
  contact_dissipative_torque_ = a.matrix<MatX3d>(p + "contact_dissipative_torque");
  beam_out_ = sized<Rows9>(a, p + "beam_out", num_beams());
  candidates_.first = indices(a, p + "candidates/first");
  candidates_.second = indices(a, p + "candidates/second");
  candidates_.beam = indices(a, p + "candidates/beam");
  candidates_.offset = indices(a, p + "candidates/offset");
  candidates_.entry = indices(a, p + "candidates/entry");
  candidates_.position_at_build = a.matrix<MatX3d>(p + "candidates/position_at_build");
  candidates_.skin = a.scalar(p + "candidates/skin");
  for (Index k : candidates_.first)
    if (k < 0 || k >= n) throw_input("checkpoint: contact candidate particle ", k, " out of range");
  for (Index k : candidates_.second)
    if (k < 0 || k >= n) throw_input("checkpoint: contact candidate particle ", k, " out of range");
  const std::vector<double> v_start = a.doubles(p + "prescribed/v_start"),
                            pending = a.doubles(p + "prescribed/pending");
  if (v_start.size() != prescribed_.size() || pending.size() != prescribed_.size())
    throw_bad_shape(p + "prescribed");
  for (std::size_t k = 0; k < prescribed_.size(); ++k) {
    prescribed_[k].v_start = v_start[k];
    prescribed_[k].pending = pending[k];
  }
  bc_reaction_ = get_vec3s(a, p + "bc_reaction");
  bc_work_ = a.doubles(p + "bc_work");
  if (bc_reaction_.size() != bcs_.size() || bc_work_.size() != bcs_.size())
    throw_bad_shape(p + "bc_reaction");
  const std::vector<double> e = a.doubles(p + "energies");
  if (e.size() != 10) throw_bad_shape(p + "energies");
  energies_ = DemEnergies{e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8], e[9]};
  total_at_start_ = a.scalar(p + "total_at_start");
  input_scale_ = a.scalar(p + "input_scale");
  time_ = a.scalar(p + "time");
  current_dt_ = a.scalar(p + "current_dt");
  steps_ = a.index(p + "steps");
  num_broken_ = a.index(p + "num_broken");
  num_contacts_ = a.index(p + "num_contacts");
  initialized_ = a.index(p + "initialized") != 0;
  coupling_particles_ = indices(a, p + "coupling/particles");
  coupling_forces_ = get_vec3s(a, p + "coupling/forces");
  coupling_torques_ = get_vec3s(a, p + "coupling/torques");
  state_force_particles_.clear();
  state_forces_.clear();
  if (a.has(p + "state_force/particles")) { // checkpoints before impactors have none
    state_force_particles_ = indices(a, p + "state_force/particles");
    state_forces_ = get_vec3s(a, p + "state_force/forces");
    if (state_forces_.size() != state_force_particles_.size())
      throw_bad_shape(p + "state_force/forces");
    for (const Index k : state_force_particles_)
      if (k < 0 || k >= n)
        throw_input("checkpoint: impactor contact particle ", k, " out of range");
  }
  if (coupling_forces_.size() != coupling_particles_.size() ||
      coupling_torques_.size() != coupling_particles_.size())
    throw_bad_shape(p + "coupling");
  for (Index k : coupling_particles_)
    if (k < 0 || k >= n) throw_input("checkpoint: coupled particle ", k, " out of range");
  update_rotation_matrices();
}

} // namespace fdem
