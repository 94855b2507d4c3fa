#include "solver/coupling/coupled_step.hpp"

#include "solver/fem/central_difference.hpp"

namespace fdem {

namespace {

// ½ Δt Σ F_c · v^{n+½} over the FE interface nodes.
double fe_half_power(const LagrangeCoupling& coupling, const FemState& fs, double dt) {
  const MatX3d& f = coupling.fe_force();
  double w = 0.0;
  for (const Index i : coupling.fe_nodes()) w += f.row(i).dot(fs.v_half.row(i));
  return 0.5 * dt * w;
}

} // namespace

void start_coupled(const FemModel& fe, FemState& fs, DemModel& de, LagrangeCoupling& coupling,
                   double dt_first, CouplingWork& work) {
  (void)work;
  de.prepare();
  compute_external_force(fe, fs);
  compute_internal_force(fe, fs);
  coupling.apply(fe, fs, de, 0.5 * dt_first, /*half_step=*/false);
  compute_acceleration(fe, fs);
}

void coupled_step(const FemModel& fe, FemState& fs, DemModel& de, LagrangeCoupling& coupling,
                  double dt, double dt_next, CouplingWork& work) {
  predict(fe, fs, dt);
  work.fe += fe_half_power(coupling, fs, dt);
  de.begin_step(dt);
  compute_external_force(fe, fs);
  compute_internal_force(fe, fs);
  coupling.apply(fe, fs, de, 0.5 * (dt + dt_next), /*half_step=*/true);
  work.fe += fe_half_power(coupling, fs, dt);
  compute_acceleration(fe, fs);
  correct(fe, fs);
  de.end_step();
}

} // namespace fdem
