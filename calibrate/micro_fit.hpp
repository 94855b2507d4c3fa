#pragma once
// Fitting the micro parameters (E_μ, r_μ) of the cohesive beams to a target macroscopic
// (E, ν) at a given ν_μ (paper sec. 3), on an ensemble of reference blocks packed
// with different seeds so that the fit follows the recipe, not one packing's noise.
//
// WHY A 1-D FIT IS EXACT. K(E_μ, r_μ) = E_μ r_μ² (A + r_μ² B) (network_stiffness.hpp): the
// displacement field of the tension test depends on r_μ only, so ν(r_μ) does not depend on
// E_μ and E(E_μ, r_μ) = E_μ e(r_μ) exactly, e the block's modulus per unit E_μ. Averaging
// over seeds keeps both properties (the mean of E_μ e_s is E_μ times the mean of e_s). So
//   1. r_μ solves  ν̄(r_μ) = ν*   (ν̄ the seed mean): one unknown, found with NLopt;
//   2. E_μ = E*/ē(r_μ)            exactly, no iteration.
// A 2-D search over (E_μ, r_μ) would spend its evaluations rediscovering that E is linear
// in E_μ; the 1-D problem needs one linear solve per seed per evaluation.
//
// NLOPT. The root is found with NLOPT_LN_COBYLA, x = ln r_μ bounded by the scan's bracket,
// as a feasibility problem: a constant objective and the equality constraint
// ν̄(r_μ(x)) − ν* = 0. COBYLA models the constraint linearly from its last evaluations, which
// on a smooth monotone ν̄ is a safeguarded secant method, while the bounds keep it in the
// bracket; BOBYQA, the other bounded derivative-free local method, needs n ≥ 2. It stops when
// |ν̄ − ν*| ≤ nu_tolerance (checked in the constraint, ending through NLopt's forced stop).
// Each evaluation is one tension test per seed; the tests' reduced bases (tension_test.hpp)
// make the evaluations near the root almost free.
//
// REACHABLE RANGE. Before fitting, ν̄ is scanned on a log-spaced grid of r_μ; a target
// outside [min ν̄, max ν̄] is refused (InputError, exit 2) with the range in the message. The
// scan also brackets the root and gives the initial guess (interpolation in ln r_μ).

#include "calibrate/reference_block.hpp"
#include "calibrate/tension_test.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace fdem::calibration {

// Several reference blocks (one per seed), assembled and ready for tension tests.
class ReferenceEnsemble {
public:
  struct Member {
    std::uint64_t seed = 0;
    Packing packing;
    Box3 box;
    double cook_seconds = 0.0, assembly_seconds = 0.0;
    std::unique_ptr<TensionTest> test;
  };

  // Packs and assembles one block per seed (progress: seeds done of total).
  static ReferenceEnsemble pack(const CalibrationRecipe& recipe, const BlockOptions& block,
                                const TensionTestOptions& test, double nu_mu,
                                const std::vector<std::uint64_t>& seeds);
  // From given networks (tests: lattices, scaled packings).
  static ReferenceEnsemble from_packings(std::vector<Packing> packings, std::vector<Box3> boxes,
                                         const TensionTestOptions& test, double nu_mu);

  ReferenceEnsemble(ReferenceEnsemble&&) noexcept;
  ReferenceEnsemble& operator=(ReferenceEnsemble&&) noexcept;
  ~ReferenceEnsemble();

  struct Response {
    std::vector<ElasticResponse> members;
    double young_mean = 0.0, young_spread = 0.0; // spread: sample standard deviation (0 for 1)
    double poisson_mean = 0.0, poisson_spread = 0.0;
  };
  // One tension test per member at (E_μ, r_μ), members in parallel (OpenMP).
  Response measure(double E_mu, double r_mu);
  void set_cg_tolerance(double tolerance); // for the CG solver; Cholesky ignores it

  double nu_mu() const { return nu_mu_; }
  std::size_t size() const { return members_.size(); }
  const Member& member(std::size_t k) const { return *members_[k]; }
  Member& member(std::size_t k) { return *members_[k]; }
  Index mean_particles() const;
  Vec3 mean_block_size_in_radii() const; // box edges / mean radius, averaged
  Index solves() const { return solves_; }
  double solve_seconds() const { return solve_seconds_; }

private:
  ReferenceEnsemble() = default;
  std::vector<std::unique_ptr<Member>> members_;
  double nu_mu_ = 0.0;
  Index solves_ = 0;
  double solve_seconds_ = 0.0;
};

struct NuRangeScan {
  std::vector<double> r_mu;       // ascending
  std::vector<double> nu;         // seed-mean ν at r_μ
  std::vector<double> young_unit; // seed-mean E per unit E_μ at r_μ
  double nu_min() const;
  double nu_max() const;
};

struct ScanOptions {
  double r_mu_min = 0.1;
  double r_mu_max = 1.0;
  int points = 5;             // log-spaced, both ends included
  double cg_tolerance = 1e-4; // coarse: the scan only brackets
  void validate() const;
};

NuRangeScan scan_nu_range(ReferenceEnsemble& ensemble, const ScanOptions& options);

struct FitOptions {
  double nu_tolerance = 1e-5; // |ν̄ − ν*| at which the fit stops
  int max_evaluations = 40;   // each evaluation is one solve per seed
  double cg_tolerance = 1e-6; // relative residual (ν error measured ~1e-6 at 1e4 spheres)
  void validate() const;
};

struct FitResult {
  double E_mu = 0.0, r_mu = 0.0;
  ReferenceEnsemble::Response achieved; // at (E_μ, r_μ)
  int evaluations = 0;                  // NLopt evaluations (solves per seed)
  std::vector<double> r_history, nu_history;
};

// The message lists the reachable range; InputError if ν* is outside it (exit 2). RuntimeError
// if NLopt does not reach nu_tolerance within max_evaluations.
FitResult fit_micro_parameters(ReferenceEnsemble& ensemble, const NuRangeScan& scan,
                               double E_target, double nu_target, const FitOptions& options);

// "[0.12, 0.34] (scan of r_mu in [0.05, 1] ...)" for messages.
std::string describe_range(const NuRangeScan& scan);

// InputError unless ν* is within the scan's range.
void check_reachable(const NuRangeScan& scan, double nu_target, const std::string& recipe_name);

} // namespace fdem::calibration
