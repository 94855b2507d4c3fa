#include "solver/fem/central_difference.hpp"

#include "shared/util/error.hpp"
#include "solver/fem/constraint_values.hpp"
#include "solver/fem/deterministic_sum.hpp"

#include <cmath>

namespace fdem {

namespace {

// Below these sizes a parallel region costs more than it saves (and on a
// loaded machine far more); results are the same either way.
constexpr Index parallel_min_elements = 256;
constexpr Index parallel_min_nodes = 1024;

template <int NPE, class Geometry, class Kernel>
void element_forces(const FemModel& model, FemState& state, const std::vector<Geometry>& geometry,
                    const Kernel& kernel) {
  const Index ne = model.num_elements();
  const double lambda = model.material.lambda();
  const double mu = model.material.mu();
  const Index* conn = model.mesh.elements.data();
  const double* u = state.u.data();
  double* out = state.element_force.data();
  const std::uint8_t* active = state.element_active.data();
#pragma omp parallel for schedule(static) if (ne >= parallel_min_elements)
  for (Index e = 0; e < ne; ++e) {
    double* fe = out + e * NPE * 3;
    if (!active[e]) continue; // its buffer was zeroed when it was deactivated
    double ue[NPE][3];
    for (int a = 0; a < NPE; ++a) {
      const double* ua = u + conn[e * NPE + a] * 3;
      ue[a][0] = ua[0];
      ue[a][1] = ua[1];
      ue[a][2] = ua[2];
    }
    double f[NPE][3];
    kernel(geometry[static_cast<std::size_t>(e)], ue, lambda, mu, f);
    for (int a = 0; a < NPE; ++a)
      for (int i = 0; i < 3; ++i) fe[a * 3 + i] = f[a][i];
  }
}

} // namespace

void compute_internal_force(const FemModel& model, FemState& state) {
  if (model.mesh.type == ElementType::H8)
    element_forces<8>(model, state, model.h8, h8_internal_force);
  else
    element_forces<4>(model, state, model.t4, t4_internal_force);

  const Index n = model.num_nodes();
  const Index* off = model.node_offsets.data();
  const Index* slot = model.node_slots.data();
  const double* buf = state.element_force.data();
  double* f = state.f_int.data();
#pragma omp parallel for schedule(static) if (n >= parallel_min_nodes)
  for (Index i = 0; i < n; ++i) {
    double fx = 0.0, fy = 0.0, fz = 0.0;
    for (Index s = off[i]; s < off[i + 1]; ++s) {
      const double* fs = buf + slot[s] * 3;
      fx += fs[0];
      fy += fs[1];
      fz += fs[2];
    }
    f[i * 3 + 0] = fx;
    f[i * 3 + 1] = fy;
    f[i * 3 + 2] = fz;
  }
}

void compute_external_force(const FemModel& model, FemState& state) {
  state.f_ext.setZero();
  for (const auto& load : model.loads) {
    const Vec3 f = load.force_per_node * load.scale.value(state.time);
    for (const Index i : load.nodes)
      if (state.node_active[static_cast<std::size_t>(i)]) state.f_ext.row(i) += f.transpose();
  }
  for (const SurfaceLoad& load : model.surface_loads) {
    const double s = load.scale.value(state.time);
    for (const LoadedFace& face : load.faces) {
      if (!state.element_active[static_cast<std::size_t>(face.element)]) continue;
      for (int a = 0; a < face.num_nodes; ++a)
        state.f_ext.row(face.nodes[static_cast<std::size_t>(a)]) +=
            s * face.force[static_cast<std::size_t>(a)].transpose();
    }
  }
  if (model.body_acceleration.squaredNorm() > 0.0)
    for (Index i = 0; i < model.num_nodes(); ++i)
      if (state.node_active[static_cast<std::size_t>(i)])
        state.f_ext.row(i) += state.mass[i] * model.body_acceleration.transpose();
  if (model.state_force) model.state_force(state, state.f_ext);
}

void compute_acceleration(const FemModel& model, FemState& state) {
  const Index n = model.num_nodes();
  const std::uint8_t* fixed = model.dof_constrained.data();
  const std::uint8_t* active = state.node_active.data();
  const double* mass = state.mass.data();
  const double* fe = state.f_ext.data();
  const double* fi = state.f_int.data();
  double* a = state.a.data();
#pragma omp parallel for schedule(static) if (n >= parallel_min_nodes)
  for (Index i = 0; i < n; ++i)
    for (Index d = 3 * i; d < 3 * i + 3; ++d)
      a[d] = (active[i] && !fixed[d]) ? (fe[d] - fi[d]) / mass[i] : 0.0;
}

void predict(const FemModel& model, FemState& state, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw_input("central difference: time step dt = ", dt, " s at t = ", state.time,
                " s is not allowed; dt must be > 0 and finite");
  const Index n = model.num_nodes();
  const std::uint8_t* fixed = model.dof_constrained.data();
  const std::uint8_t* active = state.node_active.data();
  const double* mass = state.mass.data();
  const double* v = state.v.data();
  const double* a = state.a.data();
  const double* f_ext = state.f_ext.data();
  const double* f_int = state.f_int.data();
  double* vh = state.v_half.data();
  double* u = state.u.data();
  const bool first = state.step == 0;
  if (first) {
    // Virtual v^{−½} so that the first step is an ordinary leapfrog step.
#pragma omp parallel for schedule(static) if (n >= parallel_min_nodes)
    for (Index d = 0; d < 3 * n; ++d) vh[d] = fixed[d] ? v[d] : v[d] - 0.5 * dt * a[d];
  }
  const double dt_prev = first ? dt : state.dt_previous;
  const double dt_mean = 0.5 * (dt_prev + dt);

  // Free dofs (parallel, deterministic sums): eq. 3, and their shares of the
  // kinetic energy and of the two halves of the trapezoidal work.
  struct Sums {
    double kinetic = 0.0, work_back = 0.0, work_forward = 0.0, strain = 0.0;
    Sums& operator+=(const Sums& o) {
      kinetic += o.kinetic;
      work_back += o.work_back;
      work_forward += o.work_forward;
      strain += o.strain;
      return *this;
    }
  };
  const Sums free_sums = detail::deterministic_sum(n, Sums{}, [&](Index i) {
    Sums s;
    if (!active[i]) return s;
    for (Index d = 3 * i; d < 3 * i + 3; ++d) {
      s.strain += u[d] * f_int[d];
      if (fixed[d]) continue;
      const double v_old = vh[d];
      const double v_new = v[d] + 0.5 * dt * a[d];
      s.kinetic += mass[i] * v_old * v_new;
      s.work_back += v_old * f_ext[d];
      s.work_forward += v_new * f_ext[d];
      vh[d] = v_new;
    }
    return s;
  });

  // Constrained dofs (few, in a fixed order): prescribed v^{n+½}, reactions.
  Sums fixed_sums;
  state.reaction.assign(model.conditions.size(), Vec3::Zero());
  for (const ConstrainedDof& c : model.constrained) {
    if (!active[c.node]) continue;
    const Index d = 3 * c.node + c.component;
    const BoundaryCondition& bc = model.conditions[static_cast<std::size_t>(c.condition)];
    const double m = mass[c.node];
    const double v_old = vh[d];
    const double v_new = detail::constrained_half_step_velocity(bc, state.time, dt, u[d]);
    const double r = m * (v_new - v_old) / dt_mean - f_ext[d] + f_int[d];
    state.reaction[static_cast<std::size_t>(c.condition)][c.component] += r;
    const double force = f_ext[d] + r;
    fixed_sums.kinetic += m * v_old * v_new;
    fixed_sums.work_back += v_old * force;
    fixed_sums.work_forward += v_new * force;
    vh[d] = v_new;
  }

  FemEnergy& en = state.energy;
  en.time = state.time;
  en.kinetic = 0.5 * (free_sums.kinetic + fixed_sums.kinetic);
  en.strain = 0.5 * free_sums.strain;
  if (first) {
    en.initial = en.kinetic + en.strain;
    en.external_work = 0.0;
  } else {
    en.external_work +=
        state.work_pending + 0.5 * dt_prev * (free_sums.work_back + fixed_sums.work_back);
  }
  state.work_pending = 0.5 * dt * (free_sums.work_forward + fixed_sums.work_forward);

  // eq. 4–5
#pragma omp parallel for schedule(static) if (n >= parallel_min_nodes)
  for (Index d = 0; d < 3 * n; ++d) u[d] += dt * vh[d];
  state.time += dt;
  state.dt_previous = dt;
}

void accelerate(const FemModel& model, FemState& state) {
  compute_external_force(model, state);
  compute_internal_force(model, state);
  compute_acceleration(model, state);
}

void correct(const FemModel& model, FemState& state) {
  const Index n = model.num_nodes();
  const double half = 0.5 * state.dt_previous;
  const std::uint8_t* active = state.node_active.data();
  const double* vh = state.v_half.data();
  const double* a = state.a.data();
  double* v = state.v.data();
#pragma omp parallel for schedule(static) if (n >= parallel_min_nodes)
  for (Index i = 0; i < n; ++i)
    for (Index d = 3 * i; d < 3 * i + 3; ++d) v[d] = active[i] ? vh[d] + half * a[d] : 0.0;
  for (const ConstrainedDof& c : model.constrained)
    if (active[c.node])
      v[3 * c.node + c.component] = detail::constrained_velocity(
          model.conditions[static_cast<std::size_t>(c.condition)], state.time);
  ++state.step;
}

void step(const FemModel& model, FemState& state, double dt) {
  predict(model, state, dt);
  accelerate(model, state);
  correct(model, state);
}

} // namespace fdem
