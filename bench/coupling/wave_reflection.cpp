// bench_wave_reflection: spurious reflection of a longitudinal wave at the FE–DE coupling
// interface (docs/coupling.md, "Spurious reflection at the interface").
//
// A bar along z of square section: H8 elements of edge h₁ (default the mean particle
// diameter d = 2 r̄) from z = 0 to the interface z_I, then a packed DE region with the
// calibrated beams of data/calibrations.h5 (E = 200 GPa, ν = 0.3), glued by LagrangeCoupling
// (sec. 4). A Hann-windowed tone burst of n cycles is prescribed as the axial velocity of the
// nodes at z = 0.
//
// MEASUREMENT. The reflected wave is isolated by linearity: the same mesh computed entirely
// as FE (same Δt, same load) is the reference; its signal at the probe is the incident wave
// alone, and (coupled − reference) at the probe is exactly what the interface sends back,
// whether or not incident and reflected pulses overlap in time. Signals are the
// mass-weighted mean axial velocity of a node plane (FE) or of a slice of DEs. Amplitudes are
// Fourier components at the burst's centre frequency ω over a window that closes before
// anything reflected by the bar's ends reaches the station; at the probe it holds the
// reflected burst and the echoes from up to kEchoDepth d behind the interface. The reflection is
// referred to the interface plane with the reference run's own propagation, R = D̂(z_p) V̂(z_p) /
// V̂(z_I)², so R is complex, and real for a pure impedance jump. All coefficients are for the axial
// velocity (the stress coefficient is −R): R > 0 when the far side is softer.
//
// ORACLES. Two lumped chains (mass ρAhᵢ, stiffness MA/hᵢ) joined at a node of mass
// ρA(h₁ + h₂)/2 reflect exactly R = (√(1−Ω₁²) − √(1−Ω₂²)) / (√(1−Ω₁²) + √(1−Ω₂²)),
// Ωᵢ = ω hᵢ/(2c) (from the junction node's equation of motion). Under roller sides a row of
// H8 elements carrying a plane wave is that chain, so an all-FE bar whose elements grow from
// h₁ to 1.5 h₁ at z_I checks the estimator against it ("check" column). For the FE–DE bar
// the oracle uses h₂ = (V/N)^⅓ of the packing; R_imp = (c_FE − c_DE)/(c_FE + c_DE) is the
// impedance estimate from the group speeds measured between two stations in the DE region
// and at the same places in the all-FE run (equal densities: the DE density is automatic).
//
// ENSEMBLE. A DE region is one random packing; its reflection depends on the realisation, so
// every seed of --seeds is packed, and the table gives the mean and spread of |R| over them and
// the magnitude of the mean complex R (the coherent part, what an ensemble of packings
// reflects on average).
//
// Sides: "roller" (default) holds the lateral velocity on the side faces (FE symmetry
// conditions; DEs within 1.1 r of a side face), so the wave is a plane P wave, c = √(M/ρ),
// without geometric dispersion at any wavelength; "free" is a free bar, c = √(E/ρ), which
// is dispersive unless the section is well below the wavelength.
//
//   bench_wave_reflection [--quick] [--out FILE.md] [--ratios 20,10,6] [--cycles 5]
//                         [--section 6] [--fe-size 1] [--sides roller|free]
//                         [--radius 5e-4] [--seeds 1,2,3,4] [--safety 0.5] [--threads 1]
//                         [--cache data/calibrations.h5] [--dump PREFIX]
//
// Wall-clock numbers depend on the machine's load.

#include "shared/io/calibration_cache.hpp"
#include "shared/mesh/generators.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/scoped_timer.hpp"
#include "solver/coupling/coupled_step.hpp"
#include "solver/fem/central_difference.hpp"
#include "solver/fem/deactivation.hpp"
#include "solver/remesh/field_transfer.hpp"
#include "solver/remesh/packing_template.hpp"
#include "solver/remesh/region_packing.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

using namespace fdem;

namespace {

constexpr double kE = 200e9, kNu = 0.3, kRho = 8000.0;
constexpr double kAmplitude = 0.01; // m/s: strains ~1e-6, deep in the linear range
// Elements past z_I in the all-FE check run are this many times longer.
constexpr double kCheckGrowth = 1.5;
// Below this coherent amplitude ratio at the far DE station the signal there is mostly
// incoherent motion and an arrival time means nothing.
constexpr double kCoherentEnough = 0.25;
// Echoes from DEs up to this many particle diameters behind the interface count as its
// reflection.
constexpr double kEchoDepth = 10.0;

struct Options {
  bool quick = false;
  std::string out;
  std::vector<double> ratios{20.0, 10.0, 6.0}; // wavelength / mean particle diameter
  int cycles = 5;
  Index section = 6; // section edge in particle diameters d = 2 r̄
  Index fe_size = 1; // FE element edge in particle diameters
  bool roller = true;
  bool from_template =
      true; // the DE part cut from one packing of the whole bar (the solver's default)
  // The lever-arm runs' rows at the DE centres, FE field extrapolated (de.coupling_point).
  double row_fraction = 0.5; // 0 face, 1 centre, 0.5 midpoint (the solver's default)
  double radius = 5e-4;
  std::vector<std::uint64_t> seeds{1, 2, 3, 4};
  double safety = 0.5;
  std::string cache = FDEM_DATA_DIR "/calibrations.h5";
  std::string dump; // prefix of CSV files with the station signals
  // One thread by default: these models are small (10³–10⁴ elements and DEs), and on a
  // loaded machine a second OpenMP thread that waits at every barrier made runs up to 10×
  // slower. Results do not depend on it.
  int threads = 1;
};

void usage(std::FILE* f) {
  std::fprintf(f,
               "bench_wave_reflection: reflection of a tone burst at the FE-DE interface\n"
               "  --quick            4 d section, 3 cycles, seeds 1,2 (< 30 s)\n"
               "  --out FILE         also write the set-up and tables as Markdown\n"
               "  --ratios A,B,...   wavelength / mean particle diameter (default 20,10,6)\n"
               "  --cycles N         cycles of the Hann-windowed burst (default 5)\n"
               "  --section N        section edge in particle diameters 2r (default 6)\n"
               "  --fe-size K        FE element edge in particle diameters (default 1)\n"
               "  --sides roller|free  side faces held laterally (plane P wave) or free (bar)\n"
               "  --packing template|per_region  DE part cut from one packing of the bar\n"
               "                     (default, as the solver's remesh.packing) or packed alone\n"
               "  --coupling-point midpoint|face|centre  rows of the lever-arm runs half way\n"
               "                     from the face point to the DE centre (default), at the\n"
               "                     face point or at the centre (the solver's de.coupling_point)\n"
               "  --radius R         mean DE radius in m (default 5e-4)\n"
               "  --seeds A,B,...    packing seeds of the ensemble (default 1,2,3,4)\n"
               "  --safety F         time step / min(dt_FE, dt_DE) (default 0.5)\n"
               "  --threads N        OpenMP threads (default 1)\n"
               "  --cache FILE       calibration cache (default data/calibrations.h5)\n"
               "  --dump PREFIX      write the station signals to PREFIX<ratio>.csv\n");
}

std::vector<double> number_list(const std::string& key, const std::string& value, double lo,
                                double hi) {
  std::vector<double> out;
  std::stringstream ss(value);
  for (std::string item; std::getline(ss, item, ',');) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !(x >= lo && x <= hi))
      throw_input("option ", key, " item '", item, "': allowed numbers in [", lo, ", ", hi, "]");
    out.push_back(x);
  }
  if (out.empty()) throw_input("option ", key, " is empty: give at least one value");
  return out;
}

