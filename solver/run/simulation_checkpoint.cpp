// Simulation::save_state / restore_state. The FE model, its mesh adjacency, the DE
// parameters and the criterion come from the case; what evolves is stored: the FE state,
// which elements each DE region replaced, the DE model (its arrays to rebuild it, then
// every evolving member), the coupling's last forces and the run's books.
#include "shared/util/error.hpp"
#include "solver/common/state_archive.hpp"
#include "solver/run/simulation.hpp"

#include <numbers>

namespace fdem {

namespace {

using Rows4 = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;

std::span<const double> span_of(const Eigen::VectorXd& v) {
  return std::span<const double>(v.data(), static_cast<std::size_t>(v.size()));
}

std::vector<Index> to_index(const std::vector<std::int64_t>& v) {
  return std::vector<Index>(v.begin(), v.end());
}

Eigen::VectorXd to_vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Index>(v.size()));
}

void save_fe(const FemState& s, StateArchive& a, const std::string& p) {
  a.put_scalar(p + "time", s.time);
  a.put_index(p + "step", s.step);
  a.put_scalar(p + "dt_previous", s.dt_previous);
  a.put_matrix(p + "u", s.u);
  a.put_matrix(p + "v", s.v);
  a.put_matrix(p + "v_half", s.v_half);
  a.put_matrix(p + "a", s.a);
  a.put_matrix(p + "f_int", s.f_int);
  a.put_matrix(p + "f_ext", s.f_ext);
  a.put(p + "mass", span_of(s.mass));
  a.put(p + "element_active", std::span<const std::uint8_t>(s.element_active));
  a.put(p + "node_active", std::span<const std::uint8_t>(s.node_active));
  const FemEnergy& e = s.energy;
  const std::vector<double> energy{e.time,          e.kinetic, e.strain,
                                   e.external_work, e.initial, e.removed};
  a.put(p + "energy", std::span<const double>(energy));
  MatX3d reaction(static_cast<Index>(s.reaction.size()), 3);
  for (std::size_t k = 0; k < s.reaction.size(); ++k)
    reaction.row(static_cast<Index>(k)) = s.reaction[k].transpose();
  a.put_matrix(p + "reaction", reaction);
  a.put_scalar(p + "work_pending", s.work_pending);
  a.put(p + "element_frequency", std::span<const double>(s.element_frequency));
  a.put(p + "frequency_mass_split", std::span<const double>(s.frequency_mass_split));
}

void restore_fe(const StateArchive& a, const std::string& p, FemState& s) {
  const Index n = s.u.rows();
  const auto nodal = [&](const char* name) {
    MatX3d m = a.matrix<MatX3d>(p + name);
    if (m.rows() != n)
      throw_input("checkpoint: ", p, name, " has ", m.rows(), " nodes, the case's mesh ", n);
    return m;
  };
  s.time = a.scalar(p + "time");
  s.step = a.index(p + "step");
  s.dt_previous = a.scalar(p + "dt_previous");
  s.u = nodal("u");
  s.v = nodal("v");
  s.v_half = nodal("v_half");
  s.a = nodal("a");
  s.f_int = nodal("f_int");
  s.f_ext = nodal("f_ext");
  const std::vector<double> mass = a.doubles(p + "mass");
  if (static_cast<Index>(mass.size()) != n) throw_bad_shape(p + "mass");
  s.mass = to_vector(mass);
  const std::size_t ne = s.element_active.size();
  s.element_active = a.bytes(p + "element_active");
  s.node_active = a.bytes(p + "node_active");
  if (s.element_active.size() != ne) throw_bad_shape(p + "element_active");
  if (static_cast<Index>(s.node_active.size()) != n) throw_bad_shape(p + "node_active");
  const std::vector<double> e = a.doubles(p + "energy");
  if (e.size() != 6) throw_bad_shape(p + "energy");
  s.energy = FemEnergy{e[0], e[1], e[2], e[3], e[4], e[5]};
  const MatX3d reaction = a.matrix<MatX3d>(p + "reaction");
  if (static_cast<std::size_t>(reaction.rows()) != s.reaction.size())
    throw_bad_shape(p + "reaction");
  for (std::size_t k = 0; k < s.reaction.size(); ++k)
    s.reaction[k] = reaction.row(static_cast<Index>(k)).transpose();
  s.work_pending = a.scalar(p + "work_pending");
  s.element_frequency = a.doubles(p + "element_frequency");
  s.frequency_mass_split = a.doubles(p + "frequency_mass_split");
}

} // namespace

