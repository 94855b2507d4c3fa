#include "solver/run/run_case.hpp"

#include "shared/config/parameters.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/progress.hpp"
#include "shared/util/scoped_timer.hpp"
#include "shared/util/stop_request.hpp"
#include "shared/util/threads.hpp"
#include "shared/util/version.hpp"
#include "solver/fem/element_quality.hpp"
#include "solver/output/results_writer.hpp"
#include "solver/run/checkpoint.hpp"
#include "solver/run/output_dir.hpp"
#include "solver/run/simulation.hpp"

#include <omp.h>

#include <sys/resource.h>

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

// The case to run: from the case file and overrides, or from a checkpoint.
struct RunInput {
  std::optional<Checkpoint> checkpoint;
  CaseFile c;
  std::string resolved;
  fs::path case_dir;
};

RunInput read_input(const RunOptions& options) {
  RunInput in;
  if (options.resume) {
    const fs::path from =
        options.resume_from.empty() ? checkpoint_path(options.output) : options.resume_from;
    in.checkpoint = read_checkpoint(from);
    in.c = parse_case_text<CaseFile>(in.checkpoint->header.config, from.string() + ":/config");
    in.resolved = in.checkpoint->header.config;
    in.case_dir = in.checkpoint->header.case_dir;
    check_results_belong(options.output, from, in.resolved, options.overwrite);
    log::info("resuming from ", from.string(), " at t = ", in.checkpoint->header.time, " s (step ",
              in.checkpoint->header.step, ")");
  } else {
    in.c = parse_case_file<CaseFile>(options.case_file, options.overrides);
    in.resolved = to_yaml(in.c);
    in.case_dir = fs::absolute(options.case_file.has_parent_path() ? options.case_file.parent_path()
                                                                   : fs::path("."));
    clear_stale_checkpoints(options.output, in.resolved, options.overwrite);
  }
  return in;
}

// The time loop over one Simulation: steps, divergence checks, outputs, events, the
// last good state kept in memory and the checkpoints.
class TimeLoop {
public:
  TimeLoop(const RunOptions& options, Simulation& sim, std::string resolved, fs::path case_dir)
      : options_(options), sim_(sim), cf_(sim.config()), resolved_(std::move(resolved)),
        case_dir_(std::move(case_dir)) {}

  // A new run (no checkpoint) or a resumed one; then the loop to the end time.
  void open(std::optional<Checkpoint>& ck);
  void run();
  RunSummary finish(Index n_fe_initial, int threads, const ScopedTimer& wall);

private:
  StateArchive snapshot() const;
  CheckpointHeader header() const;
  [[noreturn]] void diverge(const std::string& why);
  void check_step_count(double from) const;
  void check_checkpoint_interval() const;
  [[noreturn]] void stop_on(int signal);
  void check_energy();
  void outputs(bool last);
  void events();

  const RunOptions& options_;
  Simulation& sim_;
  const CaseFile& cf_;
  std::string resolved_;
  fs::path case_dir_;
  LoopState ls_;
  std::optional<ResultsWriter> writer_;
  StateArchive last_good_;
  CheckpointHeader last_good_header_;
  double snapshot_seconds_ = 0.0, checkpoint_seconds_ = 0.0, loop_seconds_ = 0.0;
  double event_seconds_ = 0.0; // the remeshing path: criterion checks, events, new step
};

