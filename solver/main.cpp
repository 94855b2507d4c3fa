// solver: adaptive FEM/DEM explicit dynamics. A thin driver over fdem::run_case
// (solver/run/run_case.hpp).
//
//   solver run case.yaml -o out/ [--set section.key=value ...]   the main job
//   solver resume out/ [--checkpoint FILE]    continue from out/checkpoint.h5
//   solver check case.yaml [--set ...]        print the resolved case and exit
//   solver reference                          markdown reference of the case file
#include "shared/config/cli.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/main_guard.hpp"
#include "solver/run/run_case.hpp"

#include <iostream>
#include <string>
#include <vector>

// GCC 12 at -O2 reports std::optional<std::variant<...>> in the declared defaults as
// maybe-uninitialized when the declare functions are inlined here (a known false positive
// of that warning with optional/variant); the same declarations elsewhere compile clean.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace {

struct RunArgs {
  std::string case_file, output;
  std::vector<std::string> set;
  std::int64_t threads = 0;
  double checkpoint_every = 0.0;
  bool overwrite = false;
  static void declare(fdem::Section<RunArgs>& s) {
    s.string("case", &RunArgs::case_file, fdem::required, "case file (YAML)")
        .positional()
        .metavar("case.yaml");
    s.string("output", &RunArgs::output, fdem::required,
             "output directory (results.h5, results.xdmf, summary.json)")
        .short_name('o')
        .metavar("dir");
    s.strings("set", &RunArgs::set, "override a case-file key: section.key=value (repeatable)")
        .metavar("key=value");
    s.integer("threads", &RunArgs::threads, fdem::Range::closed(0, 1024),
              "OpenMP threads (0: automatic, 1 for small runs, else the cores idle at start); "
              "never changes the results");
    s.real("checkpoint-every", &RunArgs::checkpoint_every, fdem::Range::at_least(0.0),
           "simulated time between checkpoints to <dir>/checkpoint.h5 (0: none); "
           "`solver resume <dir>` continues from the last one")
        .metavar("seconds");
    s.boolean("overwrite", &RunArgs::overwrite,
              "remove a checkpoint of another case found in <dir> instead of refusing to run");
  }
};

struct ResumeArgs {
  std::string output, checkpoint;
  std::int64_t threads = 0;
  double checkpoint_every = 0.0;
  bool overwrite = false;
  static void declare(fdem::Section<ResumeArgs>& s) {
    s.string("output", &ResumeArgs::output, fdem::required,
             "output directory of the run to continue (holds checkpoint.h5)")
        .positional()
        .metavar("dir");
    s.string("checkpoint", &ResumeArgs::checkpoint,
             "checkpoint file to continue from (default <dir>/checkpoint.h5; e.g. "
             "<dir>/last_good.h5 after a divergence)")
        .metavar("file");
    s.integer("threads", &ResumeArgs::threads, fdem::Range::closed(0, 1024),
              "OpenMP threads (0: automatic); never changes the results");
    s.real("checkpoint-every", &ResumeArgs::checkpoint_every, fdem::Range::at_least(0.0),
           "simulated time between further checkpoints (0: none)")
        .metavar("seconds");
    s.boolean("overwrite", &ResumeArgs::overwrite,
              "replace results.h5 of another case than the checkpoint's instead of refusing");
  }
};

struct CheckArgs {
  std::string case_file;
  std::vector<std::string> set;
  static void declare(fdem::Section<CheckArgs>& s) {
    s.string("case", &CheckArgs::case_file, fdem::required, "case file (YAML)")
        .positional()
        .metavar("case.yaml");
    s.strings("set", &CheckArgs::set, "override a case-file key: section.key=value (repeatable)")
        .metavar("key=value");
  }
};

struct NoArgs {
  static void declare(fdem::Section<NoArgs>&) {}
};

int run(int argc, char** argv) {
  RunArgs run_args;
  ResumeArgs resume_args;
  CheckArgs check_args;
  NoArgs none;
  fdem::CommandLine cli("solver", "adaptive FEM/DEM explicit dynamics of brittle fracture");
  cli.command("run", "run a case: solver run case.yaml -o out/", run_args);
  cli.command("resume", "continue a checkpointed run: solver resume out/", resume_args);
  cli.command("check", "print the resolved case file (defaults and overrides applied)", check_args);
  cli.command("reference", "print the markdown reference of every case-file key", none);
  if (!cli.parse(argc, argv)) return fdem::exit_ok;
  if (cli.command() == "reference") {
    std::cout << fdem::case_file_reference();
    return fdem::exit_ok;
  }
  if (cli.command() == "check") {
    std::cout << fdem::resolve_case(check_args.case_file, check_args.set);
    return fdem::exit_ok;
  }
  for (const auto& line : cli.echo()) fdem::log::info(line);
  fdem::RunOptions options;
  if (cli.command() == "resume") {
    options.resume = true;
    options.output = resume_args.output;
    options.resume_from = resume_args.checkpoint;
    options.threads = static_cast<int>(resume_args.threads);
    options.checkpoint_every = resume_args.checkpoint_every;
    options.overwrite = resume_args.overwrite;
    fdem::run_case(options);
    return fdem::exit_ok;
  }
  options.checkpoint_every = run_args.checkpoint_every;
  options.overwrite = run_args.overwrite;
  options.case_file = run_args.case_file;
  options.output = run_args.output;
  options.overrides = run_args.set;
  options.threads = static_cast<int>(run_args.threads);
  fdem::run_case(options);
  return fdem::exit_ok;
}

} // namespace

int main(int argc, char** argv) {
  return fdem::run_main("solver", argc, argv, run);
}
