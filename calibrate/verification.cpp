#include "calibrate/verification.hpp"

#include "calibrate/reference_block.hpp"
#include "calibrate/tension_test.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/progress.hpp"
#include "solver/dem/dem_model.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

namespace fdem::calibration {

void VerifyOptions::validate() const {
  BlockOptions b;
  b.particles = particles;
  b.aspect = aspect;
  b.validate();
  b.particles = static_cast<Index>(std::llround(bar_length_factor * double(particles)));
  b.aspect = bar_length_factor * aspect;
  b.validate();
  if (!(std::isfinite(density) && density > 0.0))
    throw_input("verification density ", density, " kg/m^3: allowed > 0");
  if (!(local_damping >= 0.0 && local_damping < 1.0))
    throw_input("verification local damping ", local_damping, ": allowed [0, 1)");
  if (!(strain > 0.0 && strain <= 1e-3))
    throw_input("verification strain ", strain, ": allowed (0, 1e-3]");
}

namespace {

DemParameters dem_parameters(const CalibrationEntry& e, const Packing& packing, const Box3& box,
                             double density, double damping) {
  DemParameters p;
  p.beam = BeamMaterial{e.E_mu, e.nu_mu, e.r_mu};
  // The DE domain has the mass of the volume it fills (the paper's "automatic" density).
  p.density = automatic_density(density * box.size().prod(), packing.radius);
  p.local_damping = damping;
  p.contact = false; // nothing breaks: the beam network alone, as calibrated
  return p;
}

// A smooth 0 → 1 over [0, t1] (half cosine, tabulated): a ramp without a velocity jump
// excites the block's modes far less than a linear one.
TimeFunction smooth_ramp(double t1, double amplitude) {
  std::vector<double> t, v;
  for (int k = 0; k <= 40; ++k) {
    t.push_back(t1 * k / 40.0);
    v.push_back(amplitude * 0.5 * (1.0 - std::cos(std::numbers::pi * k / 40.0)));
  }
  return TimeFunction::table(std::move(t), std::move(v));
}

// The static test's supports (tension_test.hpp): end slabs driven axially, one sphere of the
// bottom slab near the axis held laterally, one far from it held along y.
struct Supports {
  std::vector<Index> bottom, top;
  Index p = -1, q = -1;
};

Supports supports(const Packing& packing, const Box3& box, double slab) {
  Supports s;
  const MatX3d& x = packing.position;
  double best = std::numeric_limits<double>::infinity();
  const Vec3 c = 0.5 * (box.lo + box.hi);
  for (Index i = 0; i < x.rows(); ++i) {
    if (x(i, 2) <= box.lo.z() + slab) {
      s.bottom.push_back(i);
      const double d2 = std::pow(x(i, 0) - c.x(), 2) + std::pow(x(i, 1) - c.y(), 2);
      if (d2 < best) best = d2, s.p = i;
    } else if (x(i, 2) >= box.hi.z() - slab) {
      s.top.push_back(i);
    }
  }
  if (s.p < 0 || s.top.empty()) throw_runtime("verification: an end slab is empty");
  best = -1.0;
  for (const Index i : s.bottom)
    if (std::abs(x(i, 0) - x(s.p, 0)) > best) best = std::abs(x(i, 0) - x(s.p, 0)), s.q = i;
  return s;
}

void quasi_static_tension(const CalibrationEntry& e, const VerifyOptions& o, VerifyResult& out) {
  BlockOptions bo;
  bo.particles = o.particles;
  bo.aspect = o.aspect;
  bo.threads = o.threads;
  const ReferenceBlock block = pack_reference_block(e.recipe, bo, o.seed);
  const DynamicTensionResult r =
      dynamic_tension_test(block.packing, block.box, BeamMaterial{e.E_mu, e.nu_mu, e.r_mu},
                           o.density, o.local_damping, o.strain, e.E, TensionTestOptions{});
  out.young = r.young;
  out.poisson = r.poisson;
  out.kinetic_ratio = r.kinetic_ratio;
  out.settled = r.settled;
  out.tension_steps = r.steps;
  out.tension_particles = block.packing.num_particles();
  out.young_error = (out.young - e.E) / e.E;
  out.poisson_error = out.poisson - e.nu;
  out.tension_pass = std::abs(out.young_error) <= 0.03 && std::abs(out.poisson_error) <= 0.02;
  log::info("verification, quasi-static tension: E = ", out.young, " Pa (", 100 * out.young_error,
            " %), nu = ", out.poisson, " (", out.poisson_error, "), kinetic/elastic ",
            out.kinetic_ratio, " after ", out.tension_steps, " steps");
}

void wave_speed(const CalibrationEntry& e, const VerifyOptions& o, VerifyResult& out) {
  BlockOptions bo;
  bo.particles = static_cast<Index>(std::llround(o.bar_length_factor * double(o.particles)));
  bo.aspect = o.bar_length_factor * o.aspect;
  bo.threads = o.threads;
  const ReferenceBlock bar = pack_reference_block(e.recipe, bo, o.seed + 1);
  const Packing& pk = bar.packing;
  const Box3& box = bar.box;
  DemModel model(pk, dem_parameters(e, pk, box, o.density, 0.0));
  const double r_mean = pk.radius.mean();
  const double length = box.size().z();
  const double c = std::sqrt(e.E / o.density);
  const double v0 = 1e-5 * c; // a strain of 1e-5 behind the front

  std::vector<Index> driven;
  for (Index i = 0; i < pk.num_particles(); ++i)
    if (pk.position(i, 2) <= box.lo.z() + r_mean) driven.push_back(i);
  KinematicBC drive("drive", driven);
  drive.velocity(2, TimeFunction::constant(v0));
  model.add_boundary_condition(drive);

  // Stations over the far half of the bar: near the driven end the front is still forming
  // (measured on the 3×10⁴-sphere bar: the half-crossing speed between 0.1 L and 0.5 L is
  // 6 % below the one between 0.5 L and 0.9 L).
  constexpr int stations = 6;
  std::vector<double> station_z(stations);
  std::vector<std::vector<Index>> slice(stations);
  // Slices of the loaded cluster (a rattler never moves).
  const std::vector<std::uint8_t> kept = largest_bonded_cluster(pk.num_particles(), pk.pairs);
  for (int s = 0; s < stations; ++s) {
    station_z[s] = box.lo.z() + (0.4 + 0.1 * s) * length;
    for (Index i = 0; i < pk.num_particles(); ++i)
      if (kept[i] && std::abs(pk.position(i, 2) - station_z[s]) <= r_mean) slice[s].push_back(i);
  }
  std::vector<double> arrival(stations, -1.0), previous(stations, 0.0);

  // Until the front's half-velocity point has passed the last station (before the reflection
  // from the free end comes back to it, at 1.1 L/c).
  const double dt = 0.8 * model.critical_time_step();
  const Index max_steps = static_cast<Index>(std::ceil(1.1 * length / c / dt));
  Progress progress("verification: wave in a bar", max_steps);
  for (Index k = 1; k <= max_steps && arrival.back() < 0.0; ++k) {
    model.step(dt);
    progress.tick();
    out.wave_steps = k;
    for (int s = 0; s < stations; ++s) {
      if (arrival[s] >= 0.0) continue;
      double v = 0.0;
      for (const Index i : slice[s]) v += model.particles().velocity(i, 2);
      v /= double(slice[s].size());
      if (v >= 0.5 * v0) // linear interpolation of the crossing within the step
        arrival[s] = model.time() - dt * (v - 0.5 * v0) / (v - previous[s]);
      previous[s] = v;
    }
  }
  progress.finish();
  out.bar_particles = pk.num_particles();
  out.wave_speed_expected = c;
  if (arrival.back() < 0.0) {
    out.wave_speed = 0.0;
    out.wave_error = -1.0;
  } else {
    // Least-squares slope of arrival time against position: 1/c.
    double zm = 0.0, tm = 0.0;
    for (int s = 0; s < stations; ++s) zm += station_z[s] / stations, tm += arrival[s] / stations;
    double szz = 0.0, szt = 0.0;
    for (int s = 0; s < stations; ++s) {
      szz += (station_z[s] - zm) * (station_z[s] - zm);
      szt += (station_z[s] - zm) * (arrival[s] - tm);
    }
    out.wave_speed = szz / szt;
    out.wave_error = (out.wave_speed - c) / c;
  }
  out.wave_pass = std::abs(out.wave_error) <= 0.05;
  log::info("verification, wave in a bar: c = ", out.wave_speed, " m/s against sqrt(E/rho) = ", c,
            " m/s (", 100 * out.wave_error, " %) after ", out.wave_steps, " steps");
}

} // namespace

DynamicTensionResult dynamic_tension_test(const Packing& pk, const Box3& box,
                                          const BeamMaterial& beam, double density,
                                          double local_damping, double strain,
                                          double young_estimate,
                                          const TensionTestOptions& geometry) {
  DemParameters p;
  p.beam = beam;
  p.density = automatic_density(density * box.size().prod(), pk.radius);
  p.local_damping = local_damping;
  p.contact = false; // nothing breaks: the beam network alone, as calibrated
  DemModel model(pk, p);
  const double r_mean = pk.radius.mean();
  const Supports s = supports(pk, box, geometry.end_slab * r_mean);
  const double length = box.size().z();
  const double transit = length / std::sqrt(young_estimate / density);
  const double t_ramp = 4.0 * transit;
  const double half_stretch = 0.5 * strain * length;
  KinematicBC bottom("bottom", s.bottom), top("top", s.top);
  bottom.displacement(2, smooth_ramp(t_ramp, -half_stretch));
  top.displacement(2, smooth_ramp(t_ramp, half_stretch));
  KinematicBC hold_p("support_p", {s.p}), hold_q("support_q", {s.q});
  hold_p.displacement(0, TimeFunction::constant(0.0)).displacement(1, TimeFunction::constant(0.0));
  hold_q.displacement(1, TimeFunction::constant(0.0));
  const Index bc_bottom = model.add_boundary_condition(bottom);
  const Index bc_top = model.add_boundary_condition(top);
  model.add_boundary_condition(hold_p);
  model.add_boundary_condition(hold_q);

  DynamicTensionResult out;
  const double dt = 0.8 * model.critical_time_step();
  // Ramp, then hold until the reaction has settled: the kinetic energy a small fraction of the
  // elastic one and the end reaction steady over a transit time.
  const Index max_steps = static_cast<Index>(std::ceil(60.0 * transit / dt));
  const Index check_every = std::max<Index>(1, static_cast<Index>(transit / dt));
  Progress bar("verification: quasi-static tension", max_steps);
  double last_force = 0.0;
  for (Index k = 1; k <= max_steps; ++k) {
    model.step(dt);
    bar.tick();
    out.steps = k;
    if (model.time() < t_ramp || k % check_every != 0) continue;
    const double force = 0.5 * (model.reaction(bc_top).z() - model.reaction(bc_bottom).z());
    out.kinetic_ratio = model.energies().kinetic() / model.energies().beam_elastic;
    // Residual vibration of kinetic energy K against elastic E shifts the measured stress by
    // at most ~√(K/E): 1e-5 keeps it below 0.3 %, a tenth of the 3 % being checked.
    out.settled = out.kinetic_ratio < 1e-5 && std::abs(force - last_force) < 1e-3 * force;
    last_force = force;
    if (out.settled) break;
  }
  bar.finish();
  if (!out.settled)
    log::warn("verification: the quasi-static tension did not settle within ", max_steps,
              " steps (kinetic/elastic energy ", out.kinetic_ratio,
              "): E and nu carry a dynamic error");

  // The static test's measure: spheres of the loaded cluster in the central part.
  const MatX3d u = model.particles().position - model.particles().reference;
  const std::vector<Index> fitted = central_particles(
      pk.position, pk.radius, box, geometry, largest_bonded_cluster(pk.num_particles(), pk.pairs));
  const Mat3 g = fit_displacement_gradient(pk.position, u, fitted);
  const Mat3 e = 0.5 * (g + g.transpose());
  const double force = 0.5 * (model.reaction(bc_top).z() - model.reaction(bc_bottom).z());
  out.young = force / (box.size().x() * box.size().y()) / e(2, 2);
  out.poisson = -0.5 * (e(0, 0) + e(1, 1)) / e(2, 2);
  return out;
}

VerifyResult verify_calibration(const CalibrationEntry& entry, const VerifyOptions& options) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  VerifyResult out;
  quasi_static_tension(entry, options, out);
  wave_speed(entry, options, out);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

} // namespace fdem::calibration
