#pragma once
// The beam failure threshold for a target macroscopic tensile strength, by
// sequentially linear analysis (SLA) of the tension test with breakage.
//
// The beams break by the paper's criterion (eq. 47, 49): axial strain (l − l₀)/l₀ > ε_f; in
// the small-strain limit of the tension test, s_b = (u_j − u_i)·n_b/l_b per unit imposed
// load. The structure is linear between breaks, so for the current set of intact beams the
// next beam to break is the one with the largest s_b, at load factor ε_f / max s_b, where the
// block carries σ = ε_f σ₁/max s_b (σ₁ its stress per unit load). SLA removes that beam,
// re-solves and repeats; the block's strength is the largest σ of the sequence. Every σ of
// the sequence is proportional to ε_f (the order of breaks does not depend on it), so one
// SLA run at ε_f = 1 gives the ratio P = max_k σ₁,k / max_b s_b,k, and
//   ε_f = σ_t / P̄   (P̄ the seed mean)
// is exact for the quasi-static, linear-elastic-brittle block, without iterating.
//
// Limits: SLA is the quasi-static limit (no inertia, no rate effects, no contact of broken
// beams in compression: in tension they separate); strength in a brittle lattice is a
// weakest-link property and falls slowly with block size, so the recipe's value is for the
// block size it was calibrated on (stored in the entry's config).

#include "calibrate/micro_fit.hpp"

#include <vector>

namespace fdem::calibration {

struct StrengthOptions {
  Index max_breaks = 4000; // per seed
  // Stop once σ has fallen below this fraction of the peak: the SLA sequence is a sawtooth
  // whose early drops can exceed 20 % before a higher peak (measured: a stop at 0.8 ended one
  // seed after 10 breaks at a peak found after 1; run on, its peak came after 46).
  double stop_fraction = 0.5;
  void validate() const;
};

struct StrengthSeed {
  double peak_ratio = 0.0;        // P = max σ at ε_f = 1 (Pa)
  double first_ratio = 0.0;       // σ at the first break, ε_f = 1 (Pa)
  double peak_strain = 0.0;       // macroscopic strain at the peak, ε_f = 1
  Index breaks_to_peak = 0;       // beams broken before the peak
  Index breaks = 0;               // beams broken in all
  bool reached_post_peak = false; // σ fell below stop_fraction · peak before max_breaks
};

struct StrengthResult {
  double failure_strain = 0.0;  // ε_f
  double strength_mean = 0.0;   // ε_f P̄ = σ_t by construction (Pa)
  double strength_spread = 0.0; // ε_f × standard deviation of P over seeds (Pa)
  std::vector<StrengthSeed> seeds;
};

// Breaks beams in the ensemble's blocks (they are consumed: their tests end damaged).
StrengthResult fit_failure_strain(ReferenceEnsemble& ensemble, double E_mu, double r_mu,
                                  double strength_target, const StrengthOptions& options);

} // namespace fdem::calibration
