// cooker: fills a closed shell with bonded random-radius spheres and writes the
// packing file (shared/io/packing.hpp) with an XDMF beside it. A thin driver over
// fdem::cook (cooker/cook.hpp).
//
//   cooker --shell part.stl --radius-mean R --radius-spread S --seed K -o pack.h5
//          [--volume-fraction F] [--coordination C] [--coordination-scope all|bulk]
//          [...]   (cooker --help)

#include "cooker/cook.hpp"
#include "shared/config/cli.hpp"
#include "shared/io/atomic_file.hpp"
#include "shared/io/packing.hpp"
#include "shared/io/xdmf.hpp"
#include "shared/mesh/shell.hpp"
#include "shared/util/error.hpp"
#include "shared/util/input_file.hpp"
#include "shared/util/log.hpp"
#include "shared/util/main_guard.hpp"
#include "shared/util/progress.hpp"
#include "shared/util/threads.hpp"

#include <filesystem>
#include <memory>
#include <sstream>
#include <string>

namespace {

// The command-line options; each member's initial value is its option's default.
struct CookOptions {
  std::string shell, output;
  double radius_mean = 0, radius_spread = 0, radius_truncation = 2;
  std::string radius_distribution = "uniform";
  std::string coordination_scope = "all";
  std::int64_t seed = 0;
  double volume_fraction = 0.62, coordination = 6.2, bond_gap_factor = -1;
  double overlap_tolerance = 0.01;
  std::int64_t max_sweeps = 20000, max_particles = 50'000'000, quality_samples = -1;
  std::int64_t threads = 0;
  bool xdmf = true;

