#include "solver/fem/deactivation.hpp"

#include "shared/util/error.hpp"
#include "solver/fem/central_difference.hpp"
#include "solver/fem/constraint_values.hpp"
#include "solver/fem/frequency_bound.hpp"

#include <algorithm>

namespace fdem {

namespace {

// The part of the next energy report that depends on the touched nodes:
// kinetic + strain energy minus the back half ½ Δt v^{n−½}·F of the work,
// for a next step of length h (see deactivation.hpp).
double touched_energy(const FemModel& model, const FemState& s, const std::vector<Index>& nodes,
                      const std::vector<int>& condition_of_dof, double h) {
  double e = 0.0;
  for (const Index i : nodes) {
    if (!s.node_active[static_cast<std::size_t>(i)]) continue;
    const double m = s.mass[i];
    for (int c = 0; c < 3; ++c) {
      const double vh = s.v_half(i, c);
      e += 0.5 * s.u(i, c) * s.f_int(i, c);
      const int k = condition_of_dof[static_cast<std::size_t>(3 * i + c)];
      if (k < 0) {
        const double v_next = vh + h * s.a(i, c);
        e += 0.5 * m * vh * v_next - 0.5 * h * vh * s.f_ext(i, c);
      } else {
        const double v_next = detail::constrained_half_step_velocity(
            model.conditions[static_cast<std::size_t>(k)], s.time, h, s.u(i, c));
        const double force = m * (v_next - vh) / h + s.f_int(i, c); // f_ext + reaction
        e += 0.5 * m * vh * v_next - 0.5 * h * vh * force;
      }
    }
  }
  return e;
}

} // namespace

RemovedShare deactivate_elements(const FemModel& model, FemState& state,
                                 std::span<const Index> elements) {
  const int npe = model.nodes_per_element;
  RemovedShare out;
  std::vector<Index> touched;
  std::vector<Index> newly;
  for (const Index e : elements) {
    if (e < 0 || e >= model.num_elements())
      throw_input("deactivate elements: element ", e, " does not exist; elements are 0..",
                  model.num_elements() - 1);
    const auto se = static_cast<std::size_t>(e);
    if (!state.element_active[se] || std::find(newly.begin(), newly.end(), e) != newly.end())
      continue;
    newly.push_back(e);
    for (int a = 0; a < npe; ++a) touched.push_back(model.mesh.elements(e, a));
  }
  if (newly.empty()) return out;
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());

  std::vector<int> condition_of_dof(static_cast<std::size_t>(3 * model.num_nodes()), -1);
  for (const ConstrainedDof& d : model.constrained)
    condition_of_dof[static_cast<std::size_t>(3 * d.node + d.component)] = d.condition;
  // Before the first step the energy baseline is not set yet: nothing to book.
  const bool book = state.step > 0;
  const double h = state.dt_previous;
  const double before = book ? touched_energy(model, state, touched, condition_of_dof, h) : 0.0;

  for (const Index e : newly) {
    const auto se = static_cast<std::size_t>(e);
    ++out.elements;
    double* fe = &state.element_force[se * static_cast<std::size_t>(npe) * 3];
    for (int a = 0; a < npe; ++a) {
      const Index i = model.mesh.elements(e, a);
      const double m = model.element_node_mass[se * static_cast<std::size_t>(npe) + a];
      out.mass += m;
      out.momentum += m * state.v_half.row(i).transpose();
      for (int c = 0; c < 3; ++c) {
        out.strain_energy += 0.5 * state.u(i, c) * fe[a * 3 + c];
        fe[a * 3 + c] = 0.0; // the gather of compute_internal_force then adds zeros
      }
    }
    state.element_active[se] = 0;
  }

  // Node masses from scratch over the remaining elements, in the incidence
  // order, so they equal those of a mesh that never had the removed elements.
  for (const Index i : touched) {
    double m = 0.0;
    bool any = false;
    for (Index k = model.node_offsets[static_cast<std::size_t>(i)];
         k < model.node_offsets[static_cast<std::size_t>(i + 1)]; ++k) {
      const Index slot = model.node_slots[static_cast<std::size_t>(k)];
      if (!state.element_active[static_cast<std::size_t>(slot / npe)]) continue;
      m += model.element_node_mass[static_cast<std::size_t>(slot)];
      any = true;
    }
    state.mass[i] = any ? m : 0.0;
    if (!any) {
      state.node_active[static_cast<std::size_t>(i)] = 0;
      state.v.row(i).setZero();
      state.v_half.row(i).setZero();
      state.a.row(i).setZero();
      out.orphan_nodes.push_back(i);
    }
  }

  detail::update_frequency_bound(model, state, touched);
  accelerate(model, state);
  // eq. 7 again with the new accelerations; constrained dofs keep their values.
  const double half = 0.5 * state.dt_previous;
  for (const Index i : touched)
    for (int c = 0; c < 3; ++c)
      if (state.node_active[static_cast<std::size_t>(i)] &&
          !model.dof_constrained[static_cast<std::size_t>(3 * i + c)])
        state.v(i, c) = state.v_half(i, c) + half * state.a(i, c);

  if (book) {
    out.energy = before - touched_energy(model, state, touched, condition_of_dof, h);
    state.energy.removed += out.energy;
  }
  return out;
}

} // namespace fdem
