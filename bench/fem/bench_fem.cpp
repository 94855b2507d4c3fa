// bench_fem: H8 element updates per second per core (an H8
// update with 8 Gauss points is ~5,000 flops, limit ~2×10⁶ per second per
// core), with 1 and 2 OpenMP threads, and the 800-element case of the 1D bar
// oracle (tests/solver/fem/test_bar_oracle.cpp runs 50 and 200).
//
// Counters: h8_updates_per_s (rate), fraction_of_limit = rate / (threads ·
// 2×10⁶). Run from a Release build on an idle machine:
//   build/h-fem-rel/bin/bench_fem --benchmark_counters_tabular=true

#include "shared/mesh/generators.hpp"
#include "solver/fem/central_difference.hpp"

#include <benchmark/benchmark.h>
#include <omp.h>

#include <numbers>
#include <random>

namespace fdem {
namespace {

constexpr double limit_per_core = 2e6;

// Moves the interior nodes of a box by up to `fraction` of a cell, so that no
// two elements share a shape (nothing a compiler or cache could exploit).
void distort_interior(VolumeMesh& m, const Vec3& lo, const Vec3& hi, double cell, double fraction) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> d(-fraction * cell, fraction * cell);
  for (Index i = 0; i < m.num_nodes(); ++i) {
    const Vec3 p = m.nodes.row(i).transpose();
    if (((p - lo).array().abs() < 1e-12).any() || ((p - hi).array().abs() < 1e-12).any()) continue;
    for (int c = 0; c < 3; ++c) m.nodes(i, c) += d(rng);
  }
}

struct Problem {
  FemModel model;
  FemState state;
};

// 40³ distorted bricks (64,000 H8, 68,921 nodes: 15 MB of element buffers and
// geometry, well outside the caches) with a random displacement field.
Problem& h8_problem() {
  static Problem p = [] {
    const Vec3 lo(0, 0, 0), hi(0.4, 0.4, 0.4);
    VolumeMesh mesh = make_box(lo, hi, {40, 40, 40}, ElementType::H8);
    distort_interior(mesh, lo, hi, 0.01, 0.2);
    FemModel model =
        make_fem_model(std::move(mesh), elastic_material(210e9, 0.3, 7850.0),
                       {BoundaryCondition::fixed("clamp", NodeSelector::named("xmin"))});
    FemState state = make_state(model);
    std::mt19937 rng(2);
    std::normal_distribution<double> d(0.0, 1e-6);
    for (Index i = 0; i < state.u.size(); ++i) state.u.data()[i] = d(rng);
    return Problem{std::move(model), std::move(state)};
  }();
  return p;
}

void set_counters(benchmark::State& st, Index elements, int threads) {
  const double updates = double(elements) * double(st.iterations());
  st.counters["h8_updates_per_s"] = benchmark::Counter(updates, benchmark::Counter::kIsRate);
  st.counters["fraction_of_limit"] =
      benchmark::Counter(updates / (limit_per_core * threads), benchmark::Counter::kIsRate);
  st.counters["threads"] = threads;
}

// The element kernel alone on one element's data (in cache): the compute bound.
void BM_H8Kernel(benchmark::State& st) {
  Problem& p = h8_problem();
  const H8Geometry& g = p.model.h8[1234];
  double u[8][3], f[8][3];
  for (int a = 0; a < 8; ++a)
    for (int i = 0; i < 3; ++i) u[a][i] = 1e-6 * (a + 1) * (i + 2);
  const double lambda = p.model.material.lambda(), mu = p.model.material.mu();
  for (auto _ : st) {
    h8_internal_force(g, u, lambda, mu, f);
    benchmark::DoNotOptimize(f);
    benchmark::ClobberMemory();
    u[0][0] += 1e-12;
  }
  set_counters(st, 1, 1);
}
BENCHMARK(BM_H8Kernel);

// Internal forces of the whole mesh: gather, kernel, per-element buffer,
// per-node gather in fixed order.
void BM_H8InternalForce(benchmark::State& st) {
  const int threads = static_cast<int>(st.range(0));
  omp_set_num_threads(threads);
  Problem& p = h8_problem();
  for (auto _ : st) {
    compute_internal_force(p.model, p.state);
    benchmark::DoNotOptimize(p.state.f_int.data());
  }
  set_counters(st, p.model.num_elements(), threads);
}
BENCHMARK(BM_H8InternalForce)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// A whole central-difference step (eq. 3–7 with energies and reactions).
void BM_H8Step(benchmark::State& st) {
  const int threads = static_cast<int>(st.range(0));
  omp_set_num_threads(threads);
  Problem& p = h8_problem();
  const double dt = 1e-3 * critical_time_step(p.model, p.state); // keeps the field bounded
  for (auto _ : st) step(p.model, p.state, dt);
  set_counters(st, p.model.num_elements(), threads);
}
BENCHMARK(BM_H8Step)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// Model set-up per element (geometry, masses, critical-step bound: two 24×24
// eigen solves per element).
void BM_H8ModelSetup(benchmark::State& st) {
  const int threads = static_cast<int>(st.range(0));
  omp_set_num_threads(threads);
  const VolumeMesh mesh = make_box(Vec3(0, 0, 0), Vec3(0.2, 0.2, 0.2), {20, 20, 20});
  for (auto _ : st) {
    const FemModel model = make_fem_model(mesh, elastic_material(210e9, 0.3, 7850.0));
    const FemState s = make_state(model);
    benchmark::DoNotOptimize(s.element_frequency.data());
  }
  st.counters["elements_per_s"] = benchmark::Counter(
      double(mesh.num_elements()) * double(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_H8ModelSetup)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// The 1D bar oracle at 800 elements (reference error 0.56 %), see the test.
void BM_BarOracle800(benchmark::State& st) {
  omp_set_num_threads(1);
  const int elements = 800;
  const double length = 1.0, young = 200e9, density = 7800.0, amplitude = 1e-4;
  const double h = length / elements, c = std::sqrt(young / density);
  const double omega = 2.7 * std::numbers::pi * c / length;
  const auto images = [&](double x, double t) {
    const auto f = [&](double s) { return s > 0.0 ? amplitude * std::sin(omega * s) : 0.0; };
    double u = 0.0;
    for (int m = 0; t - ((2 * m + 1) * length - x) / c > 0.0; ++m)
      u += f(t - ((2 * m + 1) * length - x) / c) - f(t - ((2 * m + 1) * length + x) / c);
    return u;
  };
  double error = 0.0;
  for (auto _ : st) {
    const FemModel model =
        make_fem_model(make_box(Vec3::Zero(), Vec3(length, h, h), {elements, 1, 1}),
                       elastic_material(young, 0.0, density),
                       {BoundaryCondition::fixed("clamp", NodeSelector::named("xmin")),
                        BoundaryCondition::displacement(
                            "shaker", NodeSelector::named("xmax"), {true, false, false},
                            TimeFunction::sinusoid(amplitude, 2.0 * std::numbers::pi / omega))});
    FemState s = make_state(model);
    const double dt = 0.9 * h / c;
    const int steps = static_cast<int>(std::ceil(6.0 * length / c / dt - 1e-9));
    double err = 0.0, ref = 0.0;
    for (int n = 0; n < steps; ++n) {
      step(model, s, dt);
      const double ue = images(0.5 * length, s.time);
      err = std::max(err, std::abs(s.u(elements / 2, 0) - ue));
      ref = std::max(ref, std::abs(ue));
    }
    error = err / ref;
  }
  st.counters["error_percent"] = 100.0 * error;
  st.counters["reference_percent"] = 0.56;
}
BENCHMARK(BM_BarOracle800)->Iterations(1)->Unit(benchmark::kMillisecond);

} // namespace
} // namespace fdem

BENCHMARK_MAIN();