Options parse(int argc, char** argv) {
  Options o;
  bool cycles_set = false, section_set = false, seeds_set = false;
  for (int a = 1; a < argc; ++a) {
    const std::string key = argv[a];
    if (key == "--help" || key == "-h") {
      usage(stdout);
      std::exit(0);
    }
    if (key == "--quick") {
      o.quick = true;
      continue;
    }
    static const char* const with_value[] = {
        "--out",   "--ratios", "--cycles",  "--section",       "--fe-size",
        "--sides", "--radius", "--seeds",   "--safety",        "--threads",
        "--cache", "--dump",   "--packing", "--coupling-point"};
    if (std::find(std::begin(with_value), std::end(with_value), key) == std::end(with_value))
      throw_input("unknown option ", key, " (see --help)");
    if (a + 1 >= argc) throw_input("option ", key, " needs a value (see --help)");
    const std::string value = argv[++a];
    auto number = [&](double lo, double hi) { return number_list(key, value, lo, hi).at(0); };
    if (key == "--out") {
      o.out = value;
    } else if (key == "--ratios") {
      o.ratios = number_list(key, value, 3.0, 100.0);
    } else if (key == "--cycles") {
      o.cycles = static_cast<int>(number(1, 20));
      cycles_set = true;
    } else if (key == "--section") {
      o.section = static_cast<Index>(number(2, 30));
      section_set = true;
    } else if (key == "--fe-size") {
      o.fe_size = static_cast<Index>(number(1, 10));
    } else if (key == "--sides") {
      if (value != "roller" && value != "free")
        throw_input("option --sides = '", value, "': allowed roller, free");
      o.roller = value == "roller";
    } else if (key == "--packing") {
      if (value != "template" && value != "per_region")
        throw_input("option --packing = '", value, "': allowed template, per_region");
      o.from_template = value == "template";
    } else if (key == "--coupling-point") {
      o.row_fraction = coupling_point_fraction(coupling_point_rule(value));
    } else if (key == "--radius") {
      o.radius = number(1e-6, 1.0);
    } else if (key == "--seeds") {
      o.seeds.clear();
      for (double s : number_list(key, value, 0, 1e9))
        o.seeds.push_back(static_cast<std::uint64_t>(s));
      seeds_set = true;
    } else if (key == "--safety") {
      o.safety = number(0.05, 1.0);
    } else if (key == "--threads") {
      o.threads = static_cast<int>(number(1, 256));
    } else if (key == "--cache") {
      o.cache = value;
    } else if (key == "--dump") {
      o.dump = value;
    } else {
      throw_input("unknown option ", key, " (see --help)");
    }
  }
  if (o.quick) {
    if (!cycles_set) o.cycles = 3;
    if (!section_set) o.section = 4;
    if (!seeds_set) o.seeds = {1, 2};
  }
  if (o.section % o.fe_size != 0)
    throw_input("--section ", o.section, " with --fe-size ", o.fe_size,
                ": allowed a section that is a whole number of elements");
  return o;
}

CalibrationEntry calibration_200gpa(const std::string& file) {
  const auto cache = CalibrationCache::open(file);
  for (const std::string& key : cache.keys()) {
    const auto e = cache.find(key);
    if (e && e->E_target == kE && e->nu_target == kNu) return *e;
  }
  throw_input("calibration cache ", file, ": no entry for E = 200 GPa, nu = 0.3; allowed: a ",
              "cache written by `calibrate --E 200e9 --nu 0.3`");
}

// Lengths along the bar, in particle diameters d, each a whole number of elements. B is the
// burst length at the longest wavelength. Probe at z_p = P from the driven end, interface at
// z_I = P + D; DE stations s₁, s₂ past the interface; DE length L₂. 2P > B keeps the source's
// re-reflection of the reflected pulse out of the probe's window, 2 (L₂ − s₂) > B keeps the
// far end's reflection out of the stations' windows.
struct Layout {
  Index burst = 0, probe = 0, gap = 0, s1 = 0, s2 = 0, de = 0;
  Index interface() const { return probe + gap; }
  Index total() const { return interface() + de; }
};

