#include "solver/run/run_case.hpp"

#include "shared/config/parameters.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/progress.hpp"
#include "shared/util/scoped_timer.hpp"
#include "shared/util/threads.hpp"
#include "shared/util/version.hpp"
#include "solver/fem/element_quality.hpp"
#include "solver/output/results_writer.hpp"
#include "solver/run/checkpoint.hpp"
#include "solver/run/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace fdem {

namespace {

namespace fs = std::filesystem;

} // namespace

std::string resolve_case(const fs::path& case_file, const std::vector<std::string>& overrides) {
  return to_yaml(parse_case_file<CaseFile>(case_file, overrides));
}

std::string case_file_reference() {
  return detail::reference_markdown(*spec_of<CaseFile>(), "Solver case file");
}

namespace {

// The time loop's own counters, saved with the simulation in each checkpoint.
struct LoopState {
  Index steps = 0, next_frame = 1, history_every = 1, since_start = 0;
  double dt = 0.0, dt_min = 0.0, energy_scale = 0.0, worst_residual = 0.0;
  double next_checkpoint = 0.0, initial_energy = 0.0;
  double checkpoint_every = 0.0;

  void save(StateArchive& a) const {
    a.put_index("run/steps", steps);
    a.put_index("run/next_frame", next_frame);
    a.put_index("run/history_every", history_every);
    a.put_index("run/since_start", since_start);
    a.put_scalar("run/dt", dt);
    a.put_scalar("run/dt_min", dt_min);
    a.put_scalar("run/energy_scale", energy_scale);
    a.put_scalar("run/worst_residual", worst_residual);
    a.put_scalar("run/next_checkpoint", next_checkpoint);
    a.put_scalar("run/initial_energy", initial_energy);
    a.put_scalar("run/checkpoint_every", checkpoint_every);
  }
  void restore(const StateArchive& a) {
    steps = a.index("run/steps");
    next_frame = a.index("run/next_frame");
    history_every = a.index("run/history_every");
    since_start = a.index("run/since_start");
    dt = a.scalar("run/dt");
    dt_min = a.scalar("run/dt_min");
    energy_scale = a.scalar("run/energy_scale");
    worst_residual = a.scalar("run/worst_residual");
    next_checkpoint = a.scalar("run/next_checkpoint");
    initial_energy = a.scalar("run/initial_energy");
    checkpoint_every = a.scalar("run/checkpoint_every");
    if (!(dt > 0) || history_every < 1 || steps < 0)
      throw_input("checkpoint: the time loop's counters are damaged (dt = ", dt, ")");
  }
};

// Where a diverging state is worst: the fastest (or non-finite) FE node and DE, the most
// distorted FE element.
std::string worst_places(const Simulation& sim) {
  std::string out;
  // The row with the largest |v| among those `take` accepts; a non-finite v or x wins.
  const auto fastest = [](const MatX3d& v, const MatX3d& x, const auto& take) {
    std::pair<Index, double> best{-1, -1.0};
    for (Index i = 0; i < v.rows(); ++i) {
      if (!take(i)) continue;
      const double s = v.row(i).norm();
      if (!std::isfinite(s) || !std::isfinite(x.row(i).norm()))
        return std::pair<Index, double>{i, std::numeric_limits<double>::infinity()};
      if (s > best.second) best = {i, s};
    }
    return best;
  };
  const FemState& fs = sim.fe_state();
  const auto [node, vmax] = fastest(
      fs.v, fs.u, [&](Index i) { return fs.node_active[static_cast<std::size_t>(i)] != 0; });
  if (node >= 0)
    out += cat("; fastest FE node ", node, " at (", fs.u.row(node) + sim.fe().mesh.nodes.row(node),
               ") |v| = ", vmax, " m/s");
  const WorstElement we = worst_element(sim.fe(), fs);
  if (we.element >= 0)
    out += cat("; most distorted element ", we.element, " (det J ratio ", we.jacobian_ratio, ")");
  if (sim.de()) {
    const ParticleState& ps = sim.de()->particles();
    const auto [p, dmax] = fastest(ps.velocity, ps.position, [](Index) { return true; });
    if (p >= 0)
      out += cat("; fastest DE ", p, " at (", ps.position.row(p), ") |v| = ", dmax, " m/s");
  }
  return out;
}

struct Diverged : RuntimeError {
  using RuntimeError::RuntimeError;
};

} // namespace

