// Timed runs of the cooker on four reference parts: a cube, a
// sphere, a torus and an L bracket, uniform ±25 % radii, at given sphere
// counts; prints one row per run with the quality targets and spheres/s.
//
//   bench_cooker [--shapes cube,sphere,torus,bracket] [--counts 1e4,1e5]
//                [--threads K] [--seed S] [--spread 0.25] [--phi 0.62]
//                [--profile] [--kappa K] [--samples S] [--repeat R]
//
// Columns: bulk and overall volume fraction (± the bulk's standard error),
// mean coordination Z, rattlers, bond gap factor ε, fabric deviator (all bonds,
// bulk bonds), largest overlap / r, centres outside, relaxation sweeps, wall
// seconds per phase, spheres per second of packing (quality report excluded)
// and the process CPU seconds of the whole cook. With --repeat R each row is the
// fastest of R runs (the packing is the same each time).
//
// Wall-clock numbers depend on the machine's load: run it on an idle machine.

#include "cooker/cook.hpp"
#include "cooker/primitive_shells.hpp"
#include "shared/util/error.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(item);
  return out;
}

// The reference parts of data/shells, in metres.
fdem::Shell shape(const std::string& name) {
  if (name == "cube") return fdem::make_box_shell(fdem::Vec3::Zero(), fdem::Vec3::Constant(0.02));
  if (name == "sphere") return fdem::make_icosphere_shell(fdem::Vec3::Zero(), 0.01, 4);
  if (name == "torus") return fdem::make_torus_shell(fdem::Vec3::Zero(), 0.012, 0.005, 96, 48);
  if (name == "bracket") return fdem::make_l_bracket_shell(0.02, 0.006, 0.01);
  if (name == "plate") // 2.2 mean radii thick at --counts 276
    return fdem::make_box_shell(fdem::Vec3::Zero(), fdem::Vec3(0.03, 0.03, 0.0022));
  if (name == "h8patch") // 3×3×1 hexahedra: 30 element faces
    return fdem::make_box_shell(fdem::Vec3::Zero(), fdem::Vec3(0.003, 0.003, 0.001), {3, 3, 1});
  throw fdem::InputError("unknown shape " + name);
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec +
         1e-6 * u.ru_stime.tv_usec;
}

double volume_of(const fdem::Shell& s) {
  double v = 0;
  for (fdem::Index t = 0; t < s.triangles.rows(); ++t) {
    const fdem::Vec3 a = s.vertices.row(s.triangles(t, 0)), b = s.vertices.row(s.triangles(t, 1)),
                     c = s.vertices.row(s.triangles(t, 2));
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

} // namespace

int main(int argc, char** argv) {
  std::string shapes = "cube,sphere,torus,bracket", counts = "1e4,1e5";
  int threads = 0;
  std::uint64_t seed = 1;
  double spread = 0.25, phi = 0.62;
  bool profile = false;
  double kappa = fdem::CookConfig{}.wall_layer_factor;
  long long samples = -1;
  int repeat = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) std::exit(2);
      return argv[++i];
    };
    if (a == "--shapes")
      shapes = next();
    else if (a == "--counts")
      counts = next();
    else if (a == "--threads")
      threads = std::stoi(next());
    else if (a == "--seed")
      seed = std::stoull(next());
    else if (a == "--spread")
      spread = std::stod(next());
    else if (a == "--phi")
      phi = std::stod(next());
    else if (a == "--profile")
      profile = true;
    else if (a == "--kappa")
      kappa = std::stod(next());
    else if (a == "--samples")
      samples = std::stoll(next());
    else if (a == "--repeat")
      repeat = std::stoi(next());
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::printf("%-8s %9s %8s %7s %7s %6s %6s %6s %8s %8s %7s %5s %6s %7s %7s %7s %7s %9s %7s\n",
              "shape", "N", "phi_b", "+-", "phi_all", "Z", "ratt", "eps", "fabric", "fab_blk",
              "ovmax", "out", "sweeps", "t_grid", "t_relax", "t_bond", "t_qual", "sph/s", "cpu_s");
  for (const auto& name : split(shapes))
    for (const auto& count : split(counts)) {
      const fdem::Shell s = shape(name);
      const double n = std::stod(count);
      fdem::CookConfig cfg;
      cfg.radii.kind = fdem::RadiusKind::uniform;
      cfg.radii.spread = spread;
      cfg.radii.mean = 1.0;
      // Mean radius for about n spheres at the target fraction.
      const double v1 = cfg.radii.mean_volume();
      cfg.radii.mean = std::cbrt(phi * volume_of(s) / (n * v1));
      cfg.volume_fraction = phi;
      cfg.seed = seed;
      cfg.threads = threads;
      cfg.wall_layer_factor = kappa;
      cfg.quality_samples = samples;
      fdem::CookResult r;
      double cpu = 1e300;
      for (int k = 0; k < repeat; ++k) {
        const double cpu0 = cpu_seconds();
        fdem::CookResult run = fdem::cook(s, cfg);
        cpu = std::min(cpu, cpu_seconds() - cpu0);
        if (k == 0 || run.seconds.total < r.seconds.total) r = std::move(run);
      }
      const auto& q = r.quality;
      const double t_cook = r.seconds.total - r.seconds.quality;
      std::printf(
          "%-8s %9lld %8.4f %7.4f %7.4f %6.3f %6lld %6.4f %8.4f %8.4f %7.4f %5lld %6lld %7.2f "
          "%7.2f %7.2f %7.2f %9.0f %7.2f\n",
          name.c_str(), static_cast<long long>(q.particles), q.volume_fraction_bulk,
          q.volume_fraction_bulk_error, q.volume_fraction_overall, q.coordination_mean,
          static_cast<long long>(q.rattlers), q.gap_factor, q.fabric_deviator,
          q.fabric_deviator_bulk, std::max(q.overlap_max, q.wall_overlap_max),
          static_cast<long long>(q.outside), static_cast<long long>(q.sweeps),
          r.seconds.grid + r.seconds.seeding, r.seconds.relaxation, r.seconds.bonding,
          r.seconds.quality, q.particles / t_cook, cpu);
      if (profile)
        std::printf("%s%d list rebuilds, %.2f s\n", q.to_text().c_str(), r.relaxation.rebuilds,
                    r.relaxation.seconds_lists);
      std::fflush(stdout);
    }
  return 0;
}
