// DEM throughput on a ~10⁵-sphere bonded block (jittered simple cubic, face bonds:
// coordination ~6), at 1 and 2 OpenMP threads (a beam update is compute
// bound at roughly 1–3×10⁷ per second per core).
//
//   BM_DemStep      a full central-difference step (integration, beams, gather, energies)
//   BM_DemForces    the force evaluation alone (beam kernel + per-particle gather)
//   BM_DemContact   the contact phase on the same block with every beam broken and the
//                   spheres slightly overlapping (cell-list candidates, pair law, gather)
//
// Counters: beam_updates_per_s (rate over real time, all threads), per_core = that / threads,
// frac_of_1e7 and frac_of_3e7 = per_core over the two ends of the §5 range; for the contact
// benchmark contact_checks_per_s (candidate pairs evaluated per second).
#include "solver/dem/dem_model.hpp"

#include <benchmark/benchmark.h>
#include <omp.h>

#include <chrono>
#include <map>
#include <memory>
#include <random>

namespace {

using namespace fdem;

struct Block {
  MatX3d position;
  Eigen::VectorXd radius;
  MatX2i pairs;
};

Block cubic_block(Index n, double a, double radius_factor) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  Block b;
  const Index np = n * n * n;
  b.position.resize(np, 3);
  b.radius = Eigen::VectorXd::Constant(np, radius_factor * a);
  auto id = [&](Index i, Index j, Index k) { return (k * n + j) * n + i; };
  std::vector<Index> pi, pj;
  for (Index k = 0; k < n; ++k)
    for (Index j = 0; j < n; ++j)
      for (Index i = 0; i < n; ++i) {
        b.position.row(id(i, j, k)) << a * (static_cast<double>(i) + u(rng)),
            a * (static_cast<double>(j) + u(rng)), a * (static_cast<double>(k) + u(rng));
        const Index p = id(i, j, k);
        if (i + 1 < n) pi.push_back(p), pj.push_back(id(i + 1, j, k));
        if (j + 1 < n) pi.push_back(p), pj.push_back(id(i, j + 1, k));
        if (k + 1 < n) pi.push_back(p), pj.push_back(id(i, j, k + 1));
      }
  b.pairs.resize(static_cast<Index>(pi.size()), 2);
  for (Index q = 0; q < b.pairs.rows(); ++q) b.pairs.row(q) << pi[q], pj[q];
  return b;
}

constexpr Index kSide = 47; // 47³ = 103,823 spheres, 304,842 beams

DemParameters parameters(bool contact) {
  DemParameters p;
  p.density = 7800.0;
  p.beam = BeamMaterial{2.0e11, 0.3, 0.5};
  p.contact = contact;
  return p;
}

// One model per benchmark kind, shared by the thread counts (built outside the timing).
DemModel& bonded_model() {
  static std::unique_ptr<DemModel> model;
  if (!model) {
    const Block b = cubic_block(kSide, 2e-3, 0.4);
    model = std::make_unique<DemModel>(b.position, b.radius, b.pairs, parameters(false));
    std::mt19937 rng(1);
    std::normal_distribution<double> g;
    model->set_velocity_field(select_all(model->num_particles()), [&](const Vec3&) {
      return Vec3(0.1 * g(rng), 0.1 * g(rng), 0.1 * g(rng));
    });
  }
  return *model;
}

double bonded_dt() {
  static const double dt = 0.5 * bonded_model().critical_time_step();
  return dt;
}

DemModel& granular_model() {
  static std::unique_ptr<DemModel> model;
  if (!model) {
    // Radii 0.52 a: neighbours overlap by ~4 % of a, so the pair law really runs.
    const Block b = cubic_block(kSide, 2e-3, 0.52);
    DemParameters p = parameters(true);
    p.contact_law.restitution = 0.5;
    p.contact_law.friction = 0.3;
    model = std::make_unique<DemModel>(b.position, b.radius, b.pairs, p);
    for (Index q = 0; q < model->num_beams(); ++q) model->break_beam(q);
  }
  return *model;
}

void report(benchmark::State& state, double updates, double seconds, const char* name) {
  const double threads = static_cast<double>(state.range(0));
  state.counters[name] = benchmark::Counter(updates, benchmark::Counter::kIsRate);
  const double per_core = updates / seconds / threads;
  state.counters["per_core"] = per_core;
  state.counters["frac_of_1e7"] = per_core / 1e7;
  state.counters["frac_of_3e7"] = per_core / 3e7;
  state.counters["threads"] = threads;
}

void BM_DemStep(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  DemModel& model = bonded_model();
  const double dt = bonded_dt();
  model.step(dt); // warm up (first step initialises)
  double updates = 0.0;
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    model.step(dt);
    updates += static_cast<double>(model.num_beams());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report(state, updates, seconds, "beam_updates_per_s");
  state.counters["beams"] = static_cast<double>(model.num_beams());
}

void BM_DemForces(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  DemModel& model = bonded_model();
  model.step(bonded_dt());
  double updates = 0.0;
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    model.compute_forces();
    updates += static_cast<double>(model.num_beams());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report(state, updates, seconds, "beam_updates_per_s");
}

void BM_DemContact(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  DemModel& model = granular_model();
  model.compute_forces(); // builds the candidate list
  double checks = 0.0;
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    model.compute_forces();
    checks += static_cast<double>(model.num_contact_candidates());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report(state, checks, seconds, "contact_checks_per_s");
  state.counters["touching"] = static_cast<double>(model.num_contacts());
}

} // namespace

BENCHMARK(BM_DemStep)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DemForces)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DemContact)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
