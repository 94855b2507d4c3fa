#pragma once
// The calibrate program as a library call:
//
//   calibrate --E 200e9 --nu 0.3 [--recipe NAME] [--cache data/calibrations.h5] [--json]
//   calibrate --list [--cache FILE]            keys in the cache
//   calibrate --show KEY [--json]              one entry
//
// A calibration first looks the key up in the cache (and returns the entry without
// recomputing unless --force), then refuses a ν out of the recipe's reachable range (from
// the cached scan if there is one, before packing anything), packs the seeds' reference
// blocks, fits (E_μ, r_μ) (micro_fit.hpp), optionally the beam failure strain for a target
// tensile strength (failure_fit.hpp), stores the entry and, with --verify, checks it by
// explicit dynamics (verification.hpp).

#include "shared/config/parameters.hpp"

#include <cstdint>
#include <iosfwd>
#include <string>

namespace fdem::calibration {

// The command-line options; each member's initial value is its option's default (declare()
// in calibrate.cpp takes it from here).
struct CalibrateOptions {
  double E = 0.0;   // target Young's modulus (Pa); 0: not given
  double nu = -1.0; // target Poisson ratio; −1: not given
  double nu_mu = 0.3;
  std::string recipe = "default";
  std::string cache = "data/calibrations.h5";
  bool json = false, list = false, force = false, verify = false;
  std::string show;
  std::int64_t particles = 10'000, seeds = 4, seed = 1;
  double aspect = 2.0;
  double r_mu_min = 0.1, r_mu_max = 1.0;
  std::int64_t scan_points = 5;
  double nu_tolerance = 1e-5;
  std::int64_t max_evaluations = 40;
  std::string solver = "cg";
  double end_slab = 1.0, central_fraction = 0.5, lateral_margin = 0.0;
  double strength = 0.0; // target tensile strength (Pa); 0: no failure calibration
  std::int64_t strength_particles = 3000;
  std::int64_t strength_max_breaks = 4000;
  std::int64_t verify_particles = 0; // 0: as --particles
  double verify_density = 7800.0;
  std::int64_t threads = 0;

  static void declare(Section<CalibrateOptions>& s);
};

// Runs the program on parsed options; results go to `out` (JSON with --json, else a
// human-readable summary), progress and logs to the log stream. InputError (exit 2) for bad
// usage, an out-of-reach target or a corrupt cache entry; RuntimeError (exit 1) when a solve
// or the fit fails.
int run_calibrate(const CalibrateOptions& options, const std::string& resolved_config,
                  std::ostream& out);

// The whole program: parses argv, echoes the options, runs, maps exceptions to exit codes
// (main_guard.hpp). calibrate/main.cpp is this one call.
int calibrate_main(int argc, char** argv);

} // namespace fdem::calibration
