#include "solver/fem/fem_checkpoint.hpp"

#include "shared/util/error.hpp"
#include "solver/common/state_archive.hpp"

namespace fdem {

void save_state(const FemState& s, StateArchive& a, const std::string& p) {
  a.put_scalar(p + "time", s.time);
  a.put_index(p + "step", s.step);
  a.put_scalar(p + "dt_previous", s.dt_previous);
  a.put_matrix(p + "u", s.u);
  a.put_matrix(p + "v", s.v);
  a.put_matrix(p + "v_half", s.v_half);
  a.put_matrix(p + "a", s.a);
  a.put_matrix(p + "f_int", s.f_int);
  a.put_matrix(p + "f_ext", s.f_ext);
  a.put(p + "mass",
        std::span<const double>(s.mass.data(), static_cast<std::size_t>(s.mass.size())));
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

void restore_state(const StateArchive& a, const std::string& p, FemState& s) {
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
  s.mass = Eigen::Map<const Eigen::VectorXd>(mass.data(), n);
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

} // namespace fdem
