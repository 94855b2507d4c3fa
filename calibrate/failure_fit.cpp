#include "calibrate/failure_fit.hpp"

#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/progress.hpp"

#include <cmath>
#include <exception>
#include <vector>

namespace fdem::calibration {

void StrengthOptions::validate() const {
  if (max_breaks < 1) throw_input("failure calibration: max breaks ", max_breaks, " must be >= 1");
  if (!(std::isfinite(stop_fraction) && stop_fraction > 0.0 && stop_fraction < 1.0))
    throw_input("failure calibration: stop fraction ", stop_fraction, ": allowed (0, 1)");
}

namespace {

StrengthSeed sequentially_linear(ReferenceEnsemble::Member& m, double E_mu, double r_mu,
                                 double nu_mu, const StrengthOptions& options) {
  const MatX3d& x = m.packing.position;
  const MatX2i& pairs = m.packing.pairs;
  const Index nb = pairs.rows();
  std::vector<double> length(static_cast<std::size_t>(nb));
  std::vector<Vec3> axis(static_cast<std::size_t>(nb));
  for (Index b = 0; b < nb; ++b) {
    const Vec3 d = x.row(pairs(b, 1)) - x.row(pairs(b, 0));
    length[b] = d.norm();
    axis[b] = d / length[b];
  }
  std::vector<std::uint8_t> broken(static_cast<std::size_t>(nb), 0);
  StrengthSeed s;
  for (Index k = 0; k < options.max_breaks; ++k) {
    ElasticResponse r;
    try {
      r = m.test->measure(E_mu, r_mu);
    } catch (const RuntimeError& e) {
      // The damaged block fell apart (a fragment without support): past the peak.
      log::debug("failure calibration, seed ", m.seed, ": stopped after ", k,
                 " breaks: ", e.what());
      s.reached_post_peak = s.peak_ratio > 0.0;
      break;
    }
    const auto& u = m.test->displacement();
    Index critical = -1;
    double strain_max = 0.0;
    for (Index b = 0; b < nb; ++b) {
      if (broken[b]) continue;
      const Index i = pairs(b, 0), j = pairs(b, 1);
      const double strain =
          (u.row(j).head<3>() - u.row(i).head<3>()).dot(axis[b].transpose()) / length[b];
      if (strain > strain_max) strain_max = strain, critical = b;
    }
    if (critical < 0 || !(r.stress > 0.0)) {
      s.reached_post_peak = s.peak_ratio > 0.0;
      break;
    }
    // At ε_f = 1 the next break happens at load factor 1/strain_max.
    const double ratio = r.stress / strain_max;
    if (k == 0) s.first_ratio = ratio;
    if (ratio > s.peak_ratio) {
      s.peak_ratio = ratio;
      s.peak_strain = r.strain_axial / strain_max;
      s.breaks_to_peak = k;
    } else if (ratio < options.stop_fraction * s.peak_ratio) {
      s.reached_post_peak = true;
      break;
    }
    const Index i = pairs(critical, 0), j = pairs(critical, 1);
    m.test->remove_beam(i, j,
                        unit_beam_tangents(x.row(i).transpose(), x.row(j).transpose(),
                                           m.packing.radius[i], m.packing.radius[j], nu_mu));
    broken[critical] = 1;
    s.breaks = k + 1;
  }
  return s;
}

} // namespace

StrengthResult fit_failure_strain(ReferenceEnsemble& ensemble, double E_mu, double r_mu,
                                  double strength_target, const StrengthOptions& options) {
  options.validate();
  if (!(std::isfinite(strength_target) && strength_target > 0.0))
    throw_input("target tensile strength ", strength_target, " Pa: allowed > 0");
  StrengthResult out;
  out.seeds.resize(ensemble.size());
  std::vector<std::exception_ptr> errors(ensemble.size());
  ensemble.set_cg_tolerance(1e-6);
  Progress bar("failure calibration (sequentially linear)", Index(ensemble.size()));
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t k = 0; k < ensemble.size(); ++k) {
    try {
      out.seeds[k] = sequentially_linear(ensemble.member(k), E_mu, r_mu, ensemble.nu_mu(), options);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }
  bar.update(Index(ensemble.size()));
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  double mean = 0.0, ss = 0.0;
  for (const StrengthSeed& s : out.seeds) {
    if (!s.reached_post_peak)
      log::warn("failure calibration: a block did not pass its peak within ", options.max_breaks,
                " breaks (", s.breaks, " done): its strength is a lower bound");
    mean += s.peak_ratio;
  }
  mean /= double(out.seeds.size());
  for (const StrengthSeed& s : out.seeds) ss += (s.peak_ratio - mean) * (s.peak_ratio - mean);
  const double spread = out.seeds.size() > 1 ? std::sqrt(ss / double(out.seeds.size() - 1)) : 0.0;
  out.failure_strain = strength_target / mean;
  out.strength_mean = out.failure_strain * mean;
  out.strength_spread = out.failure_strain * spread;
  for (std::size_t k = 0; k < out.seeds.size(); ++k)
    log::debug("failure calibration, seed ", ensemble.member(k).seed, ": peak after ",
               out.seeds[k].breaks_to_peak, " of ", out.seeds[k].breaks, " breaks, first break at ",
               out.seeds[k].first_ratio / out.seeds[k].peak_ratio, " of the peak");
  return out;
}

} // namespace fdem::calibration
