// bench_calibrate: the calibrator's costs on the default recipe (Release build, idle
// machine for numbers worth quoting):
//   BM_AssembleStiffness/N  beam tangents assembled per second (A and B, one kernel AD each)
//   BM_TensionSolve/N       one CG tension test from the affine start, at r_mu = 0.32
//   BM_Calibration/N        the whole fit for E = 200 GPa, nu = 0.3: pack 4 seeds, scan,
//                           NLopt; counters report E_mu, r_mu and the seed spreads
// The yardstick for the solve: a CG iteration is one sparse product over the
// 2.6×10⁶ non-zeros of a 10⁴-sphere block (memory bound, ~30 MB per product).

#include "calibrate/micro_fit.hpp"
#include "shared/util/log.hpp"

#include <benchmark/benchmark.h>

#include <map>

namespace {

using namespace fdem;
using namespace fdem::calibration;

const ReferenceBlock& block(Index n) {
  static std::map<Index, ReferenceBlock> cache;
  auto it = cache.find(n);
  if (it == cache.end()) {
    BlockOptions o;
    o.particles = n;
    it = cache.emplace(n, pack_reference_block(recipe_by_name("default"), o, 1)).first;
  }
  return it->second;
}

void BM_AssembleStiffness(benchmark::State& state) {
  const ReferenceBlock& b = block(state.range(0));
  for (auto _ : state) {
    NetworkStiffness k =
        assemble_network_stiffness(b.packing.position, b.packing.radius, b.packing.pairs, 0.3);
    benchmark::DoNotOptimize(k.axial.valuePtr());
  }
  state.counters["beams/s"] = benchmark::Counter(double(b.packing.num_bonds()) * state.iterations(),
                                                 benchmark::Counter::kIsRate);
}
BENCHMARK(BM_AssembleStiffness)->Arg(10'000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TensionSolve(benchmark::State& state) {
  const ReferenceBlock& b = block(state.range(0));
  const NetworkStiffness k =
      assemble_network_stiffness(b.packing.position, b.packing.radius, b.packing.pairs, 0.3);
  TensionTestOptions o;
  o.solver = LinearSolver::conjugate_gradient;
  o.cg_tolerance = 1e-6;
  int iterations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    TensionTest t(k, b.packing.position, b.packing.radius, b.box, o);
    state.ResumeTiming();
    const ElasticResponse r = t.measure(5.7e12, 0.32);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.young);
  }
  state.counters["cg_iterations"] = iterations;
  state.counters["dofs"] = double(6 * b.packing.num_particles());
}
BENCHMARK(BM_TensionSolve)->Arg(3'000)->Arg(10'000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Calibration(benchmark::State& state) {
  log::set_level(log::Level::warn);
  BlockOptions block_options;
  block_options.particles = state.range(0);
  TensionTestOptions test;
  test.solver = LinearSolver::conjugate_gradient;
  FitResult fit;
  for (auto _ : state) {
    ReferenceEnsemble e =
        ReferenceEnsemble::pack(recipe_by_name("default"), block_options, test, 0.3, {1, 2, 3, 4});
    const NuRangeScan scan = scan_nu_range(e, ScanOptions{});
    fit = fit_micro_parameters(e, scan, 200e9, 0.3, FitOptions{});
  }
  state.counters["E_mu"] = fit.E_mu;
  state.counters["r_mu"] = fit.r_mu;
  state.counters["E_spread_rel"] = fit.achieved.young_spread / fit.achieved.young_mean;
  state.counters["nu_spread"] = fit.achieved.poisson_spread;
  state.counters["evaluations"] = fit.evaluations;
}
BENCHMARK(BM_Calibration)
    ->Arg(1'000)
    ->Arg(10'000)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

} // namespace

BENCHMARK_MAIN();