Layout make_layout(const Options& o) {
  const double b = o.cycles * *std::max_element(o.ratios.begin(), o.ratios.end());
  const Index k = o.fe_size;
  auto whole = [k](double x) { return k * static_cast<Index>(std::ceil(x / k)); };
  Layout l;
  l.burst = whole(b);
  l.probe = whole(0.9 * b);
  // The probe sits a few section widths from the interface, past its near field.
  l.gap = whole(std::max(3.0 * o.section, 0.2 * b));
  l.s1 = whole(std::max(2.0 * o.section, 0.1 * b));
  l.s2 = l.s1 + whole(0.5 * b);
  l.de = l.s2 + whole(0.8 * b);
  return l;
}

// Hann-windowed sine, n cycles of period T, as the table a velocity condition follows.
TimeFunction hann_burst(double period, int cycles) {
  const int per_cycle = 100;
  std::vector<double> t, v;
  const double omega = 2.0 * std::numbers::pi / period;
  for (int k = 0; k <= per_cycle * cycles; ++k) {
    const double tk = k * period / per_cycle;
    t.push_back(tk);
    v.push_back(kAmplitude * std::sin(omega * tk) * 0.5 * (1.0 - std::cos(omega * tk / cycles)));
  }
  v.back() = 0.0;
  return TimeFunction::table(std::move(t), std::move(v));
}

std::vector<BoundaryCondition> fe_conditions(bool roller, const TimeFunction& burst) {
  std::vector<BoundaryCondition> bcs;
  bcs.push_back(BoundaryCondition::velocity("burst", NodeSelector::named("zmin"),
                                            {false, false, true}, burst));
  if (roller) {
    bcs.push_back(BoundaryCondition::symmetry("xmin", NodeSelector::named("xmin"), 0));
    bcs.push_back(BoundaryCondition::symmetry("xmax", NodeSelector::named("xmax"), 0));
    bcs.push_back(BoundaryCondition::symmetry("ymin", NodeSelector::named("ymin"), 1));
    bcs.push_back(BoundaryCondition::symmetry("ymax", NodeSelector::named("ymax"), 1));
  }
  return bcs;
}

// A station: node ids or DE ids with weights (lumped masses of the uncut mesh, or r³).
struct Station {
  std::vector<Index> ids;
  std::vector<double> weight;
  double mean_vz(const MatX3d& v) const {
    double s = 0.0, w = 0.0;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      s += weight[k] * v(ids[k], 2);
      w += weight[k];
    }
    return s / w;
  }
};

Station node_plane(const FemModel& fe, const FemState& fs, double z0, double tolerance) {
  Station s;
  for (Index i = 0; i < fe.num_nodes(); ++i)
    if (std::abs(fe.mesh.nodes(i, 2) - z0) < tolerance) {
      s.ids.push_back(i);
      s.weight.push_back(fs.mass[i]);
    }
  if (s.ids.empty()) throw_runtime("no FE node on the plane z = ", z0);
  return s;
}

// DEs whose reference centre is within d of z0 (a slice two diameters thick).
Station de_slice(const Packing& p, double z0, double d) {
  Station s;
  for (Index i = 0; i < p.num_particles(); ++i)
    if (std::abs(p.position(i, 2) - z0) <= d) {
      s.ids.push_back(i);
      s.weight.push_back(std::pow(p.radius[i], 3));
    }
  if (s.ids.size() < 5) throw_runtime("DE station at z = ", z0, " holds fewer than 5 DEs");
  return s;
}

// Σ v(t_k) e^{−iω t_k} over t_k ≤ t_end (Δt constant, so the factor Δt cancels in ratios).
std::complex<double> fourier(const std::vector<double>& t, const std::vector<double>& v,
                             double omega, double t_end) {
  std::complex<double> s = 0.0;
  for (std::size_t k = 0; k < t.size() && t[k] <= t_end; ++k)
    s += v[k] * std::polar(1.0, -omega * t[k]);
  return s;
}

// Arrival time: the centroid of v² over t ≤ t_end (the envelope's centre, i.e. a group
// delay; insensitive to the carrier's phase).
double energy_centroid(const std::vector<double>& t, const std::vector<double>& v, double t_end) {
  double num = 0.0, den = 0.0;
  for (std::size_t k = 0; k < t.size() && t[k] <= t_end; ++k) {
    num += t[k] * v[k] * v[k];
    den += v[k] * v[k];
  }
  return num / den;
}

// One packing of the DE part and what depends on it.
struct Realisation {
  std::uint64_t seed = 0;
  PackedRegion region;
  CouplingInterface iface;
  DemParameters params;
  std::vector<Index> roller_x, roller_y, roller_xy; // DEs whose lateral velocity is held
  double dt_de = 0.0;
  double cook_seconds = 0.0;
  double mean_diameter = 0.0; // 2 × mean packed radius
  double spacing = 0.0;       // (V/N)^⅓
  double bond_length = 0.0;   // mean centre distance of bonded pairs
  Index layer_particles = 0;  // DEs whose centre is within 1.5 r of the interface plane
  double layer_coordination = 0.0, core_coordination = 0.0;
};

struct SetUp {
  Options opt;
  Layout layout;
  double d = 0.0;    // nominal particle diameter 2 r̄, the unit of Layout
  double h = 0.0;    // FE element edge
  double side = 0.0; // section edge
  double c = 0.0;    // wave speed of the continuum: √(M/ρ) (roller) or √(E/ρ) (free)
  double dt = 0.0, dt_fe = 0.0;
  VolumeMesh mesh;   // uniform h over the whole bar
  VolumeMesh graded; // h up to z_I, kCheckGrowth h past it (the estimator's check)
  FaceAdjacency adjacency;
  CalibrationEntry cal;
  std::vector<Realisation> packs;
};

struct Series {
  std::vector<double> t;
  std::vector<std::vector<double>> v; // per station: probe, interface plane, s₁, s₂
};
enum { kProbe = 0, kInterface = 1, kS1 = 2, kS2 = 3 };

struct RunResult {
  Series series;
  double seconds = 0.0;
  Index steps = 0;
  double max_mismatch = 0.0;
};