void TimeLoop::open(std::optional<Checkpoint>& ck) {
  const double end_time = cf_.time.end_time;
  if (options_.checkpoint_every < 0 || !std::isfinite(options_.checkpoint_every))
    throw_input("--checkpoint-every: ", options_.checkpoint_every, " s (allowed >= 0, 0 for none)");
  ResultsMeta meta;
  meta.version = version();
  meta.config = resolved_;
  meta.seed = static_cast<std::uint64_t>(cf_.de.seed);
  if (ck) {
    sim_.restore_state(ck->state);
    ls_.restore(ck->state);
    check_checkpoint_interval();
    // A resumed run keeps the interval it was started with unless told otherwise.
    if (options_.checkpoint_every > 0) {
      ls_.checkpoint_every = options_.checkpoint_every;
      ls_.next_checkpoint = sim_.time() + ls_.checkpoint_every;
    }
    writer_.emplace(options_.output, meta, ck->state, "run/writer/", *ck->file, "/frames");
    ck->file.reset();
  } else {
    ls_.dt = sim_.stable_step();
    if (!std::isfinite(ls_.dt) || !(ls_.dt > 0))
      throw_input("no stable time step (dt = ", ls_.dt, " s; FE bound ", sim_.dt_fe(),
                  " s, DE bound ", sim_.dt_de(), " s): check material.density (",
                  cf_.material.density, " kg/m^3) and material.young (", cf_.material.young,
                  " Pa)");
    log::info("dt = ", ls_.dt, " s (FE bound ", sim_.dt_fe(), " s, DE bound ", sim_.dt_de(),
              " s, safety ", cf_.time.safety, ")");
    check_step_count(0.0);
    check_checkpoint_interval();
    const Index estimated_steps = static_cast<Index>(std::ceil(end_time / ls_.dt - 1e-9));
    ls_.history_every = cf_.output.history_every > 0 ? cf_.output.history_every
                                                     : std::max<Index>(1, estimated_steps / 2000);
    ls_.dt_min = ls_.dt;
    ls_.checkpoint_every = options_.checkpoint_every;
    ls_.next_checkpoint = ls_.checkpoint_every;
    writer_.emplace(options_.output, meta);
    sim_.start(ls_.dt);
    writer_->add_history(sim_.history_row());
    writer_->add_frame(sim_.frame());
    // What went in: the FE's books count its initial kinetic energy only from the first
    // step on, so it is taken from the state itself.
    ls_.initial_energy = std::max(sim_.budget().total(), sim_.mechanical_energy_now());
  }
  last_good_ = snapshot();
  last_good_header_ = header();
}

StateArchive TimeLoop::snapshot() const {
  StateArchive a;
  sim_.save_state(a);
  ls_.save(a);
  writer_->save_progress(a, "run/writer/");
  return a;
}

CheckpointHeader TimeLoop::header() const {
  CheckpointHeader h;
  h.version = version();
  h.config = resolved_;
  h.case_dir = case_dir_.string();
  h.seed = static_cast<std::uint64_t>(cf_.de.seed);
  h.time = sim_.time();
  h.step = ls_.steps;
  return h;
}

// end_time / dt steps from `from` on: refused past time.max_steps, before the run spends
// them (a step count in the billions is a typo, not a simulation).
void TimeLoop::check_step_count(double from) const {
  const double steps = (cf_.time.end_time - from) / ls_.dt;
  if (steps > static_cast<double>(cf_.time.max_steps))
    throw_input("time: the run needs about ", steps, " steps (end_time ", cf_.time.end_time, " s",
                from > 0 ? cat(" from t = ", from, " s") : std::string(), ", dt = ", ls_.dt,
                " s: FE bound ", sim_.dt_fe(), " s, DE bound ", sim_.dt_de(),
                " s), more than time.max_steps = ", cf_.time.max_steps,
                "; check end_time and the material, or raise time.max_steps");
}

// Between two steps, where the state is whole: a checkpoint if the run writes them, then
// the exit a shell expects for the signal (no results: the run did not finish).
void TimeLoop::stop_on(int signal) {
  std::string what =
      cat(StopRequest::name(signal), " at t = ", sim_.time(), " s (step ", ls_.steps, ")");
  if (ls_.checkpoint_every > 0) {
    write_checkpoint(checkpoint_path(options_.output), header(), snapshot(), *writer_);
    what +=
        cat("; checkpoint written: continue with `solver resume ", options_.output.string(), "`");
  } else {
    what += "; no checkpoint (a run started with --checkpoint-every T can be resumed)";
  }
  throw Interrupted(signal, what + "; no results written");
}

void TimeLoop::check_checkpoint_interval() const {
  if (options_.checkpoint_every > 0 && options_.checkpoint_every < ls_.dt)
    throw_input("--checkpoint-every: ", options_.checkpoint_every,
                " s is shorter than the time step ", ls_.dt,
                " s (allowed: 0 for none, or at least one step)");
}

void TimeLoop::diverge(const std::string& why) {
  const fs::path file = options_.output / "last_good.h5";
  std::string saved;
  try {
    write_checkpoint(file, last_good_header_, last_good_, *writer_);
    saved = cat("; the last good state (t = ", last_good_header_.time, " s, step ",
                last_good_header_.step, ") is in ", file.string(), " (solver resume ",
                options_.output.string(), " --checkpoint ", file.string(), ")");
  } catch (const std::exception& e) {
    saved = cat("; the last good state could not be saved: ", e.what());
  }
  throw Diverged(cat("divergence at step ", ls_.steps, ", t = ", sim_.time(), " s: ", why,
                     worst_places(sim_), saved));
}

