#include "calibrate/calibrate.hpp"

#include "calibrate/failure_fit.hpp"
#include "calibrate/micro_fit.hpp"
#include "calibrate/range_scan_cache.hpp"
#include "calibrate/verification.hpp"
#include "shared/config/cli.hpp"
#include "shared/io/atomic_file.hpp"
#include "shared/io/calibration_cache.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/main_guard.hpp"
#include "shared/util/scoped_timer.hpp"
#include "shared/util/threads.hpp"
#include "shared/util/version.hpp"

#include <omp.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <numeric>
#include <ostream>
#include <sstream>
#include <system_error>
#include <vector>

namespace fdem::calibration {

void CalibrateOptions::declare(Section<CalibrateOptions>& s) {
  using O = CalibrateOptions;
  s.real("E", &O::E, Range::non_negative(),
         "target macroscopic Young's modulus [Pa] (needed to calibrate)");
  s.real("nu", &O::nu, Range::right_open(-1.0, 0.5),
         "target macroscopic Poisson ratio (needed to calibrate; -1: not given)");
  s.real("nu_mu", &O::nu_mu, Range::open(-1.0, 0.5), "beam Poisson ratio nu_mu");
  s.choice("recipe", &O::recipe, recipe_names(),
           "packing recipe: default (uniform radii +-25 %, mean coordination 6.2), bulk (the "
           "same, coordination 6.2 in the bulk), narrow (+-10 %), lognormal (25 % c.v.)");
  s.string("cache", &O::cache, "calibration cache file (HDF5)").metavar("file");
  s.boolean("json", &O::json, "print the entry as one JSON object on stdout");
  s.boolean("list", &O::list, "list the keys in the cache and exit");
  s.string("show", &O::show, "print the cache entry KEY and exit").metavar("KEY");
  s.boolean("force", &O::force, "recalibrate even if the cache has the entry");
  s.boolean("verify", &O::verify,
            "check the entry by explicit dynamics: quasi-static tension and wave speed");
  s.integer("particles", &O::particles, Range::closed(200, 2e6), "spheres per reference block");
  s.integer("seeds", &O::seeds, Range::closed(1, 64),
            "reference blocks (packing seeds) averaged by the fit");
  s.integer("seed", &O::seed, Range::non_negative(), "first packing seed");
  s.real("aspect", &O::aspect, Range::closed(1.0, 10.0),
         "reference block length / cross-section edge");
  s.real("r_mu_min", &O::r_mu_min, Range::open(0.0, 2.0),
         "smallest r_mu scanned (lower reaches higher nu, at a higher solve cost)");
  s.real("r_mu_max", &O::r_mu_max, Range::left_open(0.0, 2.0), "largest r_mu scanned");
  s.integer("scan_points", &O::scan_points, Range::closed(3, 100),
            "r_mu values of the reachable-nu scan (log-spaced)");
  s.real("nu_tolerance", &O::nu_tolerance, Range::left_open(0.0, 0.01),
         "stop the fit when |mean nu - target| is below this");
  s.integer("max_evaluations", &O::max_evaluations, Range::closed(3, 1000),
            "NLopt evaluations of the fit (one solve per seed each)");
  s.choice("solver", &O::solver, {"cg", "cholesky"},
           "linear solver of the static test: cg (Jacobi-preconditioned, warm-started) or "
           "cholesky (Eigen SimplicialLDLT; small blocks)");
  s.real("end_slab", &O::end_slab, Range::positive(),
         "end slabs driven axially, thickness in mean radii");
  s.real("central_fraction", &O::central_fraction, Range::left_open(0.0, 1.0),
         "part of the length whose displacements give the strain");
  s.real("lateral_margin", &O::lateral_margin, Range::non_negative(),
         "excluded from the strain fit near the lateral faces, in mean radii");
  s.real("strength", &O::strength, Range::non_negative(),
         "target macroscopic tensile strength [Pa]: calibrates the beam failure strain (0: no)");
  s.integer("strength_particles", &O::strength_particles, Range::closed(200, 2e6),
            "spheres per block of the failure calibration");
  s.integer("strength_max_breaks", &O::strength_max_breaks, Range::closed(1, 1e7),
            "beams broken at most per block by the failure calibration");
  s.integer("verify_particles", &O::verify_particles, Range::closed(0, 2e6),
            "spheres of the verification blocks (0: as --particles)");
  s.real("verify_density", &O::verify_density, Range::positive(),
         "macroscopic density of the verification's wave test [kg/m^3]");
  s.integer("threads", &O::threads, Range::closed(0, 1024),
            "OpenMP threads (0: default); never changes the result");
}

namespace {

void print_entry(std::ostream& out, const CalibrationEntry& e) {
  out << "key:              " << e.key << '\n'
      << "recipe:           " << e.recipe.name << " (" << e.recipe.radius_distribution
      << " radii, spread " << e.recipe.radius_spread << ", coordination "
      << e.recipe.coordination_target << " over " << e.recipe.coordination_scope
      << " spheres, cooker " << e.recipe.cooker_version << ")\n"
      << "target:           E = " << e.E_target << " Pa, nu = " << e.nu_target << '\n'
      << "micro parameters: E_mu = " << e.E_mu << " Pa, r_mu = " << e.r_mu
      << ", nu_mu = " << e.nu_mu << '\n'
      << "achieved:         E = " << e.E << " Pa (spread " << e.E_spread << "), nu = " << e.nu
      << " (spread " << e.nu_spread << ")\n"
      << "bond gap factor:  " << e.bond_gap_factor << " (spread " << e.bond_gap_factor_spread
      << ")\n"
      << "failure strain:   ";
  if (std::isnan(e.failure_strain))
    out << "not calibrated\n";
  else
    out << e.failure_strain << " (target strength " << e.tensile_strength_target << " Pa)\n";
  out << "reference blocks: " << e.n_seeds << " x " << e.n_particles << " spheres, "
      << e.block_size.x() << " x " << e.block_size.y() << " x " << e.block_size.z()
      << " mean radii\n"
      << "calibrated:       " << e.created << " by fdem " << e.version << '\n';
}

void print_verification(std::ostream& out, const VerifyResult& v, const CalibrationEntry& e) {
  out << "verification (explicit dynamics, new seeds):\n"
      << "  quasi-static tension, " << v.tension_particles << " spheres, " << v.tension_steps
      << " steps: E = " << v.young << " Pa (" << 100.0 * v.young_error << " % from " << e.E
      << "), nu = " << v.poisson << " (" << v.poisson_error << " from " << e.nu
      << "): " << (v.tension_pass ? "pass" : "FAIL") << " (allowed 3 %, 0.02)\n"
      << "  wave in a bar, " << v.bar_particles << " spheres, " << v.wave_steps
      << " steps: c = " << v.wave_speed << " m/s, sqrt(E/rho) = " << v.wave_speed_expected
      << " m/s (" << 100.0 * v.wave_error << " %): " << (v.wave_pass ? "pass" : "FAIL")
      << " (allowed 5 %)\n";
}

VerifyResult run_verification(const CalibrateOptions& o, const CalibrationEntry& e) {
  VerifyOptions vo;
  vo.particles = o.verify_particles > 0 ? o.verify_particles : o.particles;
  vo.seed = static_cast<std::uint64_t>(o.seed) + 1000;
  vo.density = o.verify_density;
  vo.aspect = o.aspect;
  vo.threads = static_cast<int>(o.threads);
  log::info("verifying by explicit dynamics on new packings (seeds ", vo.seed, ", ", vo.seed + 1,
            ")");
  return verify_calibration(e, vo);
}

// The entry as text or JSON, then, with --verify, its verification.
void report_entry(const CalibrateOptions& o, const CalibrationEntry& e, std::ostream& out) {
  if (o.json)
    out << to_json(e) << '\n';
  else
    print_entry(out, e);
  if (o.verify) {
    const VerifyResult v = run_verification(o, e);
    if (!o.json) print_verification(out, v, e);
    if (!v.pass()) throw_runtime("verification failed");
  }
}

// --list and --show: answered from the cache alone. False when neither was asked.
bool answer_from_cache(const CalibrateOptions& o, const CalibrationCache& cache,
                       std::ostream& out) {
  if (o.list) {
    for (const std::string& key : cache.keys()) out << key << '\n';
    return true;
  }
  if (o.show.empty()) return false;
  const std::optional<CalibrationEntry> e = cache.find(o.show);
  if (!e) throw_input(o.cache, ": no entry '", o.show, "' (calibrate --list shows the keys)");
  if (o.json)
    out << to_json(*e) << '\n';
  else
    print_entry(out, *e);
  return true;
}

// A cached entry for `key` that serves the request (with --strength, one that has its
// failure strain), reported; false when there is none or --force.
bool serve_cached(const CalibrateOptions& o, const CalibrationCache& cache, const std::string& key,
                  std::ostream& out) {
  if (o.force) return false;
  const std::optional<CalibrationEntry> e = cache.find(key);
  if (!e) return false;
  log::info("found in ", o.cache, ": ", key);
  const bool strength_ok = !(o.strength > 0.0) || (!std::isnan(e->failure_strain) &&
                                                   e->tensile_strength_target == o.strength);
  if (!strength_ok) {
    log::info("the cached entry has no failure strain for --strength ", o.strength,
              ": recalibrating");
    return false;
  }
  report_entry(o, *e, out);
  return true;
}

// The options of the blocks, the tension test, the ν scan and the fit, validated.
struct FitSetup {
  BlockOptions block;
  TensionTestOptions test;
  ScanOptions scan;
  FitOptions fit;
};

FitSetup fit_setup(const CalibrateOptions& o) {
  FitSetup f;
  f.block.particles = o.particles;
  f.block.aspect = o.aspect;
  f.block.threads = static_cast<int>(o.threads);
  f.test.solver = linear_solver_from_string(o.solver);
  f.test.end_slab = o.end_slab;
  f.test.central_fraction = o.central_fraction;
  f.test.lateral_margin = o.lateral_margin;
  f.scan.r_mu_min = o.r_mu_min;
  f.scan.r_mu_max = o.r_mu_max;
  f.scan.points = static_cast<int>(o.scan_points);
  f.fit.nu_tolerance = o.nu_tolerance;
  f.fit.max_evaluations = static_cast<int>(o.max_evaluations);
  f.block.validate();
  f.test.validate();
  f.scan.validate();
  f.fit.validate();
  return f;
}

ReferenceEnsemble pack_ensemble(const CalibrationRecipe& recipe, const FitSetup& f,
                                const CalibrateOptions& o,
                                const std::vector<std::uint64_t>& seeds) {
  ReferenceEnsemble ensemble = ReferenceEnsemble::pack(recipe, f.block, f.test, o.nu_mu, seeds);
  double cook_seconds = 0.0, assembly_seconds = 0.0;
  Index dropped = 0;
  for (std::size_t k = 0; k < ensemble.size(); ++k) {
    cook_seconds += ensemble.member(k).cook_seconds;
    assembly_seconds += ensemble.member(k).assembly_seconds;
    dropped += ensemble.member(k).test->num_dropped();
  }
  log::info(ensemble.size(), " reference blocks of ", ensemble.mean_particles(),
            " spheres (mean), ", dropped, " spheres outside the bonded cluster in all; packed in ",
            cook_seconds, " s, assembled in ", assembly_seconds, " s");
  return ensemble;
}

// The entry of a fit: targets, micro parameters, what they achieve over the seeds, and the
// ε the recipe's rule found (for packing regions alike with a fixed ε).
CalibrationEntry entry_of(const CalibrateOptions& o, const CalibrationRecipe& recipe,
                          const FitResult& fit, const ReferenceEnsemble& ensemble) {
  CalibrationEntry entry;
  entry.recipe = recipe;
  entry.nu_mu = o.nu_mu;
  entry.E_target = o.E;
  entry.nu_target = o.nu;
  entry.E_mu = fit.E_mu;
  entry.r_mu = fit.r_mu;
  entry.E = fit.achieved.young_mean;
  entry.nu = fit.achieved.poisson_mean;
  entry.E_spread = fit.achieved.young_spread;
  entry.nu_spread = fit.achieved.poisson_spread;
  std::vector<double> eps;
  for (std::size_t k = 0; k < ensemble.size(); ++k)
    eps.push_back(ensemble.member(k).packing.meta.quality.at("gap_factor"));
  const double mean = std::accumulate(eps.begin(), eps.end(), 0.0) / double(eps.size());
  double ss = 0.0;
  for (const double x : eps) ss += (x - mean) * (x - mean);
  entry.bond_gap_factor = mean;
  entry.bond_gap_factor_spread = eps.size() > 1 ? std::sqrt(ss / double(eps.size() - 1)) : 0.0;
  entry.n_particles = ensemble.mean_particles();
  entry.n_seeds = static_cast<Index>(ensemble.size());
  entry.block_size = ensemble.mean_block_size_in_radii();
  entry.version = version();
  return entry;
}

// --strength: the failure strain of blocks of --strength-particles for the fitted
// parameters, into the entry; its text for the entry's config. Returns the seconds.
double add_failure_strain(const CalibrateOptions& o, const CalibrationRecipe& recipe,
                          const FitSetup& f, const std::vector<std::uint64_t>& seeds,
                          CalibrationEntry& entry, std::ostream& text) {
  const ScopedTimer timer;
  BlockOptions sb = f.block;
  sb.particles = o.strength_particles;
  ReferenceEnsemble weak = ReferenceEnsemble::pack(recipe, sb, f.test, o.nu_mu, seeds);
  StrengthOptions so;
  so.max_breaks = o.strength_max_breaks;
  const StrengthResult s = fit_failure_strain(weak, entry.E_mu, entry.r_mu, o.strength, so);
  const double seconds = timer.seconds();
  entry.failure_strain = s.failure_strain;
  entry.tensile_strength_target = o.strength;
  text << "failure_strain_blocks: " << weak.size() << " x " << weak.mean_particles()
       << " spheres\nstrength_spread: " << s.strength_spread << '\n';
  log::info("failure strain ", s.failure_strain, " for a tensile strength of ", o.strength,
            " Pa (seed spread ", s.strength_spread, " Pa, ", seconds, " s)");
  return seconds;
}

} // namespace

int run_calibrate(const CalibrateOptions& o, const std::string& resolved_config,
                  std::ostream& out) {
  warn_if_oversubscribed(o.threads);
  if (o.threads > 0) omp_set_num_threads(static_cast<int>(o.threads));
  CalibrationCache cache = CalibrationCache::open(o.cache);
  if (answer_from_cache(o, cache, out)) return exit_ok;
  if (!(o.E > 0.0) || o.nu <= -1.0)
    throw_input("calibrate: give the target --E (Pa) and --nu, or --list, or --show KEY");
  if (!(o.r_mu_max > o.r_mu_min))
    throw_input("--r-mu-min ", o.r_mu_min, " must be below --r-mu-max ", o.r_mu_max);
  const CalibrationRecipe recipe = recipe_by_name(o.recipe);
  const std::string key = calibration_key(recipe, o.nu_mu, o.E, o.nu);
  const ScopedTimer total;
  if (serve_cached(o, cache, key, out)) return exit_ok;
  check_writable(o.cache); // before minutes of packing and fitting, not after
  const FitSetup setup = fit_setup(o);

  // Out of reach? Decided from the cached scan before any packing.
  const std::string scan_key =
      range_scan_key(recipe, o.nu_mu, setup.block, static_cast<std::uint64_t>(o.seed),
                     static_cast<int>(o.seeds), setup.scan, setup.test);
  std::optional<NuRangeScan> scan = find_range_scan(o.cache, scan_key);
  if (scan) {
    log::info("reachable nu range of recipe '", recipe.name, "' (cached): ", describe_range(*scan));
    check_reachable(*scan, o.nu, recipe.name);
  }
  std::vector<std::uint64_t> seeds(static_cast<std::size_t>(o.seeds));
  std::iota(seeds.begin(), seeds.end(), static_cast<std::uint64_t>(o.seed));
  const ScopedTimer pack_timer;
  ReferenceEnsemble ensemble = pack_ensemble(recipe, setup, o, seeds);
  const double pack_seconds = pack_timer.seconds();
  const ScopedTimer scan_timer;
  double scan_seconds = 0.0;
  if (!scan) {
    scan = scan_nu_range(ensemble, setup.scan);
    scan_seconds = scan_timer.seconds();
    log::info("reachable nu range of recipe '", recipe.name, "': ", describe_range(*scan), " (",
              scan_seconds, " s)");
    // The scan is kept for later requests, but a refused request creates no cache file.
    std::error_code ec;
    const bool cache_exists = std::filesystem::exists(o.cache, ec);
    try {
      check_reachable(*scan, o.nu, recipe.name);
    } catch (const InputError&) {
      if (cache_exists) put_range_scan(o.cache, scan_key, *scan);
      throw;
    }
    put_range_scan(o.cache, scan_key, *scan);
  }
  const ScopedTimer fit_timer;
  const FitResult fit = fit_micro_parameters(ensemble, *scan, o.E, o.nu, setup.fit);
  const double fit_seconds = fit_timer.seconds();
  log::info("fit: r_mu = ", fit.r_mu, ", E_mu = ", fit.E_mu, " Pa after ", fit.evaluations,
            " NLopt evaluations (", fit_seconds, " s)");

  CalibrationEntry entry = entry_of(o, recipe, fit, ensemble);
  std::ostringstream strength_text;
  const double strength_seconds =
      o.strength > 0.0 ? add_failure_strain(o, recipe, setup, seeds, entry, strength_text) : 0.0;
  std::ostringstream config;
  config << resolved_config << "scan_seconds: " << scan_seconds
         << "\nfit_evaluations: " << fit.evaluations << '\n'
         << strength_text.str();
  entry.config = config.str();
  cache.put(entry);
  const std::optional<CalibrationEntry> stored = cache.find(key);
  FDEM_ASSERT(stored.has_value());
  log::info("stored in ", o.cache, " (", total.seconds(), " s in all: packing ", pack_seconds,
            " s, scan ", scan_seconds, " s, fit ", fit_seconds, " s, failure ", strength_seconds,
            " s; ", ensemble.solves(), " static solves)");
  report_entry(o, *stored, out);
  return exit_ok;
}

int calibrate_main(int argc, char** argv) {
  return run_main("calibrate", argc, argv, [](int ac, char** av) {
    CalibrateOptions opt;
    CommandLine cli("calibrate",
                    "fit the beam micro parameters E_mu, r_mu to a target E, nu on packed "
                    "reference blocks; keep a calibration cache");
    cli.options(opt);
    if (!cli.parse(ac, av)) return exit_ok;
    std::ostringstream resolved;
    for (const std::string& line : cli.echo()) {
      log::info(line);
      resolved << line << '\n';
    }
    return run_calibrate(opt, resolved.str(), std::cout);
  });
}

} // namespace fdem::calibration