// All-FE run; stations on node planes at the given heights.
RunResult run_fe(const SetUp& su, const VolumeMesh& mesh, const TimeFunction& burst, double t_run,
                 const std::vector<double>& z) {
  const ScopedTimer timer;
  const FemModel fe =
      make_fem_model(mesh, ElasticMaterial{kE, kNu, kRho}, fe_conditions(su.opt.roller, burst));
  FemState fs = make_state(fe);
  std::vector<Station> st;
  for (double zk : z) st.push_back(node_plane(fe, fs, zk, 1e-3 * su.h));
  RunResult r;
  r.series.v.resize(st.size());
  while (fs.time < t_run) {
    step(fe, fs, su.dt);
    r.series.t.push_back(fs.time);
    for (std::size_t k = 0; k < st.size(); ++k) r.series.v[k].push_back(st[k].mean_vz(fs.v));
    ++r.steps;
  }
  r.seconds = timer.seconds();
  return r;
}

RunResult run_coupled(const SetUp& su, const Realisation& pack, const TimeFunction& burst,
                      double t_run, bool lever_arm) {
  const ScopedTimer timer;
  const FemModel fe =
      make_fem_model(su.mesh, ElasticMaterial{kE, kNu, kRho}, fe_conditions(su.opt.roller, burst));
  FemState fs = make_state(fe);
  const Layout& l = su.layout;
  // Weights from the uncut state, as in the all-FE run: the probe is far from the cut.
  const Station probe = node_plane(fe, fs, l.probe * su.d, 1e-3 * su.h);
  deactivate_elements(fe, fs, pack.region.elements);
  const Station s1 = de_slice(pack.region.packing, (l.interface() + l.s1) * su.d, su.d);
  const Station s2 = de_slice(pack.region.packing, (l.interface() + l.s2) * su.d, su.d);
  DemModel de(pack.region.packing, pack.params);
  auto hold = [&](const char* name, const std::vector<Index>& set, bool x, bool y) {
    if (set.empty()) return;
    KinematicBC bc(name, set);
    if (x) bc.velocity(0, TimeFunction::constant(0.0));
    if (y) bc.velocity(1, TimeFunction::constant(0.0));
    de.add_boundary_condition(std::move(bc));
  };
  hold("side x", pack.roller_x, true, false);
  hold("side y", pack.roller_y, false, true);
  hold("side edge", pack.roller_xy, true, true);
  {
    // Workaround for DemModel's divergence check (solver/dem/dem_model.cpp, "mechanical >
    // 10 × supplied"), which trips on round-off while nothing has been supplied yet: the FE
    // front's numerical precursor (~1e-160 m/s) reaches the DEs long before the burst, their
    // kinetic energy (~1e-323 J, subnormal) is > 0 while the coupling work has underflowed to
    // 0. A 1e-20 N load on the farthest DE puts ~1e-56 J into "supplied" from the first step
    // and moves that DE by ~1e-23 m over a run.
    const Packing& p = pack.region.packing;
    Index far = 0;
    for (Index i = 1; i < p.num_particles(); ++i)
      if (p.position(i, 2) > p.position(far, 2)) far = i;
    LoadBC guard;
    guard.name = "divergence-check guard";
    guard.particles = {far};
    guard.force = Vec3(0.0, 0.0, 1e-20);
    de.add_load(std::move(guard));
  }
  CouplingInterface iface = pack.iface;
  if (lever_arm && su.opt.row_fraction > 0.0)
    extrapolate_to_centres(su.mesh, iface, pack.region.packing.position, su.opt.row_fraction);
  LagrangeCoupling coupling(std::move(iface), fe, fs, de, lever_arm);
  CouplingWork work;
  start_coupled(fe, fs, de, coupling, su.dt, work);
  RunResult r;
  r.series.v.resize(4);
  while (fs.time < t_run) {
    coupled_step(fe, fs, de, coupling, su.dt, su.dt, work);
    r.max_mismatch =
        std::max(r.max_mismatch, coupling.max_velocity_mismatch(fs, de, /*half_step=*/false));
    r.series.t.push_back(fs.time);
    r.series.v[kProbe].push_back(probe.mean_vz(fs.v));
    r.series.v[kInterface].push_back(0.0); // the plane is the coupling face: not a station
    r.series.v[kS1].push_back(s1.mean_vz(de.particles().velocity));
    r.series.v[kS2].push_back(s2.mean_vz(de.particles().velocity));
    ++r.steps;
  }
  r.seconds = timer.seconds();
  return r;
}