  static void declare(fdem::Section<CookOptions>& s) {
    using fdem::Range;
    s.string("shell", &CookOptions::shell, fdem::required, "closed shell to fill (STL, OBJ or OFF)")
        .metavar("file");
    s.string("output", &CookOptions::output, fdem::required, "packing file to write (.h5)")
        .short_name('o')
        .metavar("file");
    s.real("radius_mean", &CookOptions::radius_mean, fdem::required, Range::positive(),
           "mean sphere radius [m]");
    s.real("radius_spread", &CookOptions::radius_spread, fdem::required, Range::closed(0, 2),
           "relative spread: half-width (uniform) or std dev / mean (normal, lognormal)");
    s.choice("radius_distribution", &CookOptions::radius_distribution,
             {"uniform", "normal", "lognormal"}, "radius law");
    s.real("radius_truncation", &CookOptions::radius_truncation, Range::closed(0.5, 6),
           "normal/lognormal: keep radii within this many standard deviations");
    s.integer("seed", &CookOptions::seed, fdem::required, Range::non_negative(),
              "random seed; the same seed gives the same packing");
    s.real("volume_fraction", &CookOptions::volume_fraction, Range::closed(0.05, 0.64),
           "target bulk volume fraction");
    s.real("coordination", &CookOptions::coordination, Range::closed(0, 12),
           "target mean number of bonds per sphere (sets the bond gap factor)");
    s.choice("coordination_scope", &CookOptions::coordination_scope, {"all", "bulk"},
             "spheres over which --coordination is the mean: all, or bulk (centres at depth >= " +
                 std::to_string(int(fdem::bulk_depth_factor)) +
                 " mean radii below the wall; at least " + std::to_string(fdem::min_bulk_spheres) +
                 " of them); the gap factor found bonds every pair, wall spheres included");
    s.real("bond_gap_factor", &CookOptions::bond_gap_factor, Range::right_open(-1, 1),
           "bond pairs with gap <= factor * (r_i + r_j); negative: automatic from --coordination");
    s.real("overlap_tolerance", &CookOptions::overlap_tolerance, Range::closed(1e-4, 0.1),
           "largest allowed overlap, relative to the radius");
    s.integer("max_sweeps", &CookOptions::max_sweeps, Range::closed(1, 1e9),
              "relaxation sweeps before giving up");
    s.integer("max_particles", &CookOptions::max_particles, Range::closed(1, 1e12),
              "refuse requests needing more spheres than this");
    s.integer("quality_samples", &CookOptions::quality_samples, Range::closed(-1, 1e9),
              "Monte-Carlo points of the density profile; -1 automatic, 0 none");
    s.integer(
        "threads", &CookOptions::threads, Range::closed(0, 1024),
        "OpenMP threads (0: automatic, up to the cores idle at start); never changes the result");
    s.boolean("xdmf", &CookOptions::xdmf, "also write an .xdmf beside the .h5 for ParaView");
  }
};

// One bar per phase, replaced when the phase changes.
class PhaseProgress {
public:
  void operator()(std::string_view phase, double fraction) {
    if (phase != phase_) {
      if (bar_) bar_->finish();
      phase_ = std::string(phase);
      bar_ = std::make_unique<fdem::Progress>(phase_, 1000);
    }
    bar_->update(static_cast<std::int64_t>(fraction * 1000.0));
  }
  void finish() {
    if (bar_) bar_->finish();
    bar_.reset();
  }

private:
  std::string phase_;
  std::unique_ptr<fdem::Progress> bar_;
};

int run(int argc, char** argv) {
  CookOptions opt;
  fdem::CommandLine cli("cooker", "fill a closed shell with bonded random-radius spheres");
  cli.options(opt);
  if (!cli.parse(argc, argv)) return fdem::exit_ok;
  for (const auto& line : cli.echo()) fdem::log::info(line);

  const std::filesystem::path output(opt.output);
  fdem::require_regular_file(opt.shell, "shell (--shell)");
  std::filesystem::path xdmf = output;
  xdmf.replace_extension(".xdmf");
  if (fdem::same_file(output, opt.shell) || (opt.xdmf && fdem::same_file(xdmf, opt.shell)))
    fdem::throw_input("--output ", opt.output, ": it is the input shell ", opt.shell,
                      " (or its .xdmf would be); write the packing to another file (.h5)");
  fdem::check_writable(output);
  if (opt.xdmf) fdem::check_writable(xdmf);

  fdem::ShellReport shell_report;
  const fdem::Shell shell = fdem::read_shell(opt.shell, &shell_report);
  if (shell_report.reoriented)
    fdem::log::warn(opt.shell, ": the shell was inside-out; turned outward");
  if (shell_report.duplicate_vertices_merged > 0)
    fdem::log::info(opt.shell, ": merged ", shell_report.duplicate_vertices_merged,
                    " duplicate vertices");

  fdem::CookConfig cfg;
  cfg.radii.kind = fdem::radius_kind_from_string(opt.radius_distribution);
  cfg.radii.mean = opt.radius_mean;
  cfg.radii.spread = opt.radius_spread;
  cfg.radii.truncation = opt.radius_truncation;
  cfg.seed = static_cast<std::uint64_t>(opt.seed);
  cfg.volume_fraction = opt.volume_fraction;
  cfg.coordination = opt.coordination;
  cfg.coordination_scope = fdem::coordination_scope_from_string(opt.coordination_scope);
  if (opt.bond_gap_factor >= 0) cfg.bond_gap_factor = opt.bond_gap_factor;
  cfg.overlap_tolerance = opt.overlap_tolerance;
  cfg.max_sweeps = static_cast<int>(opt.max_sweeps);
  cfg.max_particles = opt.max_particles;
  cfg.quality_samples = opt.quality_samples;
  cfg.threads = static_cast<int>(opt.threads);
  fdem::warn_if_oversubscribed(opt.threads);
  PhaseProgress progress;
  cfg.progress = std::ref(progress);

  const fdem::CookResult result = fdem::cook(shell, cfg);
  progress.finish();
  for (const auto& w : result.warnings) fdem::log::warn(w);
  std::istringstream report(result.quality.to_text());
  for (std::string line; std::getline(report, line);) fdem::log::info(line);
  const auto& t = result.seconds;
  const auto s = [](double v) { return fdem::Progress::format_duration(v); };
  fdem::log::info("time: grid ", s(t.grid), ", seeding ", s(t.seeding), ", relaxation ",
                  s(t.relaxation), " (", result.relaxation.sweeps, " sweeps), bonding ",
                  s(t.bonding), ", quality ", s(t.quality), ", total ", s(t.total));

  fdem::write_packing(output, result.packing);
  fdem::log::info("wrote ", output.string(), ": ", result.packing.num_particles(), " spheres, ",
                  result.packing.num_bonds(), " bonds");
  if (opt.xdmf) {
    fdem::write_packing_xdmf(xdmf, output, result.packing);
    fdem::log::info("wrote ", xdmf.string());
  }
  return fdem::exit_ok;
}

} // namespace

int main(int argc, char** argv) {
  return fdem::run_main("cooker", argc, argv, run);
}