void TimeLoop::check_energy() {
  const EnergyBudget b = sim_.budget();
  if (!std::isfinite(b.kinetic) || !std::isfinite(b.elastic) || !std::isfinite(b.external))
    diverge(cat("the energy is not finite (kinetic ", b.kinetic, " J, elastic ", b.elastic, " J)"));
  // A stable run holds at most what went in; the first steps after a start are skipped
  // because the FE's books lag one step behind its motion.
  const double input = std::abs(ls_.initial_energy) + std::abs(b.external) + std::abs(b.coupling);
  if (ls_.since_start > 10 && b.total() > 10.0 * input && b.total() > 0.0)
    diverge(cat("the energy grew to ", b.total(), " J, more than 10 times the ", input,
                " J that went in"));
  if (ls_.steps % 50 == 0 && sim_.fe_active() > 0) {
    const WorstElement we = worst_element(sim_.fe(), sim_.fe_state());
    if (we.element >= 0 && !(we.jacobian_ratio > 0.0))
      diverge(cat("element ", we.element, " is inverted (det J ratio ", we.jacobian_ratio, ")"));
  }
}

void TimeLoop::outputs(bool last) {
  const double end_time = cf_.time.end_time;
  const Index frames = cf_.output.frames;
  if (ls_.steps % ls_.history_every == 0 || last) {
    writer_->add_history(sim_.history_row());
    const EnergyBudget b = sim_.budget();
    ls_.energy_scale = std::max({ls_.energy_scale, b.total(), std::abs(b.external)});
    ls_.worst_residual = std::max(ls_.worst_residual, std::abs(b.residual));
  }
  if (frames > 0 && (last || sim_.time() >= end_time * static_cast<double>(ls_.next_frame) /
                                                static_cast<double>(frames))) {
    writer_->add_frame(sim_.frame());
    ++ls_.next_frame;
  }
}

void TimeLoop::events() {
  if (!cf_.remesh.enabled || ls_.steps % cf_.remesh.check_every != 0) return;
  const std::vector<EventRecord> records = sim_.remesh_if_needed(ls_.dt);
  for (const EventRecord& e : records) writer_->add_event(e);
  if (records.empty()) return;
  // The new DEs set the stable step from now on (sec. 2.1's variable step).
  const double dt_new = sim_.stable_step();
  if (dt_new < ls_.dt) {
    log::info("dt = ", dt_new, " s from t = ", sim_.time(), " s");
    ls_.dt = dt_new;
    ls_.dt_min = std::min(ls_.dt_min, ls_.dt);
    check_step_count(sim_.time());
    sim_.start(ls_.dt);
  }
  ls_.since_start = 0;
}

void TimeLoop::run() {
  const double end_time = cf_.time.end_time;
  // The last good state, kept in memory for a post-mortem checkpoint if the run diverges:
  // every 100 steps at most, and no more often than keeps its cost within 1 % of the loop
  // (docs/reliability.md).
  constexpr Index snapshot_every = 100;
  constexpr double snapshot_budget = 0.01;
  const ScopedTimer loop;
  const StopRequest stop;
  Progress bar("solve", 1000);
  bar.update(static_cast<std::int64_t>(1000.0 * sim_.time() / end_time));
  while (sim_.time() < end_time * (1.0 - 1e-12)) {
    const double h = std::min(ls_.dt, end_time - sim_.time());
    try {
      sim_.step(h);
    } catch (const Diverged&) {
      throw;
    } catch (const RuntimeError& e) {
      diverge(e.what()); // the DE model's own stability check
    }
    ++ls_.steps;
    ++ls_.since_start;
    check_energy();
    const bool last = sim_.time() >= end_time * (1.0 - 1e-12);
    outputs(last);
    // Events after the outputs: a row or frame then shows a consistent state (the FE's
    // energies are those of its last step until the next one).
    {
      ScopedTimer t(event_seconds_);
      events();
    }
    if (ls_.steps - last_good_header_.step >= snapshot_every &&
        snapshot_seconds_ <= snapshot_budget * loop.seconds()) {
      ScopedTimer t(snapshot_seconds_);
      last_good_ = snapshot();
      last_good_header_ = header();
    }
    if (ls_.checkpoint_every > 0 && (sim_.time() >= ls_.next_checkpoint || last)) {
      ScopedTimer t(checkpoint_seconds_);
      // The next multiple of the interval past now, computed rather than stepped to, so an
      // interval far below the time's resolution still moves on.
      ls_.next_checkpoint =
          std::max(std::nextafter(sim_.time(), std::numeric_limits<double>::infinity()),
                   ls_.checkpoint_every * (std::floor(sim_.time() / ls_.checkpoint_every) + 1.0));
      write_checkpoint(checkpoint_path(options_.output), header(), snapshot(), *writer_);
    }
    bar.update(static_cast<std::int64_t>(1000.0 * sim_.time() / end_time));
    if (const int sig = stop.signal(); sig != 0) stop_on(sig);
  }
  bar.finish();
  loop_seconds_ = loop.seconds();
}