Realisation pack_one(const SetUp& su, std::span<const Index> de_elements, std::uint64_t seed) {
  const Options& o = su.opt;
  Realisation pk;
  pk.seed = seed;
  CookConfig cook;
  cook.radii.kind = radius_kind_from_string(su.cal.recipe.radius_distribution);
  cook.radii.mean = o.radius;
  cook.radii.spread = su.cal.recipe.radius_spread;
  cook.coordination = su.cal.recipe.coordination_target;
  cook.seed = seed;
  cook.threads = o.threads;
  const ScopedTimer timer;
  if (o.from_template) {
    const PackingTemplate t = make_packing_template(su.mesh, su.adjacency, cook);
    std::vector<Index> ids;
    pk.region =
        cut_from_template(t, su.mesh, su.adjacency, de_elements, kRho, "DE part of the bar", ids);
  } else {
    pk.region = pack_region(su.mesh, su.adjacency, de_elements, cook, kRho, "DE part of the bar");
  }
  pk.cook_seconds = timer.seconds();
  const Packing& p = pk.region.packing;
  pk.mean_diameter = 2.0 * p.radius.mean();
  pk.spacing = std::cbrt(pk.region.volume / p.num_particles());
  double lsum = 0.0;
  for (Index b = 0; b < p.num_bonds(); ++b)
    lsum += (p.position.row(p.pairs(b, 1)) - p.position.row(p.pairs(b, 0))).norm();
  pk.bond_length = lsum / p.num_bonds();

  pk.params.density = pk.region.density;
  pk.params.beam = BeamMaterial{su.cal.E_mu, su.cal.nu_mu, su.cal.r_mu};
  // Nothing breaks, so no crack faces can touch; contact would only slow the step down.
  pk.params.contact = false;
  if (o.roller)
    for (Index i = 0; i < p.num_particles(); ++i) {
      const double reach = 1.1 * p.radius[i];
      const bool x = std::min(p.position(i, 0), su.side - p.position(i, 0)) <= reach;
      const bool y = std::min(p.position(i, 1), su.side - p.position(i, 1)) <= reach;
      if (x && y)
        pk.roller_xy.push_back(i);
      else if (x)
        pk.roller_x.push_back(i);
      else if (y)
        pk.roller_y.push_back(i);
    }
  pk.dt_de = DemModel(p, pk.params).critical_time_step();

  const FemModel fe = make_fem_model(su.mesh, ElasticMaterial{kE, kNu, kRho});
  FemState fs = make_state(fe);
  deactivate_elements(fe, fs, pk.region.elements);
  pk.iface = find_coupling_interface(fe.mesh, su.adjacency, pk.region.elements, fs.element_active,
                                     p.position, p.radius, p.on_boundary);

  // How the packing meets the interface: its first layer and the coordination there, against
  // the core of the bar (walls are less coordinated, docs/calibration.md).
  std::vector<int> bonds(static_cast<std::size_t>(p.num_particles()), 0);
  for (Index b = 0; b < p.num_bonds(); ++b) {
    ++bonds[static_cast<std::size_t>(p.pairs(b, 0))];
    ++bonds[static_cast<std::size_t>(p.pairs(b, 1))];
  }
  const double zi = su.layout.interface() * su.d;
  double z_layer = 0, z_core = 0, n_core = 0;
  for (Index i = 0; i < p.num_particles(); ++i) {
    const double z = p.position(i, 2) - zi;
    const double wall = std::min({p.position(i, 0), su.side - p.position(i, 0), p.position(i, 1),
                                  su.side - p.position(i, 1)});
    if (z <= 1.5 * p.radius[i]) {
      ++pk.layer_particles;
      z_layer += bonds[static_cast<std::size_t>(i)];
    } else if (z > 4 * su.d && wall > 1.5 * su.d) {
      ++n_core;
      z_core += bonds[static_cast<std::size_t>(i)];
    }
  }
  pk.layer_coordination = z_layer / std::max<Index>(1, pk.layer_particles);
  pk.core_coordination = z_core / std::max(1.0, n_core);
  return pk;
}

SetUp build(const Options& o) {
  SetUp su;
  su.opt = o;
  su.layout = make_layout(o);
  su.d = 2.0 * o.radius;
  su.h = o.fe_size * su.d;
  su.side = o.section * su.d;
  const double modulus = o.roller ? kE * (1 - kNu) / ((1 + kNu) * (1 - 2 * kNu)) : kE;
  su.c = std::sqrt(modulus / kRho);
  const Layout& l = su.layout;
  const Index across = o.section / o.fe_size;
  su.mesh = make_box(Vec3(0, 0, 0), Vec3(su.side, su.side, l.total() * su.d),
                     {across, across, l.total() / o.fe_size});
  su.adjacency = build_face_adjacency(su.mesh);
  {
    std::vector<double> xs, zs;
    for (Index i = 0; i <= across; ++i) xs.push_back(i * su.h);
    const double zi = l.interface() * su.d, z_end = l.total() * su.d;
    for (Index k = 0; k * su.h < zi - 1e-9 * su.h; ++k) zs.push_back(k * su.h);
    for (double z = zi; z < z_end + 1e-9 * su.h; z += kCheckGrowth * su.h) zs.push_back(z);
    su.graded = make_grid(xs, xs, zs);
  }
  std::vector<Index> de_elements;
  for (Index e = 0; e < su.mesh.num_elements(); ++e)
    if (element_centroid(su.mesh, e).z() > l.interface() * su.d) de_elements.push_back(e);

  su.cal = calibration_200gpa(o.cache);
  for (std::uint64_t seed : o.seeds) {
    su.packs.push_back(pack_one(su, de_elements, seed));
    std::printf("  seed %llu: %ld DEs packed in %.1f s, %zu coupled\n",
                static_cast<unsigned long long>(seed),
                long(su.packs.back().region.packing.num_particles()), su.packs.back().cook_seconds,
                su.packs.back().iface.points.size());
    std::fflush(stdout);
  }
  const FemModel fe = make_fem_model(su.mesh, ElasticMaterial{kE, kNu, kRho});
  su.dt_fe = critical_time_step(fe, make_state(fe));
  // One Δt for every run, so the FE part of each coupled run is bitwise the all-FE run until
  // the reflection arrives.
  double dt_de = su.dt_fe;
  for (const Realisation& pk : su.packs) dt_de = std::min(dt_de, pk.dt_de);
  su.dt = o.safety * std::min(su.dt_fe, dt_de);
  return su;
}

// R(ω) of two lumped chains (mass ρ A h, stiffness M A / h) joined at a node: their
// impedances at ω are ρ c A √(1 − Ω²), Ω = ω h / (2c). NaN past a chain's cut-off Ω = 1.
double chain_oracle(double omega, double h1, double h2, double c) {
  const double o1 = omega * h1 / (2 * c), o2 = omega * h2 / (2 * c);
  if (o1 >= 1.0 || o2 >= 1.0) return std::numeric_limits<double>::quiet_NaN();
  const double z1 = std::sqrt(1.0 - o1 * o1), z2 = std::sqrt(1.0 - o2 * o2);
  return (z1 - z2) / (z1 + z2);
}

std::string fmt_oracle(double r) {
  if (std::isnan(r)) return "— (Ω ≥ 1)";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.4f", r);
  return buf;
}

struct SeedResult {
  std::complex<double> r_lever, r_plain;
  double t1 = 0.0, t2 = 0.0; // lever arm: coherent amplitude at s₁, s₂ over the all-FE run's
  double c_de = 0.0;         // group speed between s₁ and s₂ (lever arm)
};