void Simulation::save_state(StateArchive& a) const {
  const std::string p = "sim/";
  a.put_scalar(p + "time", time_);
  save_fe(fs_, a, p + "fe/");
  a.put(p + "element_region", std::span<const std::int64_t>(element_region_));
  a.put_index(p + "next_region", next_region_);
  a.put_index(p + "pack_seed", static_cast<Index>(pack_seed_));
  a.put_scalar(p + "bond_gap_factor", bond_gap_factor_);
  a.put_scalar(p + "work_fe", work_.fe);
  const std::vector<double> retired{retired_dissipated_, retired_external_, retired_coupling_,
                                    retired_residual_};
  a.put(p + "retired", std::span<const double>(retired));
  a.put_scalar(p + "pack_seconds", pack_seconds_);
  a.put_scalar(p + "coupling_seconds", coupling_seconds_);
  a.put_index(p + "num_events", num_events_);
  a.put(p + "event_times", std::span<const double>(event_times_));
  a.put_scalar(p + "worst_energy_jump", worst_energy_jump_);
  a.put_index(p + "has_de", de_ ? 1 : 0);
  if (!de_) return;
  // What rebuilds the model: the bonding configuration and the packings' arrays.
  const DeArrays d = current_de();
  a.put_matrix(p + "de/reference", d.reference);
  a.put(p + "de/radius", span_of(d.radius));
  a.put(p + "de/on_boundary", std::span<const std::uint8_t>(d.on_boundary));
  a.put_matrix(p + "de/pairs", d.pairs);
  a.put(p + "de/region", std::span<const std::int64_t>(de_region_));
  a.put(p + "de/template", std::span<const std::int64_t>(de_template_));
  // Junction beams relaxed off their ends' references: beam, then x_i, q_i, x_j, q_j
  // (quaternions as x, y, z, w).
  Eigen::Matrix<double, Eigen::Dynamic, 14, Eigen::RowMajor> rest(static_cast<Index>(d.rest.size()),
                                                                  14);
  std::vector<std::int64_t> rest_beam;
  for (std::size_t k = 0; k < d.rest.size(); ++k) {
    const BeamRest& r = d.rest[k];
    rest_beam.push_back(r.beam);
    rest.row(static_cast<Index>(k)) << r.x_i.transpose(), r.q_i.coeffs().transpose(),
        r.x_j.transpose(), r.q_j.coeffs().transpose();
  }
  a.put(p + "de/rest_beam", std::span<const std::int64_t>(rest_beam));
  a.put_matrix(p + "de/rest", rest);
  de_->save_state(a, p + "de/model/");
  a.put_matrix(p + "coupling/lambda", coupling_.multipliers());
  a.put_matrix(p + "coupling/fe_force", coupling_.fe_force());
}