// The process's peak resident memory so far.
double peak_memory_bytes() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return 1024.0 * static_cast<double>(ru.ru_maxrss); // kB on Linux
}

RunSummary TimeLoop::finish(Index n_fe_initial, int threads, const ScopedTimer& wall) {
  RunSummary out;
  out.steps = ls_.steps;
  out.dt = ls_.dt_min;
  out.energy_balance_error = ls_.energy_scale > 0 ? ls_.worst_residual / ls_.energy_scale : 0.0;
  out.n_fe = sim_.fe_active();
  out.n_de = sim_.de() ? sim_.de()->num_particles() : 0;
  out.n_beams = sim_.de() ? sim_.de()->num_beams() : 0;
  out.n_beams_broken = sim_.de() ? sim_.de()->num_broken_beams() : 0;
  out.n_events = sim_.num_events();
  out.worst_energy_jump = sim_.worst_energy_jump();
  out.wall_seconds = wall.seconds();

  Summary sm;
  sm.strings.emplace_back("title", cf_.title);
  sm.strings.emplace_back("version", version());
  sm.numbers = {{"n_fe_initial", static_cast<double>(n_fe_initial)},
                {"n_fe_final", static_cast<double>(out.n_fe)},
                {"n_de_final", static_cast<double>(out.n_de)},
                {"n_beams", static_cast<double>(out.n_beams)},
                {"n_beams_broken", static_cast<double>(out.n_beams_broken)},
                {"n_substitutions", static_cast<double>(out.n_events)},
                {"n_coupled_des", static_cast<double>(sim_.coupling().num_points())},
                {"energy_balance_error", out.energy_balance_error},
                {"max_energy_jump", out.worst_energy_jump},
                {"steps", static_cast<double>(out.steps)},
                {"dt", out.dt},
                {"dt_fe", sim_.dt_fe()},
                {"dt_de", sim_.dt_de()},
                {"template_des_packed", static_cast<double>(sim_.template_des_packed())},
                {"memory_peak_bytes", peak_memory_bytes()},
                {"threads", static_cast<double>(threads)},
                {"seed", static_cast<double>(cf_.de.seed)}};
  sm.arrays.emplace_back("substitution_times", sim_.event_times());
  sm.objects.emplace_back("wall_time_s", std::vector<std::pair<std::string, double>>{
                                             {"total", out.wall_seconds},
                                             {"packing", sim_.pack_seconds()},
                                             {"coupling_setup", sim_.coupling_seconds()},
                                             {"time_loop", loop_seconds_},
                                             {"events", event_seconds_},
                                             {"last_good_snapshots", snapshot_seconds_},
                                             {"checkpoints", checkpoint_seconds_}});
  writer_->finish(sm);
  log::info("done: ", out.steps, " steps in ", loop_seconds_, " s (", out.wall_seconds,
            " s in all), ", out.n_events, " substitutions; energy balance error ",
            out.energy_balance_error, "; results in ", options_.output.string());
  return out;
}

} // namespace

RunSummary run_case(const RunOptions& options) {
  const ScopedTimer wall;
  const OutputLock lock(options.output);
  RunInput in = read_input(options);
  for (const auto& line : echo_lines(in.c)) log::info(line);
  // A thread count the user gave holds from here: building the simulation may pack (the
  // template, an initial DE region), and the automatic count below needs the built model.
  if (options.threads > 0) omp_set_num_threads(static_cast<int>(options.threads));
  Simulation sim(std::move(in.c), in.case_dir);
  const CaseFile& cf = sim.config();
  const Index n_fe_initial = sim.fe().num_elements();
  const Index work_per_step =
      (sim.de() ? sim.de()->num_beams() + sim.de()->num_particles() : 0) + 8 * sim.fe_active();
  warn_if_oversubscribed(options.threads);
  const int threads = threads_for(std::max<Index>(work_per_step, cf.remesh.enabled ? 200000 : 0),
                                  options.threads > 0 ? options.threads : -idle_cores());
  omp_set_num_threads(threads);
  log::info("threads: ", threads, options.threads > 0 ? "" : " (automatic)");
  TimeLoop loop(options, sim, std::move(in.resolved), in.case_dir);
  loop.open(in.checkpoint);
  loop.run();
  return loop.finish(n_fe_initial, threads, wall);
}

} // namespace fdem