RunSummary run_case(const RunOptions& options) {
  const ScopedTimer wall;
  std::optional<Checkpoint> ck;
  CaseFile c;
  std::string resolved;
  fs::path case_dir;
  if (options.resume) {
    const fs::path from =
        options.resume_from.empty() ? checkpoint_path(options.output) : options.resume_from;
    ck = read_checkpoint(from);
    c = parse_case_text<CaseFile>(ck->header.config, from.string() + ":/config");
    resolved = ck->header.config;
    case_dir = ck->header.case_dir;
    log::info("resuming from ", from.string(), " at t = ", ck->header.time, " s (step ",
              ck->header.step, ")");
  } else {
    c = parse_case_file<CaseFile>(options.case_file, options.overrides);
    resolved = to_yaml(c);
    case_dir = fs::absolute(options.case_file.has_parent_path() ? options.case_file.parent_path()
                                                                : fs::path("."));
  }
  for (const auto& line : echo_lines(c)) log::info(line);
  Simulation sim(std::move(c), case_dir);
  const CaseFile& cf = sim.config();
  const Index n_fe_initial = sim.fe().num_elements();

  const Index work_per_step =
      (sim.de() ? sim.de()->num_beams() + sim.de()->num_particles() : 0) + 8 * sim.fe_active();
  const int threads = threads_for(std::max<Index>(work_per_step, cf.remesh.enabled ? 200000 : 0),
                                  options.threads > 0 ? options.threads : -idle_cores());
  omp_set_num_threads(threads);
  log::info("threads: ", threads, options.threads > 0 ? "" : " (automatic)");

  const double end_time = cf.time.end_time;
  const Index frames = cf.output.frames;
  if (options.checkpoint_every < 0 || !std::isfinite(options.checkpoint_every))
    throw_input("--checkpoint-every: ", options.checkpoint_every, " s (allowed >= 0, 0 for none)");
  LoopState ls;

  ResultsMeta meta;
  meta.version = version();
  meta.config = resolved;
  meta.seed = static_cast<std::uint64_t>(cf.de.seed);
  std::optional<ResultsWriter> writer;
  if (ck) {
    sim.restore_state(ck->state);
    ls.restore(ck->state);
    // A resumed run keeps the interval it was started with unless told otherwise.
    if (options.checkpoint_every > 0) {
      ls.checkpoint_every = options.checkpoint_every;
      ls.next_checkpoint = sim.time() + ls.checkpoint_every;
    }
    writer.emplace(options.output, meta, ck->state, "run/writer/", *ck->file, "/frames");
    ck->file.reset();
  } else {
    ls.dt = sim.stable_step();
    if (!std::isfinite(ls.dt) || !(ls.dt > 0))
      throw_runtime("no stable time step (dt = ", ls.dt, " s)");
    log::info("dt = ", ls.dt, " s (FE bound ", sim.dt_fe(), " s, DE bound ", sim.dt_de(),
              " s, safety ", cf.time.safety, ")");
    const Index estimated_steps = static_cast<Index>(std::ceil(end_time / ls.dt - 1e-9));
    ls.history_every = cf.output.history_every > 0 ? cf.output.history_every
                                                   : std::max<Index>(1, estimated_steps / 2000);
    ls.dt_min = ls.dt;
    ls.checkpoint_every = options.checkpoint_every;
    ls.next_checkpoint = ls.checkpoint_every;
    writer.emplace(options.output, meta);
    sim.start(ls.dt);
    writer->add_history(sim.history_row());
    writer->add_frame(sim.frame());
    ls.initial_energy = sim.budget().total();
  }

  const auto snapshot = [&] {
    StateArchive a;
    sim.save_state(a);
    ls.save(a);
    writer->save_progress(a, "run/writer/");
    return a;
  };
  const auto header = [&] {
    CheckpointHeader h;
    h.version = version();
    h.config = resolved;
    h.case_dir = case_dir.string();
    h.seed = static_cast<std::uint64_t>(cf.de.seed);
    h.time = sim.time();
    h.step = ls.steps;
    return h;
  };
  // The last good state, kept in memory for a post-mortem checkpoint if the run diverges:
  // every 100 steps at most, and no more often than keeps its cost within 1 % of the loop
  // (a snapshot of a 94k-DE model took 0.54 s against 0.076 s a step: 7 % at every 100).
  constexpr Index snapshot_every = 100;
  constexpr double snapshot_budget = 0.01;
  StateArchive last_good = snapshot();
  CheckpointHeader last_good_header = header();
  const auto diverge = [&](const std::string& why) {
    const fs::path file = options.output / "last_good.h5";
    std::string saved;
    try {
      write_checkpoint(file, last_good_header, last_good, *writer);
      saved = cat("; the last good state (t = ", last_good_header.time, " s, step ",
                  last_good_header.step, ") is in ", file.string(), " (solver resume ",
                  options.output.string(), " --checkpoint ", file.string(), ")");
    } catch (const std::exception& e) {
      saved = cat("; the last good state could not be saved: ", e.what());
    }
    throw Diverged(cat("divergence at step ", ls.steps, ", t = ", sim.time(), " s: ", why,
                       worst_places(sim), saved));
  };

  double snapshot_seconds = 0.0, checkpoint_seconds = 0.0;
  const ScopedTimer loop;
  Progress bar("solve", 1000);
  bar.update(static_cast<std::int64_t>(1000.0 * sim.time() / end_time));
  while (sim.time() < end_time * (1.0 - 1e-12)) {
    const double h = std::min(ls.dt, end_time - sim.time());
    try {
      sim.step(h);
    } catch (const Diverged&) {
      throw;
    } catch (const RuntimeError& e) {
      diverge(e.what()); // the DE model's own stability check
    }
    ++ls.steps;
    ++ls.since_start;
    {
      const EnergyBudget b = sim.budget();
      if (!std::isfinite(b.kinetic) || !std::isfinite(b.elastic) || !std::isfinite(b.external))
        diverge(
            cat("the energy is not finite (kinetic ", b.kinetic, " J, elastic ", b.elastic, " J)"));
      // A stable run holds at most what went in; the first steps after a start are
      // skipped because the FE's books lag one step behind its motion.
      const double input =
          std::abs(ls.initial_energy) + std::abs(b.external) + std::abs(b.coupling);
      if (ls.since_start > 10 && b.total() > 10.0 * input && b.total() > 0.0)
        diverge(cat("the energy grew to ", b.total(), " J, more than 10 times the ", input,
                    " J that went in"));
      if (ls.steps % 50 == 0 && sim.fe_active() > 0) {
        const WorstElement we = worst_element(sim.fe(), sim.fe_state());
        if (we.element >= 0 && !(we.jacobian_ratio > 0.0))
          diverge(
              cat("element ", we.element, " is inverted (det J ratio ", we.jacobian_ratio, ")"));
      }
    }
    const bool last = sim.time() >= end_time * (1.0 - 1e-12);
    if (ls.steps % ls.history_every == 0 || last) {
      writer->add_history(sim.history_row());
      const EnergyBudget b = sim.budget();
      ls.energy_scale = std::max({ls.energy_scale, b.total(), std::abs(b.external)});
      ls.worst_residual = std::max(ls.worst_residual, std::abs(b.residual));
    }
    if (frames > 0 && (last || sim.time() >= end_time * static_cast<double>(ls.next_frame) /
                                                 static_cast<double>(frames))) {
      writer->add_frame(sim.frame());
      ++ls.next_frame;
    }
    // Events after the outputs: a row or frame then shows a consistent state (the FE's
    // energies are those of its last step until the next one).
    if (cf.remesh.enabled && ls.steps % cf.remesh.check_every == 0) {
      const std::vector<EventRecord> events = sim.remesh_if_needed(ls.dt);
      for (const EventRecord& e : events) writer->add_event(e);
      if (!events.empty()) {
        // The new DEs set the stable step from now on (sec. 2.1's variable step).
        const double dt_new = sim.stable_step();
        if (dt_new < ls.dt) {
          log::info("dt = ", dt_new, " s from t = ", sim.time(), " s");
          ls.dt = dt_new;
          ls.dt_min = std::min(ls.dt_min, ls.dt);
          sim.start(ls.dt);
        }
        ls.since_start = 0;
      }
    }
    if (ls.steps - last_good_header.step >= snapshot_every &&
        snapshot_seconds <= snapshot_budget * loop.seconds()) {
      const ScopedTimer t(snapshot_seconds);
      last_good = snapshot();
      last_good_header = header();
    }
    if (ls.checkpoint_every > 0 && (sim.time() >= ls.next_checkpoint || last)) {
      const ScopedTimer t(checkpoint_seconds);
      while (ls.next_checkpoint <= sim.time()) ls.next_checkpoint += ls.checkpoint_every;
      write_checkpoint(checkpoint_path(options.output), header(), snapshot(), *writer);
    }
    bar.update(static_cast<std::int64_t>(1000.0 * sim.time() / end_time));
  }
  bar.finish();
  const Index steps = ls.steps;
  const double dt_min = ls.dt_min;
  const double energy_scale = ls.energy_scale, worst_residual = ls.worst_residual;
  const double loop_seconds = loop.seconds();

  RunSummary out;
  out.steps = steps;
  out.dt = dt_min;
  out.energy_balance_error = energy_scale > 0 ? worst_residual / energy_scale : 0.0;
  out.n_fe = sim.fe_active();
  out.n_de = sim.de() ? sim.de()->num_particles() : 0;
  out.n_beams = sim.de() ? sim.de()->num_beams() : 0;
  out.n_beams_broken = sim.de() ? sim.de()->num_broken_beams() : 0;
  out.n_events = sim.num_events();
  out.worst_energy_jump = sim.worst_energy_jump();
  out.wall_seconds = wall.seconds();

  Summary sm;
  sm.strings.emplace_back("title", cf.title);
  sm.strings.emplace_back("version", version());
  sm.numbers = {{"n_fe_initial", static_cast<double>(n_fe_initial)},
                {"n_fe_final", static_cast<double>(out.n_fe)},
                {"n_de_final", static_cast<double>(out.n_de)},
                {"n_beams", static_cast<double>(out.n_beams)},
                {"n_beams_broken", static_cast<double>(out.n_beams_broken)},
                {"n_substitutions", static_cast<double>(out.n_events)},
                {"n_coupled_des", static_cast<double>(sim.coupling().num_points())},
                {"energy_balance_error", out.energy_balance_error},
                {"max_energy_jump", out.worst_energy_jump},
                {"steps", static_cast<double>(steps)},
                {"dt", dt_min},
                {"dt_fe", sim.dt_fe()},
                {"dt_de", sim.dt_de()},
                {"threads", static_cast<double>(threads)},
                {"seed", static_cast<double>(cf.de.seed)}};
  sm.arrays.emplace_back("substitution_times", sim.event_times());
  sm.objects.emplace_back("wall_time_s", std::vector<std::pair<std::string, double>>{
                                             {"total", out.wall_seconds},
                                             {"packing", sim.pack_seconds()},
                                             {"coupling_setup", sim.coupling_seconds()},
                                             {"time_loop", loop_seconds},
                                             {"last_good_snapshots", snapshot_seconds},
                                             {"checkpoints", checkpoint_seconds}});
  writer->finish(sm);
  log::info("done: ", steps, " steps in ", loop_seconds, " s (", out.wall_seconds, " s in all), ",
            out.n_events, " substitutions; energy balance error ", out.energy_balance_error,
            "; results in ", options.output.string());
  return out;
}

} // namespace fdem
