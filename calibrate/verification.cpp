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
  // The DE domain has the mass of the volume it fills (DESIGN.md §2).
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
  const Packing& pk = block.packing;
  const Box3& box = block.box;
  DemModel model(pk, dem_parameters(e, pk, box, o.density, o.local_damping));
  const double r_mean = pk.radius.mean();
  const Supports s = supports(pk, box, 1.0 * r_mean);
  const double length = box.size().z();
  const double c = std::sqrt(e.E / o.density);
  const double transit = length / c;
  const double t_ramp = 4.0 * transit;
  const double half_stretch = 0.5 * o.strain * length;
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

  const double dt = 0.8 * model.critical_time_step();
  // Ramp, then hold until the reaction has settled: the kinetic energy a tiny fraction of the
  // elastic one and the end reaction steady over a transit time.
  const Index max_steps = static_cast<Index>(std::ceil(60.0 * transit / dt));
  const Index check_every = std::max<Index>(1, static_cast<Index>(transit / dt));
  Progress bar("verification: quasi-static tension", max_steps);
  double last_force = 0.0;
  for (Index k = 1; k <= max_steps; ++k) {
    model.step(dt);
    bar.tick();
    if (model.time() < t_ramp || k % check_every != 0) continue;
    const double force = 0.5 * (model.reaction(bc_top).z() - model.reaction(bc_bottom).z());
    const double kinetic = model.energies().kinetic(), elastic = model.energies().beam_elastic;
    out.kinetic_ratio = kinetic / elastic;
    const bool settled = out.kinetic_ratio < 1e-7 && std::abs(force - last_force) < 1e-4 * force;
    last_force = force;
    out.tension_steps = k;
    if (settled) break;
  }
  bar.finish();

  TensionTestOptions to;
  const MatX3d u = model.particles().position - model.particles().reference;
  const std::vector<Index> fitted = central_particles(pk.position, pk.radius, box, to);
  const Mat3 g = fit_displacement_gradient(pk.position, u, fitted);
  const Mat3 strain = 0.5 * (g + g.transpose());
  const double force = 0.5 * (model.reaction(bc_top).z() - model.reaction(bc_bottom).z());
  out.young = force / (box.size().x() * box.size().y()) / strain(2, 2);
  out.poisson = -0.5 * (strain(0, 0) + strain(1, 1)) / strain(2, 2);
  out.tension_particles = pk.num_particles();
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

  const double station_z[2] = {box.lo.z() + 0.3 * length, box.lo.z() + 0.7 * length};
  std::vector<Index> slice[2];
  for (int s = 0; s < 2; ++s)
    for (Index i = 0; i < pk.num_particles(); ++i)
      if (std::abs(pk.position(i, 2) - station_z[s]) <= r_mean) slice[s].push_back(i);
  const auto mean_of = [&](int station, const MatX3d& field) {
    double sum = 0.0;
    for (const Index i : slice[station]) sum += field(i, 2);
    return sum / double(slice[station].size());
  };

  // Run until the front is a quarter length past the far station and before the reflection
  // from the free end reaches it (at 1.3 L/c).
  const double dt = 0.8 * model.critical_time_step();
  const double t_end = 0.95 * length / c;
  const Index steps = static_cast<Index>(std::ceil(t_end / dt));
  double half_crossing[2] = {-1.0, -1.0}, previous[2] = {0.0, 0.0};
  Progress progress("verification: wave in a bar", steps);
  for (Index k = 1; k <= steps; ++k) {
    model.step(dt);
    progress.tick();
    for (int s = 0; s < 2; ++s) {
      if (half_crossing[s] >= 0.0) continue;
      const double v = mean_of(s, model.particles().velocity);
      if (v >= 0.5 * v0) half_crossing[s] = model.time() - dt * (v - 0.5 * v0) / (v - previous[s]);
      previous[s] = v;
    }
  }
  progress.finish();
  out.wave_steps = steps;
  // Behind the front the bar moves at the driven v0, so a station's displacement is
  // v0 (t − t_a): t_a is the arrival of the front's centroid, which travels at the
  // long-wavelength speed whatever the front's dispersive spreading (the half-velocity
  // crossing lags by a part of the spreading width that grows along the bar).
  const MatX3d u = model.particles().position - model.particles().reference;
  double arrival[2];
  for (int s = 0; s < 2; ++s) arrival[s] = model.time() - mean_of(s, u) / v0;
  out.bar_particles = pk.num_particles();
  out.wave_speed_expected = c;
  out.wave_speed = (station_z[1] - station_z[0]) / (arrival[1] - arrival[0]);
  out.wave_error = (out.wave_speed - c) / c;
  const double c_half = half_crossing[1] > half_crossing[0] && half_crossing[0] > 0.0
                            ? (station_z[1] - station_z[0]) / (half_crossing[1] - half_crossing[0])
                            : 0.0;
  log::debug("verification, wave: half-velocity crossings give ", c_half, " m/s");
  out.wave_pass = std::abs(out.wave_error) <= 0.05;
  log::info("verification, wave in a bar: c = ", out.wave_speed, " m/s against sqrt(E/rho) = ", c,
            " m/s (", 100 * out.wave_error, " %) after ", out.wave_steps, " steps");
}

} // namespace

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