struct Row {
  double ratio = 0.0, frequency = 0.0;
  std::vector<SeedResult> seeds;
  std::complex<double> r_check;
  double oracle_check = 0.0, oracle = 0.0;
  double c_fe = 0.0;
  double sec_lever = 0.0, sec_plain = 0.0, sec_ref = 0.0; // per run, mean over seeds
  Index steps = 0;
  double mismatch = 0.0;
};

Row measure(const SetUp& su, double ratio) {
  const Options& o = su.opt;
  const Layout& l = su.layout;
  const double d = su.d;
  const double lambda = ratio * d;
  const double period = lambda / su.c;
  const double omega = 2.0 * std::numbers::pi / period;
  const TimeFunction burst = hann_burst(period, o.cycles);

  // Windows: the wanted pulse has passed (at a conservatively slow group speed: lumped-mass
  // dispersion cos(π h / λ), a few % softer DE, more for a free bar) and the first unwanted
  // echo (at c) has not arrived; close half-way between. The probe's window takes what comes
  // back from the interface and from the first kEchoDepth of the DE region behind it (a fixed
  // depth, so that the result does not depend on the bar's length), and never the source's
  // re-reflection.
  const double c_slow = su.c * std::cos(std::numbers::pi * su.h / lambda) * (o.roller ? 0.93 : 0.8);
  const double b = o.cycles * lambda;
  const double zp = l.probe * d, zi = l.interface() * d, lde = l.de * d;
  const double probe_end = std::min((2 * zi - zp + b + 2 * kEchoDepth * d) / c_slow,
                                    0.5 * ((2 * zi - zp + b) / c_slow + (2 * zi + zp) / su.c));
  auto station_end = [&](Index s) {
    return 0.5 * ((zi + s * d + b) / c_slow + (zi + 2 * lde - s * d) / su.c);
  };
  const double t_run = std::max({probe_end, station_end(l.s1), station_end(l.s2)});

  Row row;
  row.ratio = ratio;
  row.frequency = 1.0 / period;
  const RunResult ref = run_fe(su, su.mesh, burst, t_run, {zp, zi, zi + l.s1 * d, zi + l.s2 * d});
  const RunResult check = run_fe(su, su.graded, burst, probe_end, {zp});
  row.sec_ref = ref.seconds;
  row.steps = ref.steps;
  const auto& t = ref.series.t;
  const std::vector<double>& incident = ref.series.v[kProbe];
  const std::complex<double> inc = fourier(t, incident, omega, probe_end);
  const std::complex<double> at_iface = fourier(t, ref.series.v[kInterface], omega, probe_end);
  auto reflection = [&](const std::vector<double>& probe) {
    std::vector<double> diff(probe.size());
    for (std::size_t k = 0; k < probe.size(); ++k) diff[k] = probe[k] - incident[k];
    return fourier(t, diff, omega, probe_end) * inc / (at_iface * at_iface);
  };
  row.r_check = reflection(check.series.v[0]);
  row.oracle_check = chain_oracle(omega, su.h, kCheckGrowth * su.h, su.c);

  const double ds = (l.s2 - l.s1) * d;
  auto speed = [&](const std::vector<std::vector<double>>& v) {
    return ds / (energy_centroid(t, v[kS2], station_end(l.s2)) -
                 energy_centroid(t, v[kS1], station_end(l.s1)));
  };
  row.c_fe = speed(ref.series.v);
  double spacing = 0.0;
  std::vector<RunResult> dumped;
  for (const Realisation& pk : su.packs) {
    const RunResult lev = run_coupled(su, pk, burst, t_run, true);
    const RunResult pla = run_coupled(su, pk, burst, t_run, false);
    SeedResult sr;
    sr.r_lever = reflection(lev.series.v[kProbe]);
    sr.r_plain = reflection(pla.series.v[kProbe]);
    auto transmission = [&](int s, double t_end) {
      return std::abs(fourier(t, lev.series.v[s], omega, t_end) /
                      fourier(t, ref.series.v[s], omega, t_end));
    };
    sr.t1 = transmission(kS1, station_end(l.s1));
    sr.t2 = transmission(kS2, station_end(l.s2));
    sr.c_de = speed(lev.series.v);
    row.seeds.push_back(sr);
    row.sec_lever += lev.seconds / su.packs.size();
    row.sec_plain += pla.seconds / su.packs.size();
    row.mismatch = std::max({row.mismatch, lev.max_mismatch, pla.max_mismatch});
    spacing += pk.spacing / su.packs.size();
    if (!o.dump.empty()) {
      dumped.push_back(lev);
      dumped.push_back(pla);
    }
  }
  row.oracle = chain_oracle(omega, su.h, spacing, su.c);
  if (!o.dump.empty()) {
    std::ofstream f(o.dump + std::to_string(static_cast<int>(ratio)) + ".csv");
    f << "t,ref_probe,ref_interface,ref_s1,ref_s2,check_probe";
    for (const Realisation& pk : su.packs)
      for (const char* v : {"lever", "plain"})
        for (const char* s : {"probe", "s1", "s2"}) f << ',' << v << pk.seed << '_' << s;
    f << '\n';
    for (std::size_t k = 0; k < t.size(); ++k) {
      f << t[k];
      for (int s = 0; s < 4; ++s) f << ',' << ref.series.v[s][k];
      f << ',' << (k < check.series.t.size() ? check.series.v[0][k] : 0.0);
      for (const RunResult& run : dumped)
        for (int s : {kProbe, kS1, kS2}) f << ',' << run.series.v[s][k];
      f << '\n';
    }
  }
  std::printf("  lambda/d = %g: %ld steps; per run: coupled %.1f s + %.1f s, all-FE %.1f s; "
              "max |C v| %.2e m/s\n",
              ratio, long(row.steps), row.sec_lever, row.sec_plain, row.sec_ref, row.mismatch);
  std::fflush(stdout);
  return row;
}

