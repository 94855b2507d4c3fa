#include "solver/run/run_case.hpp"

#include "shared/config/parameters.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/progress.hpp"
#include "shared/util/threads.hpp"
#include "shared/util/version.hpp"
#include "solver/output/results_writer.hpp"
#include "solver/run/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace fdem {

namespace {

namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace

std::string resolve_case(const fs::path& case_file, const std::vector<std::string>& overrides) {
  return to_yaml(parse_case_file<CaseFile>(case_file, overrides));
}

std::string case_file_reference() {
  return detail::reference_markdown(*spec_of<CaseFile>(), "Solver case file");
}

RunSummary run_case(const RunOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  CaseFile c = parse_case_file<CaseFile>(options.case_file, options.overrides);
  for (const auto& line : echo_lines(c)) log::info(line);
  const std::string resolved = to_yaml(c);
  const fs::path case_dir =
      options.case_file.has_parent_path() ? options.case_file.parent_path() : fs::path(".");
  Simulation sim(std::move(c), case_dir);
  const CaseFile& cf = sim.config();
  const Index n_fe_initial = sim.fe().num_elements();

  const Index work_per_step =
      (sim.de() ? sim.de()->num_beams() + sim.de()->num_particles() : 0) + 8 * sim.fe_active();
  const int threads = threads_for(std::max<Index>(work_per_step, cf.remesh.enabled ? 200000 : 0),
                                  options.threads > 0 ? options.threads : -idle_cores());
  omp_set_num_threads(threads);
  log::info("threads: ", threads, options.threads > 0 ? "" : " (automatic)");

  double dt = sim.stable_step();
  if (!std::isfinite(dt) || !(dt > 0)) throw_runtime("no stable time step (dt = ", dt, " s)");
  log::info("dt = ", dt, " s (FE bound ", sim.dt_fe(), " s, DE bound ", sim.dt_de(), " s, safety ",
            cf.time.safety, ")");
  const double end_time = cf.time.end_time;
  const Index frames = cf.output.frames;
  const Index estimated_steps = static_cast<Index>(std::ceil(end_time / dt - 1e-9));
  const Index history_every = cf.output.history_every > 0
                                  ? cf.output.history_every
                                  : std::max<Index>(1, estimated_steps / 2000);

  ResultsMeta meta;
  meta.version = version();
  meta.config = resolved;
  meta.seed = static_cast<std::uint64_t>(cf.de.seed);
  ResultsWriter writer(options.output, meta);

  sim.start(dt);
  double energy_scale = 0.0, worst_residual = 0.0;
  writer.add_history(sim.history_row());
  writer.add_frame(sim.frame());
  Index next_frame = 1, steps = 0;
  double dt_min = dt;
  const auto loop0 = std::chrono::steady_clock::now();
  Progress bar("solve", 1000);
  while (sim.time() < end_time * (1.0 - 1e-12)) {
    const double h = std::min(dt, end_time - sim.time());
    sim.step(h);
    ++steps;
    const bool last = sim.time() >= end_time * (1.0 - 1e-12);
    if (steps % history_every == 0 || last) {
      writer.add_history(sim.history_row());
      const EnergyBudget b = sim.budget();
      energy_scale = std::max({energy_scale, b.total(), std::abs(b.external)});
      worst_residual = std::max(worst_residual, std::abs(b.residual));
    }
    if (frames > 0 && (last || sim.time() >= end_time * static_cast<double>(next_frame) /
                                                 static_cast<double>(frames))) {
      writer.add_frame(sim.frame());
      ++next_frame;
    }
    // Events after the outputs: a row or frame then shows a consistent state (the FE's
    // energies are those of its last step until the next one).
    if (cf.remesh.enabled && steps % cf.remesh.check_every == 0) {
      const std::vector<EventRecord> events = sim.remesh_if_needed(dt);
      for (const EventRecord& e : events) writer.add_event(e);
      if (!events.empty()) {
        // The new DEs set the stable step from now on (sec. 2.1's variable step).
        const double dt_new = sim.stable_step();
        if (dt_new < dt) {
          log::info("dt = ", dt_new, " s from t = ", sim.time(), " s");
          dt = dt_new;
          dt_min = std::min(dt_min, dt);
          sim.start(dt);
        }
      }
    }
    bar.update(static_cast<std::int64_t>(1000.0 * sim.time() / end_time));
  }
  bar.finish();
  const double loop_seconds = seconds_since(loop0);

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
  out.wall_seconds = seconds_since(wall0);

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
                                             {"time_loop", loop_seconds}});
  writer.finish(sm);
  log::info("done: ", steps, " steps in ", loop_seconds, " s (", out.wall_seconds, " s in all), ",
            out.n_events, " substitutions; energy balance error ", out.energy_balance_error,
            "; results in ", options.output.string());
  return out;
}

} // namespace fdem
