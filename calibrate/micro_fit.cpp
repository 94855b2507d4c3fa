#include "calibrate/micro_fit.hpp"

#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/progress.hpp"
#include "shared/util/scoped_timer.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>

namespace fdem::calibration {

namespace {

void mean_and_spread(const std::vector<double>& v, double& mean, double& spread) {
  mean = 0.0;
  for (const double x : v) mean += x;
  mean /= double(v.size());
  double ss = 0.0;
  for (const double x : v) ss += (x - mean) * (x - mean);
  spread = v.size() > 1 ? std::sqrt(ss / double(v.size() - 1)) : 0.0;
}

std::unique_ptr<ReferenceEnsemble::Member>
make_member(Packing packing, const Box3& box, const TensionTestOptions& test, double nu_mu) {
  auto m = std::make_unique<ReferenceEnsemble::Member>();
  m->seed = packing.meta.seed;
  m->packing = std::move(packing);
  m->box = box;
  const ScopedTimer t;
  m->test = std::make_unique<TensionTest>(
      assemble_network_stiffness(m->packing.position, m->packing.radius, m->packing.pairs, nu_mu),
      m->packing.position, m->packing.radius, m->box, test);
  m->assembly_seconds = t.seconds();
  return m;
}

} // namespace

ReferenceEnsemble::ReferenceEnsemble(ReferenceEnsemble&&) noexcept = default;
ReferenceEnsemble& ReferenceEnsemble::operator=(ReferenceEnsemble&&) noexcept = default;
ReferenceEnsemble::~ReferenceEnsemble() = default;

ReferenceEnsemble ReferenceEnsemble::pack(const CalibrationRecipe& recipe,
                                          const BlockOptions& block, const TensionTestOptions& test,
                                          double nu_mu, const std::vector<std::uint64_t>& seeds) {
  if (seeds.empty()) throw_input("calibration: at least one seed is needed");
  ReferenceEnsemble e;
  e.nu_mu_ = nu_mu;
  Progress bar("packing reference blocks", Index(seeds.size()));
  for (const std::uint64_t seed : seeds) {
    ReferenceBlock b = pack_reference_block(recipe, block, seed);
    const double cook_seconds = b.cook_seconds;
    e.members_.push_back(make_member(std::move(b.packing), b.box, test, nu_mu));
    e.members_.back()->cook_seconds = cook_seconds;
    const Member& m = *e.members_.back();
    log::debug("seed ", seed, ": ", m.packing.num_particles(), " spheres, ", m.packing.num_bonds(),
               " beams, ", m.test->num_dropped(), " outside the largest cluster; cooked in ",
               m.cook_seconds, " s, assembled in ", m.assembly_seconds, " s");
    bar.tick();
  }
  return e;
}

ReferenceEnsemble ReferenceEnsemble::from_packings(std::vector<Packing> packings,
                                                   std::vector<Box3> boxes,
                                                   const TensionTestOptions& test, double nu_mu) {
  if (packings.empty() || packings.size() != boxes.size())
    throw_input("calibration ensemble: ", packings.size(), " packings and ", boxes.size(),
                " boxes (one each, at least one)");
  ReferenceEnsemble e;
  e.nu_mu_ = nu_mu;
  for (std::size_t k = 0; k < packings.size(); ++k)
    e.members_.push_back(make_member(std::move(packings[k]), boxes[k], test, nu_mu));
  return e;
}

ReferenceEnsemble::Response ReferenceEnsemble::measure(double E_mu, double r_mu) {
  Response r;
  r.members.resize(members_.size());
  // Members are independent: one solve per thread, results in member order.
  std::vector<std::exception_ptr> errors(members_.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t k = 0; k < members_.size(); ++k) {
    try {
      r.members[k] = members_[k]->test->measure(E_mu, r_mu);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  if (log::enabled(log::Level::debug))
    for (std::size_t k = 0; k < r.members.size(); ++k)
      log::debug("  seed ", members_[k]->seed, ", r_mu = ", r_mu, ": nu = ", r.members[k].poisson,
                 ", ", r.members[k].reduced_basis ? "reduced basis" : "CG", " (",
                 r.members[k].iterations, " iterations, basis ", r.members[k].basis_size, ", ",
                 r.members[k].seconds, " s)");
  std::vector<double> young, poisson;
  for (const ElasticResponse& m : r.members) {
    young.push_back(m.young);
    poisson.push_back(m.poisson);
    ++solves_;
    solve_seconds_ += m.seconds;
  }
  mean_and_spread(young, r.young_mean, r.young_spread);
  mean_and_spread(poisson, r.poisson_mean, r.poisson_spread);
  return r;
}

void ReferenceEnsemble::set_cg_tolerance(double tolerance) {
  for (const auto& m : members_) m->test->set_cg_tolerance(tolerance);
}

Index ReferenceEnsemble::mean_particles() const {
  Index n = 0;
  for (const auto& m : members_) n += m->packing.num_particles();
  return (n + Index(members_.size()) / 2) / Index(members_.size());
}

Vec3 ReferenceEnsemble::mean_block_size_in_radii() const {
  Vec3 s = Vec3::Zero();
  for (const auto& m : members_) s += m->box.size() / m->packing.radius.mean();
  return s / double(members_.size());
}

double NuRangeScan::nu_min() const {
  return *std::min_element(nu.begin(), nu.end());
}
double NuRangeScan::nu_max() const {
  return *std::max_element(nu.begin(), nu.end());
}

void ScanOptions::validate() const {
  if (!(std::isfinite(r_mu_min) && r_mu_min > 0.0 && std::isfinite(r_mu_max) &&
        r_mu_max > r_mu_min && r_mu_max <= 2.0))
    throw_input("r_mu scan [", r_mu_min, ", ", r_mu_max, "]: allowed 0 < min < max <= 2");
  if (points < 3 || points > 100) throw_input("r_mu scan points ", points, ": allowed 3 to 100");
}

void FitOptions::validate() const {
  if (!(std::isfinite(nu_tolerance) && nu_tolerance > 0.0 && nu_tolerance <= 0.01))
    throw_input("nu tolerance ", nu_tolerance, ": allowed (0, 0.01]");
  if (max_evaluations < 3 || max_evaluations > 1000)
    throw_input("max evaluations ", max_evaluations, ": allowed 3 to 1000");
}

NuRangeScan scan_nu_range(ReferenceEnsemble& ensemble, const ScanOptions& options) {
  options.validate();
  const int n = options.points;
  NuRangeScan scan;
  scan.r_mu.resize(n);
  scan.nu.resize(n);
  scan.young_unit.resize(n);
  for (int k = 0; k < n; ++k)
    scan.r_mu[k] =
        options.r_mu_min * std::pow(options.r_mu_max / options.r_mu_min, double(k) / (n - 1));
  // Coarse-to-fine order (ends, then midpoints): each solve enriches the tests' reduced
  // bases over the whole interval, so later points start close or need no CG at all.
  std::vector<int> order{n - 1, 0};
  std::vector<std::pair<int, int>> gaps{{0, n - 1}};
  while (!gaps.empty()) {
    std::vector<std::pair<int, int>> next;
    for (const auto& [a, b] : gaps)
      if (b - a > 1) {
        const int m = (a + b) / 2;
        order.push_back(m);
        next.emplace_back(a, m);
        next.emplace_back(m, b);
      }
    gaps = std::move(next);
  }
  ensemble.set_cg_tolerance(options.cg_tolerance);
  Progress bar("scanning nu(r_mu)", n);
  for (const int k : order) {
    const ReferenceEnsemble::Response resp = ensemble.measure(1.0, scan.r_mu[k]);
    scan.nu[k] = resp.poisson_mean;
    scan.young_unit[k] = resp.young_mean;
    log::debug("scan: r_mu = ", scan.r_mu[k], ": nu = ", resp.poisson_mean, " +- ",
               resp.poisson_spread, ", E/E_mu = ", resp.young_mean);
    bar.tick();
  }
  return scan;
}

std::string describe_range(const NuRangeScan& scan) {
  return cat("[", scan.nu_min(), ", ", scan.nu_max(), "] (r_mu from ", scan.r_mu.front(), " to ",
             scan.r_mu.back(), ")");
}

void check_reachable(const NuRangeScan& scan, double nu_target, const std::string& recipe_name) {
  if (nu_target < scan.nu_min() || nu_target > scan.nu_max())
    throw_input("target nu = ", nu_target, " is out of reach of packing recipe '", recipe_name,
                "': its reachable nu range is ", describe_range(scan));
}

FitResult fit_micro_parameters(ReferenceEnsemble& ensemble, const NuRangeScan& scan,
                               double E_target, double nu_target, const FitOptions& options) {
  options.validate();
  if (!(std::isfinite(E_target) && E_target > 0.0))
    throw_input("target E = ", E_target, " Pa: allowed > 0");

  // Bracket: the first scan interval where ν̄ − ν* changes sign (ν̄ decreases with r_μ for
  // beam networks, but the scan does not assume it).
  std::size_t k = 0;
  while (k + 1 < scan.r_mu.size() && (scan.nu[k] - nu_target) * (scan.nu[k + 1] - nu_target) > 0.0)
    ++k;
  if (k + 1 >= scan.r_mu.size())
    throw_input("target nu = ", nu_target, " is out of reach: the reachable nu range is ",
                describe_range(scan));
  const double x_lo = std::log(scan.r_mu[k]), x_hi = std::log(scan.r_mu[k + 1]);
  const double f_lo = scan.nu[k] - nu_target, f_hi = scan.nu[k + 1] - nu_target;
  const double x0 =
      f_lo == f_hi ? 0.5 * (x_lo + x_hi) : x_lo - f_lo * (x_hi - x_lo) / (f_hi - f_lo);

  FitResult out;
  struct Context {
    ReferenceEnsemble* ensemble;
    FitResult* out;
    double nu_target, tolerance, x0;
    double best_x = 0.0, best_gap = std::numeric_limits<double>::infinity();
    ReferenceEnsemble::Response best;
    std::exception_ptr error;
  } ctx{&ensemble,
        &out,
        nu_target,
        options.nu_tolerance,
        x0,
        0.0,
        std::numeric_limits<double>::infinity(),
        {},
        nullptr};

  nlopt::opt opt(nlopt::LN_COBYLA, 1);
  opt.set_lower_bounds(std::vector<double>{x_lo});
  opt.set_upper_bounds(std::vector<double>{x_hi});
  // Any feasible point will do: a constant objective leaves COBYLA's steps to the linearised
  // constraint (a secant step in 1-D).
  opt.set_min_objective([](unsigned, const double*, double*, void*) { return 0.0; }, nullptr);
  // The constraint does the work: one tension test per seed. Reaching the tolerance ends the
  // search through NLopt's forced stop; any other exception is kept and rethrown as it was.
  opt.add_equality_constraint(
      [](unsigned, const double* x, double*, void* data) {
        auto* c = static_cast<Context*>(data);
        try {
          const double r = std::exp(x[0]);
          ReferenceEnsemble::Response resp = c->ensemble->measure(1.0, r);
          const double gap = resp.poisson_mean - c->nu_target;
          c->out->r_history.push_back(r);
          c->out->nu_history.push_back(resp.poisson_mean);
          ++c->out->evaluations;
          log::debug("fit: r_mu = ", r, ": nu = ", resp.poisson_mean, " (", gap, " off)");
          if (std::abs(gap) < std::abs(c->best_gap)) {
            c->best_gap = gap;
            c->best_x = x[0];
            c->best = std::move(resp);
          }
          if (std::abs(gap) <= c->tolerance) throw nlopt::forced_stop();
          return gap;
        } catch (const nlopt::forced_stop&) {
          throw;
        } catch (...) {
          c->error = std::current_exception();
          throw nlopt::forced_stop();
        }
      },
      &ctx, 0.0);
  ensemble.set_cg_tolerance(options.cg_tolerance);
  opt.set_xtol_abs(1e-9);
  opt.set_maxeval(options.max_evaluations);
  // A tenth of the bracket: the interpolated start is usually close (measured on lattices and
  // packings: 9-11 evaluations to 1e-8 from 0.02, 0.1 or 0.25 of the bracket, fewest at 0.1).
  opt.set_initial_step(std::vector<double>{0.1 * (x_hi - x_lo)});
  std::vector<double> x{std::clamp(x0, x_lo, x_hi)};
  double f = 0.0;
  try {
    opt.optimize(x, f);
  } catch (const nlopt::forced_stop&) {
  } catch (const nlopt::roundoff_limited&) {
  }
  if (ctx.error) std::rethrow_exception(ctx.error);
  if (!(std::abs(ctx.best_gap) <= options.nu_tolerance))
    throw_runtime("calibration: the fit of nu did not reach the tolerance ", options.nu_tolerance,
                  " in ", out.evaluations, " evaluations (best nu ", nu_target + ctx.best_gap,
                  " at r_mu = ", std::exp(ctx.best_x), "); raise max evaluations");
  out.r_mu = std::exp(ctx.best_x);
  out.E_mu = E_target / ctx.best.young_mean; // E is E_μ times the unit-E_μ modulus: exact
  out.achieved = ensemble.measure(out.E_mu, out.r_mu);
  return out;
}

} // namespace fdem::calibration