struct Stats {
  double mean_abs = 0.0, sd_abs = 0.0, coherent = 0.0;
};
Stats stats(const std::vector<std::complex<double>>& r) {
  Stats s;
  std::complex<double> sum = 0.0;
  for (const auto& x : r) {
    s.mean_abs += std::abs(x) / r.size();
    sum += x;
  }
  for (const auto& x : r) s.sd_abs += std::pow(std::abs(x) - s.mean_abs, 2);
  s.sd_abs = r.size() > 1 ? std::sqrt(s.sd_abs / (r.size() - 1)) : 0.0;
  s.coherent = std::abs(sum) / r.size();
  return s;
}

std::string fmt_stats(const Stats& s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f ± %.2f (%.2f)", s.mean_abs, s.sd_abs, s.coherent);
  return buf;
}

// The set-up: bar, packings, interface, load, steps.
void report_setup(std::ostringstream& s, const SetUp& su, const std::vector<Row>& rows,
                  double total_seconds) {
  const Options& o = su.opt;
  const Layout& l = su.layout;
  const double mm = 1e3;
  const Index across = o.section / o.fe_size;
  const double n = static_cast<double>(su.packs.size());
  double particles = 0, beams = 0, coupled = 0, empty_faces = 0, layer = 0, z_layer = 0, z_core = 0,
         spacing = 0, bond = 0, diameter = 0, held = 0, cook = 0;
  for (const Realisation& pk : su.packs) {
    particles += pk.region.packing.num_particles() / n;
    beams += pk.region.packing.num_bonds() / n;
    coupled += pk.iface.points.size() / n;
    empty_faces += pk.iface.coupling_faces_without_point / n;
    layer += pk.layer_particles / n;
    z_layer += pk.layer_coordination / n;
    z_core += pk.core_coordination / n;
    spacing += pk.spacing / n;
    bond += pk.bond_length / n;
    diameter += pk.mean_diameter / n;
    held += (pk.roller_x.size() + pk.roller_y.size() + pk.roller_xy.size()) / n;
    cook += pk.cook_seconds;
  }
  char buf[1024];
  s << "Set-up (`bench_wave_reflection" << (o.quick ? " --quick" : "") << "`):\n\n";
  std::snprintf(
      buf, sizeof buf,
      "- bar %.0f × %.0f mm; FE: %ld × %ld H8 across, h₁ = %.2f mm, z = 0 → %.0f mm (%ld "
      "elements); DE: z = %.0f → %.0f mm, %.0f particles and %.0f beams on average over %zu "
      "packings (seeds",
      su.side * mm, su.side * mm, long(across), long(across), su.h * mm, l.interface() * su.d * mm,
      long(l.interface() / o.fe_size * across * across), l.interface() * su.d * mm,
      l.total() * su.d * mm, particles, beams, su.packs.size());
  s << buf;
  for (const Realisation& pk : su.packs) s << ' ' << pk.seed;
  std::snprintf(buf, sizeof buf,
                "; %.1f s of packing), mean diameter d = 2r̄ = %.3f mm, radii uniform ±%.0f "
                "%% (the calibration's recipe)\n",
                cook, diameter * mm, 100 * su.cal.recipe.radius_spread);
  s << buf;
  s << (su.opt.from_template
            ? "- DE part cut from one packing of the whole bar (--packing template, the "
              "solver's default): its spheres reach across the interface plane\n"
            : "- DE part packed alone in its elements (--packing per_region): a wall at the "
              "interface plane\n");
  std::snprintf(buf, sizeof buf,
                "- lever-arm runs: rows at X* + %.1f (X_DE - X*), the FE field extrapolated "
                "there from the face point X* (--coupling-point: 0 face, 0.5 midpoint, 1 "
                "centre)\n",
                su.opt.row_fraction);
  s << buf;
  std::snprintf(buf, sizeof buf,
                "- DE spacing h₂ = (V/N)^⅓ = %.3f mm (used in the oracle; mean bond length "
                "%.3f mm); beams E_μ = %.3e Pa, r_μ = %.4f (cache entry 200 GPa / 0.3); contact "
                "off; DE density automatic (the FE mass)\n",
                spacing * mm, bond * mm, su.cal.E_mu, su.cal.r_mu);
  s << buf;
  std::snprintf(buf, sizeof buf,
                "- interface: %ld coupling faces, %.1f coupled DEs on average (%.1f faces "
                "without one) of the %.1f DEs whose centre is within 1.5 r of it; coordination "
                "of those %.2f, of the core (> 4 d from the interface, > 1.5 d from the sides) "
                "%.2f\n",
                long(su.packs.front().iface.coupling_faces), coupled, empty_faces, layer, z_layer,
                z_core);
  s << buf;
  if (o.roller)
    std::snprintf(buf, sizeof buf,
                  "- sides: lateral velocity held (FE symmetry conditions; the %.0f DEs within "
                  "1.1 r of a side face), a plane P wave: c = √(M/ρ) = %.0f m/s\n",
                  held, su.c);
  else
    std::snprintf(buf, sizeof buf, "- sides free: c = √(E/ρ) = %.0f m/s (bar)\n", su.c);
  s << buf;
  std::snprintf(buf, sizeof buf,
                "- load: axial velocity of the z = 0 nodes, Hann-windowed sine of %d cycles, "
                "%.2g m/s; probe: mass-weighted mean axial velocity of the node plane z = %.0f "
                "mm (%.0f mm before the interface); DE stations: slices ±d at %.0f and %.0f mm "
                "past the interface (node planes in the all-FE run)\n",
                o.cycles, kAmplitude, l.probe * su.d * mm, l.gap * su.d * mm, l.s1 * su.d * mm,
                l.s2 * su.d * mm);
  s << buf;
  Index fewest = rows.front().steps, most = fewest;
  for (const Row& r : rows) {
    fewest = std::min(fewest, r.steps);
    most = std::max(most, r.steps);
  }
  std::snprintf(buf, sizeof buf,
                "- Δt = %.3g s = %.2f × min(Δt_FE = %.3g s, Δt_DE), %ld to %ld steps per run; "
                "total wall time %.0f s (%d thread%s)\n\n",
                su.dt, o.safety, su.dt_fe, long(fewest), long(most), total_seconds, o.threads,
                o.threads > 1 ? "s" : "");
  s << buf;
}

