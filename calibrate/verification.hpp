#pragma once
// `calibrate --verify`: the calibrated micro parameters checked by the explicit
// DEM solver (solver/dem/dem_model.hpp), on packings the fit never saw (new seeds).
//
// 1. QUASI-STATIC TENSION. The reference block with the static test's conditions (end slabs
//    driven axially, frictionless; the statically determinate lateral support), loaded by a
//    smooth ramp of the end displacements and held, with Cundall local damping, until the
//    kinetic energy has decayed; E and ν from the reaction and the affine fit of the central
//    displacements, exactly as the static test measures them. Pass: |E − E_cal|/E_cal ≤ 3 %,
//    |ν − ν_cal| ≤ 0.02.
// 2. LONGITUDINAL WAVE. A bar (the block's section, 3 times its length) packed with the recipe,
//    DE density set so that the bar has the mass ρ V of its shell (the paper's "automatic"
//    density), one end driven at a constant small velocity v₀ from rest, no damping. The
//    front's arrival at a station is the time the mean axial velocity of the spheres in a
//    thin slice reaches v₀/2; the speed is the least-squares slope of position against
//    arrival over six stations from 0.4 L to 0.9 L (nearer the driven end the front is still
//    forming: measured, the speed over 0.1–0.5 L is 6 % lower than over 0.5–0.9 L; an
//    arrival from the displacement behind the front, v₀ (t − t_a), did not converge: the
//    velocity behind the front approaches v₀ too slowly). Long-wavelength bar theory gives
//    √(E/ρ); pass within 5 %.

#include "calibrate/tension_test.hpp"
#include "shared/dem/beam_kernel.hpp"
#include "shared/io/calibration_cache.hpp"
#include "shared/io/packing.hpp"

#include <cstdint>

namespace fdem::calibration {

struct VerifyOptions {
  Index particles = 10'000; // tension block
  // The bar has the tension block's cross-section and `bar_length_factor` times its length,
  // so its surface layer weighs as in the calibration (a thinner bar is softer: the softer,
  // less coordinated layer along the walls takes a larger share of the section).
  double bar_length_factor = 3.0;
  std::uint64_t seed = 1000; // new seeds: seed (block), seed + 1 (bar)
  double density = 7800.0;   // macroscopic ρ (kg/m³)
  double aspect = 2.0;
  double local_damping = 0.7;
  double strain = 1e-4;
  int threads = 0;
  void validate() const;
};

struct VerifyResult {
  double young = 0.0, poisson = 0.0; // dynamic quasi-static
  double young_error = 0.0;          // relative to the entry's E
  double poisson_error = 0.0;        // absolute
  double kinetic_ratio = 0.0;        // kinetic / elastic energy at the measurement
  bool settled = false;              // kinetic/elastic < 1e-5 and the reaction steady
  Index tension_particles = 0, tension_steps = 0;
  double wave_speed = 0.0, wave_speed_expected = 0.0, wave_error = 0.0;
  Index bar_particles = 0, wave_steps = 0;
  double seconds = 0.0;
  bool tension_pass = false, wave_pass = false;
  bool pass() const { return tension_pass && wave_pass; }
};

VerifyResult verify_calibration(const CalibrationEntry& entry, const VerifyOptions& options);

// Check 1 on a given block (tests compare it with the static TensionTest on the same block):
// loaded along z, `young_estimate` sets the loading time scale (transit time L/√(E/ρ)), the
// geometry options (end slab, central fraction, lateral margin) are the static test's.
struct DynamicTensionResult {
  double young = 0.0, poisson = 0.0;
  double kinetic_ratio = 0.0; // kinetic / elastic energy at the end
  Index steps = 0;
  bool settled = false;
};
DynamicTensionResult dynamic_tension_test(const Packing& packing, const Box3& box,
                                          const BeamMaterial& beam, double density,
                                          double local_damping, double strain,
                                          double young_estimate,
                                          const TensionTestOptions& geometry);

} // namespace fdem::calibration
