#include "solver/fem/fem_model.hpp"

#include "shared/util/error.hpp"
#include "solver/fem/central_difference.hpp"
#include "solver/fem/constraint_values.hpp"
#include "solver/fem/deterministic_sum.hpp"
#include "solver/fem/frequency_bound.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

namespace fdem {

namespace {

void check_connectivity(const VolumeMesh& mesh, int npe) {
  if (mesh.num_nodes() == 0 || mesh.num_elements() == 0)
    throw_input("FE mesh: it has ", mesh.num_nodes(), " nodes and ", mesh.num_elements(),
                " elements; at least one of each is needed");
  if (mesh.elements.cols() != npe)
    throw_input("FE mesh: ", mesh.type == ElementType::H8 ? "H8" : "T4", " elements need ", npe,
                " node indices per row, the element table has ", mesh.elements.cols());
  const Index n = mesh.num_nodes();
  for (Index e = 0; e < mesh.num_elements(); ++e)
    for (int a = 0; a < npe; ++a) {
      const Index i = mesh.elements(e, a);
      if (i < 0 || i >= n)
        throw_input("FE mesh: element ", e, " names node ", i, "; nodes are 0..", n - 1);
      for (int b = 0; b < a; ++b)
        if (mesh.elements(e, b) == i)
          throw_input("FE mesh: element ", e, " uses node ", i, " twice");
    }
}

void build_geometry(FemModel& m) {
  const Index ne = m.num_elements();
  const int npe = m.nodes_per_element;
  m.element_volume.resize(static_cast<std::size_t>(ne));
  m.element_length.resize(static_cast<std::size_t>(ne));
  m.element_node_mass.resize(static_cast<std::size_t>(ne * npe));
  if (m.mesh.type == ElementType::H8)
    m.h8.resize(static_cast<std::size_t>(ne));
  else
    m.t4.resize(static_cast<std::size_t>(ne));
  for (Index e = 0; e < ne; ++e) {
    const auto se = static_cast<std::size_t>(e);
    double x[8][3];
    for (int a = 0; a < npe; ++a)
      for (int i = 0; i < 3; ++i) x[a][i] = m.mesh.nodes(m.mesh.elements(e, a), i);
    double* mass = &m.element_node_mass[se * static_cast<std::size_t>(npe)];
    if (m.mesh.type == ElementType::H8) {
      const double min_det = h8_geometry(x, m.h8[se]);
      if (!(min_det > 0.0))
        throw_input("FE mesh: H8 element ", e, " is inverted or degenerate (det J = ", min_det,
                    " at a Gauss point; it must be > 0 everywhere: check the node order, "
                    "Gmsh/VTK convention)");
      m.element_volume[se] = h8_volume(m.h8[se]);
      m.element_length[se] = h8_characteristic_length(x, m.element_volume[se]);
      h8_lumped_mass(m.h8[se], m.material.density, mass);
    } else {
      double x4[4][3];
      for (int a = 0; a < 4; ++a)
        for (int i = 0; i < 3; ++i) x4[a][i] = x[a][i];
      const double vol = t4_geometry(x4, m.t4[se]);
      if (!(vol > 0.0))
        throw_input("FE mesh: T4 element ", e, " is inverted or degenerate (volume ", vol,
                    " m^3; nodes 0,1,2 must be counter-clockwise seen from node 3)");
      m.element_volume[se] = vol;
      m.element_length[se] = t4_characteristic_length(x4, vol);
      t4_lumped_mass(m.t4[se], m.material.density, mass);
    }
    for (int a = 0; a < npe; ++a)
      if (!(mass[a] > 0.0))
        throw_input("FE mesh: H8 element ", e, " is too distorted: its lumped mass at local node ",
                    a, " is ", mass[a], " kg (row-sum lumping needs it > 0)");
  }
}

void build_incidence(FemModel& m) {
  const Index n = m.num_nodes();
  const Index ne = m.num_elements();
  const int npe = m.nodes_per_element;
  m.node_offsets.assign(static_cast<std::size_t>(n + 1), 0);
  for (Index e = 0; e < ne; ++e)
    for (int a = 0; a < npe; ++a)
      ++m.node_offsets[static_cast<std::size_t>(m.mesh.elements(e, a) + 1)];
  for (Index i = 0; i < n; ++i)
    m.node_offsets[static_cast<std::size_t>(i + 1)] += m.node_offsets[static_cast<std::size_t>(i)];
  m.node_slots.resize(static_cast<std::size_t>(m.node_offsets.back()));
  std::vector<Index> fill(m.node_offsets.begin(), m.node_offsets.end() - 1);
  for (Index e = 0; e < ne; ++e) // ascending e, so each node's slots are sorted
    for (int a = 0; a < npe; ++a)
      m.node_slots[static_cast<std::size_t>(
          fill[static_cast<std::size_t>(m.mesh.elements(e, a))]++)] = e * npe + a;
}

void resolve_conditions(FemModel& m) {
  const Index n = m.num_nodes();
  std::set<std::string> names;
  m.dof_constrained.assign(static_cast<std::size_t>(3 * n), 0);
  std::vector<int> owner(static_cast<std::size_t>(3 * n), -1);
  Box3 bb;
  for (Index i = 0; i < n; ++i) bb.extend(m.mesh.nodes.row(i).transpose());
  for (std::size_t k = 0; k < m.conditions.size(); ++k) {
    const BoundaryCondition& bc = m.conditions[k];
    const std::string what = cat("boundary condition '", bc.name, "'");
    if (bc.name.empty()) throw_input("boundary condition ", k, ": it needs a name");
    if (!names.insert(bc.name).second)
      throw_input(what, ": the name is used twice; names must be unique");
    if (!bc.components[0] && !bc.components[1] && !bc.components[2])
      throw_input(what, ": it constrains no component; choose at least one of x, y, z");
    const std::vector<Index> nodes = select_nodes(m.mesh, bc.nodes, what);
    if (bc.kind == BoundaryCondition::Kind::symmetry) {
      const int axis = bc.components[0] ? 0 : bc.components[1] ? 1 : 2;
      double lo = INFINITY, hi = -INFINITY;
      for (const Index i : nodes) {
        lo = std::min(lo, m.mesh.nodes(i, axis));
        hi = std::max(hi, m.mesh.nodes(i, axis));
      }
      if (hi - lo > 1e-6 * bb.size().norm())
        throw_input(what, ": a symmetry plane normal to ", "xyz"[axis],
                    " needs its nodes on one plane, but ", "xyz"[axis], " spans ", lo, " .. ", hi);
    }
    for (const Index i : nodes)
      for (int c = 0; c < 3; ++c) {
        if (!bc.components[static_cast<std::size_t>(c)]) continue;
        const auto dof = static_cast<std::size_t>(3 * i + c);
        if (owner[dof] < 0) {
          owner[dof] = static_cast<int>(k);
          continue;
        }
        const BoundaryCondition& first = m.conditions[static_cast<std::size_t>(owner[dof])];
        if (detail::imposes_motion(first) || detail::imposes_motion(bc))
          throw_input(what, ": node ", i, " component ", "xyz"[c],
                      " is already constrained by boundary condition '", first.name,
                      "'; a dof with an imposed motion can have only one condition");
      }
  }
  for (Index i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const int k = owner[static_cast<std::size_t>(3 * i + c)];
      if (k < 0) continue;
      m.constrained.push_back({i, c, k});
      m.dof_constrained[static_cast<std::size_t>(3 * i + c)] = 1;
    }
}

} // namespace

FemModel make_fem_model(VolumeMesh mesh, const ElasticMaterial& material,
                        std::vector<BoundaryCondition> conditions,
                        std::vector<InitialVelocity> initial_velocities,
                        std::vector<NodalLoad> loads) {
  check_material(material, "FE material");
  FemModel m;
  m.mesh = std::move(mesh);
  m.material = material;
  m.nodes_per_element = nodes_per_element(m.mesh.type);
  check_connectivity(m.mesh, m.nodes_per_element);
  build_geometry(m);
  build_incidence(m);
  m.conditions = std::move(conditions);
  resolve_conditions(m);
  for (std::size_t k = 0; k < initial_velocities.size(); ++k) {
    select_nodes(m.mesh, initial_velocities[k].nodes, cat("initial velocity ", k));
    if (!initial_velocities[k].velocity.allFinite())
      throw_input("initial velocity ", k, ": the velocity is not finite");
  }
  m.initial_velocities = std::move(initial_velocities);
  for (auto& load : loads) {
    const std::string what = cat("load '", load.name, "'");
    if (!load.total_force.allFinite()) throw_input(what, ": the force is not finite");
    ResolvedLoad r;
    r.name = load.name;
    r.nodes = select_nodes(m.mesh, load.nodes, what);
    r.force_per_node = load.total_force / static_cast<double>(r.nodes.size());
    r.scale = load.scale;
    m.loads.push_back(std::move(r));
  }
  return m;
}

FemState make_state(const FemModel& model, double t0) {
  const Index n = model.num_nodes();
  const Index ne = model.num_elements();
  FemState s;
  s.time = t0;
  s.u = MatX3d::Zero(n, 3);
  s.v = MatX3d::Zero(n, 3);
  s.v_half = MatX3d::Zero(n, 3);
  s.a = MatX3d::Zero(n, 3);
  s.f_int = MatX3d::Zero(n, 3);
  s.f_ext = MatX3d::Zero(n, 3);
  s.element_active.assign(static_cast<std::size_t>(ne), 1);
  s.element_force.assign(static_cast<std::size_t>(ne * model.nodes_per_element * 3), 0.0);
  s.mass = Eigen::VectorXd::Zero(n);
  s.node_active.assign(static_cast<std::size_t>(n), 0);
  for (Index i = 0; i < n; ++i) {
    double m = 0.0;
    for (Index k = model.node_offsets[static_cast<std::size_t>(i)];
         k < model.node_offsets[static_cast<std::size_t>(i + 1)]; ++k)
      m += model.element_node_mass[static_cast<std::size_t>(
          model.node_slots[static_cast<std::size_t>(k)])];
    s.mass[i] = m;
    s.node_active[static_cast<std::size_t>(i)] = m > 0.0;
  }
  for (const InitialVelocity& iv : model.initial_velocities)
    for (const Index i : select_nodes(model.mesh, iv.nodes, "initial velocity"))
      s.v.row(i) = iv.velocity.transpose();
  for (const ConstrainedDof& d : model.constrained) {
    const BoundaryCondition& bc = model.conditions[static_cast<std::size_t>(d.condition)];
    if (bc.kind == BoundaryCondition::Kind::displacement)
      s.u(d.node, d.component) = bc.function.value(t0);
  }
  detail::compute_frequency_bound(model, s);
  initialize_state(model, s);
  return s;
}

void initialize_state(const FemModel& model, FemState& s) {
  for (Index i = 0; i < model.num_nodes(); ++i)
    if (!s.node_active[static_cast<std::size_t>(i)]) s.v.row(i).setZero();
  for (const ConstrainedDof& d : model.constrained)
    s.v(d.node, d.component) = detail::constrained_velocity(
        model.conditions[static_cast<std::size_t>(d.condition)], s.time);
  accelerate(model, s);
  s.v_half = s.v;
  s.step = 0;
  s.dt_previous = 0.0;
  s.work_pending = 0.0;
  s.energy = FemEnergy{};
  s.energy.time = s.time;
  s.reaction.assign(model.conditions.size(), Vec3::Zero());
}

double critical_time_step(const FemModel& /*model*/, const FemState& state) {
  double w_max = 0.0;
  for (std::size_t e = 0; e < state.element_frequency.size(); ++e)
    if (state.element_active[e]) w_max = std::max(w_max, state.element_frequency[e]);
  return w_max > 0.0 ? 2.0 / w_max : std::numeric_limits<double>::infinity();
}

double wave_speed_time_step(const FemModel& model) {
  double l_min = std::numeric_limits<double>::infinity();
  for (const double l : model.element_length) l_min = std::min(l_min, l);
  return l_min / model.material.dilatational_wave_speed();
}

Vec3 momentum(const FemState& s) {
  return detail::deterministic_sum(s.mass.size(), Vec3(Vec3::Zero()), [&](Index i) -> Vec3 {
    return s.mass[i] * s.v.row(i).transpose();
  });
}

Vec3 momentum_half_step(const FemState& s) {
  return detail::deterministic_sum(s.mass.size(), Vec3(Vec3::Zero()), [&](Index i) -> Vec3 {
    return s.mass[i] * s.v_half.row(i).transpose();
  });
}

double total_mass(const FemState& s) {
  return detail::deterministic_sum(s.mass.size(), 0.0, [&](Index i) { return s.mass[i]; });
}

} // namespace fdem