// The reflection per wavelength, and what its columns mean.
void report_table(std::ostringstream& s, const SetUp& su, const std::vector<Row>& rows) {
  char buf[1024];
  s << "| λ/d | f (kHz) | R lever arm | R eq. 24 | R chain oracle | R_imp (c_DE/c_FE) | T₁, T₂ "
       "| check: FE h₁ → 1.5 h₁, R / oracle | wall s per run: lever arm / eq. 24 / all-FE |\n"
       "|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    std::vector<std::complex<double>> lev, pla;
    double t1 = 0, t2 = 0, c_de = 0;
    int coherent = 0;
    for (const SeedResult& sr : r.seeds) {
      lev.push_back(sr.r_lever);
      pla.push_back(sr.r_plain);
      t1 += sr.t1 / r.seeds.size();
      t2 += sr.t2 / r.seeds.size();
      if (sr.t2 >= kCoherentEnough) {
        c_de += sr.c_de;
        ++coherent;
      }
    }
    char imp[96];
    if (coherent > 0) {
      c_de /= coherent;
      const std::string some = coherent < static_cast<int>(r.seeds.size())
                                   ? " [" + std::to_string(coherent) + " seeds]"
                                   : "";
      std::snprintf(imp, sizeof imp, "%+.3f (%.3f)%s", (r.c_fe - c_de) / (r.c_fe + c_de),
                    c_de / r.c_fe, some.c_str());
    } else {
      std::snprintf(imp, sizeof imp, "— (T₂ < %.2f)", kCoherentEnough);
    }
    std::snprintf(buf, sizeof buf,
                  "| %g | %.0f | %s | %s | %s | %s | %.2f, %.2f | %.4f (%+.0f°) / %s | "
                  "%.1f / %.1f / %.1f |\n",
                  r.ratio, r.frequency / 1e3, fmt_stats(stats(lev)).c_str(),
                  fmt_stats(stats(pla)).c_str(), fmt_oracle(r.oracle).c_str(), imp, t1, t2,
                  std::abs(r.r_check), std::arg(r.r_check) * 180.0 / std::numbers::pi,
                  fmt_oracle(r.oracle_check).c_str(), r.sec_lever, r.sec_plain, r.sec_ref);
    s << buf;
  }
  std::snprintf(buf, sizeof buf, "%.4f", rows.front().c_fe / su.c);
  s << "\nR: |R| mean ± standard deviation over the packings (|mean R|, the coherent part) of "
       "the axial-velocity reflection at the burst's centre frequency (probe window: the "
       "reflected burst and echoes from up to "
    << kEchoDepth
    << " d behind the interface), referred to the interface plane. Oracles are signed, > 0 when "
       "the far side is softer (the stress "
       "coefficient is −R). R_imp = (c_FE − c_DE)/(c_FE + c_DE), group speeds between the two "
       "stations, lever-arm runs whose T₂ ≥ "
    << kCoherentEnough << " against the all-FE run (c_FE/c = " << buf
    << " at λ/d = " << rows.front().ratio
    << "). T₁, T₂: coherent velocity amplitude at the DE stations over the all-FE run's at the "
       "same places (lever arm, mean over packings). Check: the all-FE bar whose elements "
       "grow to 1.5 h₁ at the interface, |R| (phase) measured the same way, against the "
       "exact chain oracle.\n\n";
}

// |R| of each packing.
void report_per_packing(std::ostringstream& s, const SetUp& su, const std::vector<Row>& rows) {
  char buf[1024];
  s << "Per packing, |R| lever arm / eq. 24 (phase of the lever-arm R):\n\n| seed |";
  for (const Row& r : rows) s << " λ/d = " << r.ratio << " |";
  s << "\n|---|";
  for (std::size_t k = 0; k < rows.size(); ++k) s << "---|";
  s << '\n';
  for (std::size_t p = 0; p < su.packs.size(); ++p) {
    s << "| " << su.packs[p].seed << " |";
    for (const Row& r : rows) {
      const SeedResult& sr = r.seeds[p];
      std::snprintf(buf, sizeof buf, " %.3f / %.3f (%+.0f°) |", std::abs(sr.r_lever),
                    std::abs(sr.r_plain), std::arg(sr.r_lever) * 180.0 / std::numbers::pi);
      s << buf;
    }
    s << '\n';
  }
}

std::string report(const SetUp& su, const std::vector<Row>& rows, double total_seconds) {
  std::ostringstream s;
  report_setup(s, su, rows, total_seconds);
  report_table(s, su, rows);
  report_per_packing(s, su, rows);
  return s.str();
}

} // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    log::set_level(log::Level::warn);
    omp_set_num_threads(o.threads);
    std::printf("bench_wave_reflection: ratios");
    for (double r : o.ratios) std::printf(" %g", r);
    std::printf(", %d cycles, section %ld d, FE size %ld d, sides %s, radius %g m, seeds", o.cycles,
                long(o.section), long(o.fe_size), o.roller ? "roller" : "free", o.radius);
    for (auto s : o.seeds) std::printf(" %llu", static_cast<unsigned long long>(s));
    std::printf(", safety %g, %d thread(s)%s, cache %s\n", o.safety, o.threads,
                o.quick ? ", quick" : "", o.cache.c_str());
    std::fflush(stdout);
    const ScopedTimer timer;
    const SetUp su = build(o);
    std::printf("dt = %.3g s (FE %.3g)\n", su.dt, su.dt_fe);
    std::vector<Row> rows;
    for (double ratio : o.ratios) rows.push_back(measure(su, ratio));
    const std::string text = report(su, rows, timer.seconds());
    std::printf("\n%s", text.c_str());
    if (!o.out.empty()) {
      std::ofstream f(o.out);
      f << text;
      if (!f) throw_runtime("cannot write ", o.out);
      std::printf("written to %s\n", o.out.c_str());
    }
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "bench_wave_reflection: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_wave_reflection: %s\n", e.what());
    return 1;
  }
}