void Simulation::restore_state(const StateArchive& a) {
  const std::string p = "sim/";
  restore_fe(a, p + "fe/", fs_);
  const std::vector<Index> regions = to_index(a.integers(p + "element_region"));
  if (regions.size() != element_region_.size()) throw_bad_shape(p + "element_region");
  element_region_ = regions;
  if (a.index(p + "has_de")) {
    DeArrays d;
    d.reference = a.matrix<MatX3d>(p + "de/reference");
    const Index n = d.reference.rows();
    d.radius = to_vector(a.doubles(p + "de/radius"));
    d.on_boundary = a.bytes(p + "de/on_boundary");
    d.pairs = a.matrix<MatX2i>(p + "de/pairs");
    d.region = to_index(a.integers(p + "de/region"));
    d.template_id = to_index(a.integers(p + "de/template"));
    // A different template (another case or version) would bond these DEs to the wrong
    // spheres at the next event.
    for (const Index id : d.template_id)
      if (id < -1 || (id >= 0 && (!template_ || id >= template_->size())))
        throw_input("checkpoint: a DE names template DE ", id, " but this case's template holds ",
                    template_ ? template_->size() : 0,
                    " (the checkpoint is from another case or version)");
    if (d.radius.size() != n || static_cast<Index>(d.on_boundary.size()) != n ||
        static_cast<Index>(d.region.size()) != n || static_cast<Index>(d.template_id.size()) != n)
      throw_input("checkpoint: the DE arrays disagree on the particle count (", n, ")");
    for (Index b = 0; b < d.pairs.rows(); ++b)
      if (d.pairs(b, 0) < 0 || d.pairs(b, 1) >= n || d.pairs(b, 0) >= d.pairs(b, 1))
        throw_input("checkpoint: beam ", b, " joins particles ", d.pairs(b, 0), " and ",
                    d.pairs(b, 1), " (allowed 0 <= i < j < ", n, ")");
    const std::vector<Index> rest_beam = to_index(a.integers(p + "de/rest_beam"));
    const auto rest =
        a.matrix<Eigen::Matrix<double, Eigen::Dynamic, 14, Eigen::RowMajor>>(p + "de/rest");
    if (rest.rows() != static_cast<Index>(rest_beam.size())) throw_bad_shape(p + "de/rest");
    for (std::size_t k = 0; k < rest_beam.size(); ++k) {
      const Index b = rest_beam[k];
      if (b < 0 || b >= d.pairs.rows() || (k > 0 && b <= rest_beam[k - 1]))
        throw_input("checkpoint: relaxed beam ", b, " (allowed ascending in [0, ", d.pairs.rows(),
                    "))");
      const auto row = rest.row(static_cast<Index>(k));
      BeamRest r;
      r.beam = b;
      r.x_i = row.segment<3>(0).transpose();
      r.q_i.coeffs() = row.segment<4>(3).transpose();
      r.x_j = row.segment<3>(7).transpose();
      r.q_j.coeffs() = row.segment<4>(10).transpose();
      d.rest.push_back(r);
    }
    // Placeholders until restore_state() below puts the stored state back.
    d.position = d.reference;
    d.velocity = MatX3d::Zero(n, 3);
    d.angular_velocity = MatX3d::Zero(n, 3);
    d.orientation.assign(static_cast<std::size_t>(n), Quat::Identity());
    d.density = Eigen::VectorXd::Constant(n, de_params_.density);
    d.broken.assign(static_cast<std::size_t>(d.pairs.rows()), 0);
    install_model(d);
    de_->restore_state(a, p + "de/model/");
    // The coupling is built from the restored masses, as the saved run built it.
    install_coupling(d, /*strict_interface=*/false);
    coupling_.restore_last_forces(a.matrix<MatX3d>(p + "coupling/lambda"),
                                  a.matrix<MatX3d>(p + "coupling/fe_force"));
  } else if (de_) {
    throw_input("checkpoint: the case starts with DEs but the checkpoint has none");
  }
  fe_active_ = static_cast<Index>(
      std::count(fs_.element_active.begin(), fs_.element_active.end(), std::uint8_t{1}));
  time_ = a.scalar(p + "time");
  next_region_ = a.index(p + "next_region");
  pack_seed_ = static_cast<std::uint64_t>(a.index(p + "pack_seed"));
  bond_gap_factor_ = a.scalar(p + "bond_gap_factor");
  work_.fe = a.scalar(p + "work_fe");
  const std::vector<double> retired = a.doubles(p + "retired");
  if (retired.size() != 4) throw_bad_shape(p + "retired");
  retired_dissipated_ = retired[0];
  retired_external_ = retired[1];
  retired_coupling_ = retired[2];
  retired_residual_ = retired[3];
  pack_seconds_ = a.scalar(p + "pack_seconds");
  coupling_seconds_ = a.scalar(p + "coupling_seconds");
  num_events_ = a.index(p + "num_events");
  event_times_ = a.doubles(p + "event_times");
  worst_energy_jump_ = a.scalar(p + "worst_energy_jump");
}

} // namespace fdem
