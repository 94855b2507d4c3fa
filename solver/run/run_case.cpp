#include "solver/run/run_case.hpp"

#include "calibrate/reference_block.hpp"
#include "shared/config/parameters.hpp"
#include "shared/io/calibration_cache.hpp"
#include "shared/mesh/generators.hpp"
#include "shared/mesh/gmsh_reader.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/progress.hpp"
#include "shared/util/threads.hpp"
#include "shared/util/version.hpp"
#include "solver/coupling/coupled_step.hpp"
#include "solver/fem/central_difference.hpp"
#include "solver/fem/deactivation.hpp"
#include "solver/fem/gauss_fields.hpp"
#include "solver/output/results_writer.hpp"
#include "solver/remesh/region_packing.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <omp.h>
#include <optional>

namespace fdem {

namespace {

namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

VolumeMesh build_mesh(const MeshSection& m, const fs::path& case_dir) {
  if (m.source == "file") {
    if (m.file.empty()) throw_input("mesh.file: required when mesh.source is file");
    const fs::path p = fs::path(m.file).is_absolute() ? fs::path(m.file) : case_dir / m.file;
    return read_gmsh(p);
  }
  std::array<Index, 3> n{};
  for (int k = 0; k < 3; ++k) {
    if (m.cells[k] != std::floor(m.cells[k]))
      throw_input("mesh.cells: ", m.cells[k], " is not a whole number");
    n[k] = static_cast<Index>(m.cells[k]);
    if (!(m.hi[k] > m.lo[k]))
      throw_input("mesh.hi: must exceed mesh.lo in every coordinate (", m.lo[k], " >= ", m.hi[k],
                  ")");
  }
  return make_box(Vec3(m.lo[0], m.lo[1], m.lo[2]), Vec3(m.hi[0], m.hi[1], m.hi[2]), n,
                  m.element == "T4" ? ElementType::T4 : ElementType::H8);
}

std::array<bool, 3> components_of(const BoundarySection& b) {
  std::array<bool, 3> c{false, false, false};
  for (const std::string& s : b.components) {
    if (s == "x")
      c[0] = true;
    else if (s == "y")
      c[1] = true;
    else if (s == "z")
      c[2] = true;
    else
      throw_input("boundary condition '", b.name, "': component '", s, "' (allowed x, y, z)");
  }
  if (!c[0] && !c[1] && !c[2])
    throw_input("boundary condition '", b.name, "': no component (allowed x, y, z)");
  return c;
}

TimeFunction function_of(const BoundarySection& b) {
  if (b.function == "ramp") {
    if (!(b.t1 > b.t0))
      throw_input("boundary condition '", b.name, "': ramp t1 = ", b.t1,
                  " must exceed t0 = ", b.t0);
    return TimeFunction::ramp(b.t0, b.t1, b.v0, b.v1);
  }
  if (b.function == "sinusoid")
    return TimeFunction::sinusoid(b.amplitude, b.period, b.phase, b.offset);
  if (b.function == "table") {
    if (b.times.empty() || b.times.size() != b.values.size())
      throw_input("boundary condition '", b.name, "': table needs as many values as times (",
                  b.times.size(), " times, ", b.values.size(), " values, at least one)");
    for (std::size_t k = 1; k < b.times.size(); ++k)
      if (!(b.times[k] > b.times[k - 1]))
        throw_input("boundary condition '", b.name, "': table times must increase (entry ", k, ")");
    return TimeFunction::table(b.times, b.values);
  }
  return TimeFunction::constant(b.value);
}

Vec3 vec(const std::array<double, 3>& a) {
  return Vec3(a[0], a[1], a[2]);
}

Box3 box_of(const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
  Box3 b;
  b.lo = vec(lo);
  b.hi = vec(hi);
  return b;
}

NodeSelector node_selector_of(const BoundarySection& b) {
  if (b.select == "plane") {
    if (vec(b.normal).norm() == 0.0)
      throw_input("boundary condition '", b.name, "': plane normal is zero");
    return NodeSelector::on_plane(vec(b.point), vec(b.normal), b.tolerance);
  }
  if (b.select == "box") return NodeSelector::in_box(box_of(b.box_lo, b.box_hi), b.tolerance);
  if (b.select == "group") return NodeSelector::named(b.group);
  return NodeSelector::all_nodes();
}

BoundaryCondition fe_condition_of(const BoundarySection& b) {
  const NodeSelector sel = node_selector_of(b);
  if (b.kind == "symmetry") return BoundaryCondition::symmetry(b.name, sel, b.axis);
  if (b.kind == "displacement")
    return BoundaryCondition::displacement(b.name, sel, components_of(b), function_of(b));
  if (b.kind == "velocity")
    return BoundaryCondition::velocity(b.name, sel, components_of(b), function_of(b));
  return BoundaryCondition::fixed(b.name, sel, components_of(b));
}

// DEs a condition holds: those whose surface reaches the plane or box (within the
// tolerance); boundary DEs sit one radius inside the surface they were packed against.
std::vector<Index> select_particles(const BoundarySection& b, const Packing& pk, double tol) {
  std::vector<Index> out;
  if (b.select == "group") return out; // mesh node groups name FE nodes only
  const Vec3 n = vec(b.normal).normalized();
  const Box3 box = box_of(b.box_lo, b.box_hi);
  for (Index p = 0; p < pk.num_particles(); ++p) {
    const Vec3 x = pk.position.row(p).transpose();
    const double reach = 1.05 * pk.radius[p] + tol;
    bool take = false;
    if (b.select == "all") {
      take = true;
    } else if (b.select == "plane") {
      take = std::abs((x - vec(b.point)).dot(n)) <= reach;
    } else {
      take = (x.array() >= box.lo.array() - reach).all() &&
             (x.array() <= box.hi.array() + reach).all();
    }
    if (take) out.push_back(p);
  }
  return out;
}

KinematicBC de_condition_of(const BoundarySection& b, std::vector<Index> particles) {
  KinematicBC bc(b.name, std::move(particles));
  if (b.kind == "symmetry") {
    bc.displacement(b.axis, TimeFunction::constant(0.0));
    return bc;
  }
  const std::array<bool, 3> c = components_of(b);
  if (b.kind == "fixed") {
    for (int k = 0; k < 3; ++k)
      if (c[k]) bc.displacement(k, TimeFunction::constant(0.0));
    if (c[0] && c[1] && c[2]) bc.hold_rotation();
    return bc;
  }
  const TimeFunction f = function_of(b);
  for (int k = 0; k < 3; ++k)
    if (c[k]) {
      if (b.kind == "displacement")
        bc.displacement(k, f);
      else
        bc.velocity(k, f);
    }
  return bc;
}

// Everything the loop needs, built once from the case.
struct Problem {
  CaseFile c;
  fs::path case_dir;
  FemModel fe;
  FemState fs;
  FaceAdjacency adjacency;
  std::optional<PackedRegion> region;
  std::unique_ptr<DemModel> de;
  std::vector<Index> de_bc_index; // per case BC: index in the DEM, or -1
  LagrangeCoupling coupling;
  CouplingWork work;
  Index fe_active = 0;
  double pack_seconds = 0, coupling_seconds = 0;
};

CalibrationEntry find_calibration(const Problem& pb) {
  const DeSection& d = pb.c.de;
  const fs::path cache_path = fs::path(d.calibration_cache).is_absolute()
                                  ? fs::path(d.calibration_cache)
                                  : pb.case_dir / d.calibration_cache;
  const CalibrationRecipe recipe = calibration::recipe_by_name(d.recipe);
  if (recipe.radius_distribution != d.radius_distribution ||
      std::abs(recipe.radius_spread - d.radius_spread) > 1e-12)
    throw_input("de: radius_distribution ", d.radius_distribution, " and radius_spread ",
                d.radius_spread, " differ from recipe '", d.recipe, "' (",
                recipe.radius_distribution, ", ", recipe.radius_spread,
                "): the calibration would not apply");
  const std::string key =
      calibration_key(recipe, d.nu_mu, pb.c.material.young, pb.c.material.poisson);
  const CalibrationCache cache = CalibrationCache::open(cache_path);
  const std::optional<CalibrationEntry> e = cache.find(key);
  if (!e)
    throw_input("de: no calibration for E = ", pb.c.material.young,
                " Pa, nu = ", pb.c.material.poisson, " (recipe ", d.recipe, ", nu_mu ", d.nu_mu,
                ") in ", cache_path.string(), "; run: calibrate --E ", pb.c.material.young,
                " --nu ", pb.c.material.poisson, " --recipe ", d.recipe, " --nu-mu ", d.nu_mu,
                " --cache ", cache_path.string());
  return *e;
}

void build_de(Problem& pb) {
  const DeSection& d = pb.c.de;
  if (d.initial_region == "none") return;
  std::vector<Index> elements;
  const Box3 box = box_of(d.region_lo, d.region_hi);
  for (Index e = 0; e < pb.fe.num_elements(); ++e)
    if (d.initial_region == "all" || box.contains(element_centroid(pb.fe.mesh, e)))
      elements.push_back(e);
  if (elements.empty())
    throw_input("de.region_lo/region_hi: the box [", box.lo.transpose(), "] - [",
                box.hi.transpose(), "] contains no element centroid");
  if (!(d.radius_mean > 0.0)) throw_input("de.radius_mean: required (> 0) when there are DEs");
  const CalibrationEntry cal = find_calibration(pb);
  CookConfig cook;
  cook.radii.kind = radius_kind_from_string(d.radius_distribution);
  cook.radii.mean = d.radius_mean;
  cook.radii.spread = d.radius_spread;
  cook.seed = static_cast<std::uint64_t>(d.seed);
  cook.coordination = cal.recipe.coordination_target;
  const auto t0 = std::chrono::steady_clock::now();
  pb.region = pack_region(pb.fe.mesh, pb.adjacency, elements, cook, pb.c.material.density,
                          "de.initial_region");
  pb.pack_seconds = seconds_since(t0);
  for (const auto& w : pb.region->report.warnings) log::warn(w);
  log::info("packed ", elements.size(), " elements with ", pb.region->packing.num_particles(),
            " DEs and ", pb.region->packing.num_bonds(), " beams in ", pb.pack_seconds, " s");

  DemParameters p;
  p.density = pb.region->density;
  p.beam = BeamMaterial{cal.E_mu, cal.nu_mu, cal.r_mu};
  p.contact = d.contact;
  if (d.failure != "none") {
    double threshold = d.failure_threshold;
    if (threshold < 0.0) {
      if (d.failure != "axial_strain" || !std::isfinite(cal.failure_strain))
        throw_input("de.failure_threshold: required for failure ", d.failure,
                    " (the calibration entry has no calibrated failure strain; run calibrate "
                    "with --strength to add one)");
      threshold = cal.failure_strain;
    }
    p.failure = FailureCriterion::from_name(d.failure, threshold);
  }
  pb.de = std::make_unique<DemModel>(pb.region->packing, p);
  deactivate_elements(pb.fe, pb.fs, pb.region->elements);

  const double diag = mesh_bbox(pb.fe.mesh).size().norm();
  for (const BoundarySection& b : pb.c.boundary_conditions) {
    const double tol = b.tolerance > 0 ? b.tolerance : 1e-9 * diag;
    std::vector<Index> parts = select_particles(b, pb.region->packing, tol);
    if (parts.empty()) {
      pb.de_bc_index.push_back(-1);
      continue;
    }
    pb.de_bc_index.push_back(pb.de->add_boundary_condition(de_condition_of(b, std::move(parts))));
  }
}

Index count_active(const FemState& s) {
  return static_cast<Index>(std::count(s.element_active.begin(), s.element_active.end(), 1));
}

// The displacement of the material point X* of coupled DE k (its centre's displacement
// plus the rotation of its lever arm d = X* − X) and the FE displacement at X*.
Vec3 de_point_displacement(const Problem& pb, const CouplingPoint& cp) {
  const ParticleState& ps = pb.de->particles();
  const Vec3 x0 = ps.reference.row(cp.particle).transpose();
  const Vec3 d = cp.point - x0;
  return ps.position.row(cp.particle).transpose() - x0 +
         ps.orientation[static_cast<std::size_t>(cp.particle)] * d - d;
}

Vec3 fe_point_displacement(const Problem& pb, const CouplingPoint& cp) {
  Vec3 u = Vec3::Zero();
  for (int a = 0; a < cp.num_nodes; ++a) u += cp.shape[a] * pb.fs.u.row(cp.nodes[a]).transpose();
  return u;
}

// The coupled DE whose face point X* is nearest the probe: the paper's virtual points
// X*_m (DE side) and X*_M (FE side) of Figure 15 are then the same material point seen
// from both sides.
const CouplingPoint& probe_point(const Problem& pb, const Point3& x) {
  const auto& pts = pb.coupling.interface().points;
  std::size_t best = 0;
  for (std::size_t k = 1; k < pts.size(); ++k)
    if ((pts[k].point - x).norm() < (pts[best].point - x).norm()) best = k;
  return pts[best];
}

// Largest |u_FE(X*) − u_DE(X*)| over the coupled DEs, and the largest |u_FE(X*)|.
std::pair<double, double> interface_gap(const Problem& pb) {
  double gap = 0.0, scale = 0.0;
  for (const CouplingPoint& cp : pb.coupling.interface().points) {
    const Vec3 uf = fe_point_displacement(pb, cp);
    gap = std::max(gap, (uf - de_point_displacement(pb, cp)).norm());
    scale = std::max(scale, uf.norm());
  }
  return {gap, scale};
}

FrameData make_frame(const Problem& pb, double time) {
  FrameData f;
  f.time = time;
  f.fe_type = pb.fe.mesh.type;
  if (pb.fe_active > 0) {
    const int npe = pb.fe.nodes_per_element;
    std::vector<Index> compact(static_cast<std::size_t>(pb.fe.num_nodes()), -1);
    std::vector<Index> nodes;
    for (Index e = 0; e < pb.fe.num_elements(); ++e)
      if (pb.fs.element_active[static_cast<std::size_t>(e)])
        for (int a = 0; a < npe; ++a) {
          const Index i = pb.fe.mesh.elements(e, a);
          if (compact[static_cast<std::size_t>(i)] < 0) {
            compact[static_cast<std::size_t>(i)] = 0;
            nodes.push_back(i);
          }
        }
    std::sort(nodes.begin(), nodes.end());
    for (std::size_t k = 0; k < nodes.size(); ++k)
      compact[static_cast<std::size_t>(nodes[k])] = static_cast<Index>(k);
    f.fe_nodes.resize(static_cast<Index>(nodes.size()), 3);
    f.fe_displacement.resize(static_cast<Index>(nodes.size()), 3);
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      f.fe_nodes.row(static_cast<Index>(k)) = pb.fe.mesh.nodes.row(nodes[k]);
      f.fe_displacement.row(static_cast<Index>(k)) = pb.fs.u.row(nodes[k]);
    }
    const Eigen::VectorXd strain = element_max_principal_strain(pb.fe, pb.fs);
    f.fe_elements.resize(pb.fe_active, npe);
    f.fe_max_principal_strain.resize(pb.fe_active);
    Index row = 0;
    for (Index e = 0; e < pb.fe.num_elements(); ++e) {
      if (!pb.fs.element_active[static_cast<std::size_t>(e)]) continue;
      for (int a = 0; a < npe; ++a)
        f.fe_elements(row, a) = compact[static_cast<std::size_t>(pb.fe.mesh.elements(e, a))];
      f.fe_max_principal_strain[row] = strain[e];
      ++row;
    }
  }
  if (pb.de) {
    const ParticleState& ps = pb.de->particles();
    f.de_position = ps.position;
    f.de_radius = ps.radius;
    f.de_velocity = ps.velocity;
    f.de_rotation.resize(ps.size(), 4);
    for (Index p = 0; p < ps.size(); ++p) {
      const Quat& q = ps.orientation[static_cast<std::size_t>(p)];
      f.de_rotation.row(p) << q.w(), q.x(), q.y(), q.z();
    }
    const BeamSet& beams = pb.de->beams();
    f.beam_pairs = beams.pairs;
    f.beam_broken = beams.broken;
  }
  return f;
}

struct Budget {
  double kinetic = 0, elastic = 0, dissipated = 0, external = 0, coupling = 0;
  double residual = 0;
};

Budget budget(const Problem& pb) {
  Budget b;
  if (pb.fe_active > 0) {
    b.kinetic += pb.fs.energy.kinetic;
    b.elastic += pb.fs.energy.strain;
    b.external += pb.fs.energy.external_work;
    b.residual -= pb.fs.energy.balance_residual(); // FE keeps initial + W − removed − K − S
  }
  if (pb.de) {
    const DemEnergies& e = pb.de->energies();
    b.kinetic += e.kinetic();
    b.elastic += e.elastic();
    b.dissipated += e.dissipated();
    b.external += e.external_work();
    b.residual += pb.de->energy_balance_residual();
    b.coupling = pb.work.total(*pb.de);
  }
  return b;
}

} // namespace

std::string resolve_case(const fs::path& case_file, const std::vector<std::string>& overrides) {
  return to_yaml(parse_case_file<CaseFile>(case_file, overrides));
}

std::string case_file_reference() {
  return detail::reference_markdown(*spec_of<CaseFile>(), "Solver case file");
}

RunSummary run_case(const RunOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  Problem pb;
  pb.c = parse_case_file<CaseFile>(options.case_file, options.overrides);
  pb.case_dir = options.case_file.has_parent_path() ? options.case_file.parent_path() : ".";
  for (const auto& line : echo_lines(pb.c)) log::info(line);
  {
    std::vector<std::string> names;
    for (const auto& b : pb.c.boundary_conditions) names.push_back(b.name);
    for (const auto& p : pb.c.probes) names.push_back("probe " + p.name);
    std::sort(names.begin(), names.end());
    const auto dup = std::adjacent_find(names.begin(), names.end());
    if (dup != names.end()) throw_input("boundary_conditions/probes: name '", *dup, "' used twice");
  }

  VolumeMesh mesh = build_mesh(pb.c.mesh, pb.case_dir);
  std::vector<BoundaryCondition> fe_bcs;
  for (const BoundarySection& b : pb.c.boundary_conditions) fe_bcs.push_back(fe_condition_of(b));
  const MaterialSection& m = pb.c.material;
  pb.fe = make_fem_model(std::move(mesh), ElasticMaterial{m.young, m.poisson, m.density},
                         std::move(fe_bcs));
  pb.fs = make_state(pb.fe);
  pb.adjacency = build_face_adjacency(pb.fe.mesh);
  const Index n_fe_initial = pb.fe.num_elements();
  build_de(pb);
  pb.fe_active = count_active(pb.fs);

  // Conditions that hold nothing in either part are mistakes.
  for (std::size_t k = 0; k < pb.c.boundary_conditions.size(); ++k) {
    bool fe_holds = false;
    for (const ConstrainedDof& c : pb.fe.constrained)
      if (c.condition == static_cast<int>(k) && pb.fs.node_active[static_cast<std::size_t>(c.node)])
        fe_holds = true;
    const bool de_holds = pb.de && pb.de_bc_index[k] >= 0;
    if (!fe_holds && !de_holds)
      throw_input("boundary condition '", pb.c.boundary_conditions[k].name,
                  "': selects no node of an active element and no DE");
  }

  const bool coupled = pb.de && pb.fe_active > 0;
  if (coupled) {
    const auto t0 = std::chrono::steady_clock::now();
    CouplingInterface iface = find_coupling_interface(
        pb.fe.mesh, pb.adjacency, pb.region->elements, pb.fs.element_active,
        pb.region->packing.position, pb.region->packing.radius, pb.region->packing.on_boundary);
    log::info("coupling: ", iface.points.size(), " DEs on ", iface.coupling_faces, " FE faces (",
              iface.coupling_faces_without_point, " faces without a DE)");
    pb.coupling = LagrangeCoupling(std::move(iface), pb.fe, pb.fs, *pb.de, pb.c.de.lever_arm);
    pb.coupling_seconds = seconds_since(t0);
  }
  if (!pb.c.probes.empty() && !coupled)
    throw_input("probes: '", pb.c.probes.front().name,
                "' needs an FE-DE interface, and this case has none");

  const Index work_per_step =
      (pb.de ? pb.de->num_beams() + pb.de->num_particles() : 0) + 8 * pb.fe_active;
  const int threads =
      threads_for(work_per_step, options.threads > 0 ? options.threads : -idle_cores());
  omp_set_num_threads(threads);
  log::info("threads: ", threads, options.threads > 0 ? "" : " (automatic)");

  const double dt_fe =
      pb.fe_active > 0 ? critical_time_step(pb.fe, pb.fs) : std::numeric_limits<double>::infinity();
  const double dt_de =
      pb.de ? pb.de->critical_time_step() : std::numeric_limits<double>::infinity();
  const double dt = pb.c.time.safety * std::min(dt_fe, dt_de);
  if (!std::isfinite(dt) || !(dt > 0)) throw_runtime("no stable time step (dt = ", dt, " s)");
  const Index steps = static_cast<Index>(std::ceil(pb.c.time.end_time / dt - 1e-9));
  log::info("dt = ", dt, " s (FE bound ", dt_fe, " s, DE bound ", dt_de, " s, safety ",
            pb.c.time.safety, "), ", steps, " steps");
  const Index history_every =
      pb.c.output.history_every > 0 ? pb.c.output.history_every : std::max<Index>(1, steps / 2000);
  const Index frames = pb.c.output.frames;

  ResultsMeta meta;
  meta.version = version();
  meta.config = to_yaml(pb.c);
  meta.seed = static_cast<std::uint64_t>(pb.c.de.seed);
  ResultsWriter writer(options.output, meta);

  auto record = [&](double time) {
    HistoryRow row;
    row.time = time;
    const Budget b = budget(pb);
    row.energy_kinetic = b.kinetic;
    row.energy_elastic = b.elastic;
    row.energy_dissipated = b.dissipated;
    row.work_external = b.external - b.coupling;
    for (std::size_t k = 0; k < pb.c.boundary_conditions.size(); ++k) {
      Vec3 r = Vec3::Zero();
      if (pb.fe_active > 0 && k < pb.fs.reaction.size()) r += pb.fs.reaction[k];
      if (pb.de && pb.de_bc_index[k] >= 0) r += pb.de->reaction(pb.de_bc_index[k]);
      row.reaction.emplace_back(pb.c.boundary_conditions[k].name, r);
    }
    row.series.emplace_back("work_coupling", std::vector<double>{b.coupling});
    if (coupled) {
      const auto [gap, scale] = interface_gap(pb);
      row.series.emplace_back("interface_gap", std::vector<double>{gap, scale});
    }
    for (const ProbeSection& p : pb.c.probes) {
      const CouplingPoint& cp = probe_point(pb, vec(p.point));
      const Vec3 uf = fe_point_displacement(pb, cp), ud = de_point_displacement(pb, cp);
      row.series.emplace_back(p.name + "_fe", std::vector<double>{uf.x(), uf.y(), uf.z()});
      row.series.emplace_back(p.name + "_de", std::vector<double>{ud.x(), ud.y(), ud.z()});
    }
    writer.add_history(std::move(row));
  };

  if (coupled) start_coupled(pb.fe, pb.fs, *pb.de, pb.coupling, dt, pb.work);
  if (pb.de) pb.de->prepare();
  double energy_scale = 0.0, worst_residual = 0.0;
  record(0.0);
  writer.add_frame(make_frame(pb, 0.0));
  Index next_frame = 1;
  const auto loop0 = std::chrono::steady_clock::now();
  Progress bar("solve", steps);
  for (Index s = 1; s <= steps; ++s) {
    if (coupled) {
      coupled_step(pb.fe, pb.fs, *pb.de, pb.coupling, dt, dt, pb.work);
    } else if (pb.de) {
      pb.de->step(dt);
    } else {
      step(pb.fe, pb.fs, dt);
    }
    const double t = static_cast<double>(s) * dt;
    if (s % history_every == 0 || s == steps) {
      record(t);
      const Budget b = budget(pb);
      energy_scale = std::max({energy_scale, b.kinetic + b.elastic, std::abs(b.external)});
      worst_residual = std::max(worst_residual, std::abs(b.residual));
    }
    if (frames > 0 && (s == steps || t >= pb.c.time.end_time * static_cast<double>(next_frame) /
                                              static_cast<double>(frames))) {
      writer.add_frame(make_frame(pb, t));
      ++next_frame;
    }
    bar.update(s);
  }
  bar.finish();
  const double loop_seconds = seconds_since(loop0);

  RunSummary out;
  out.steps = steps;
  out.dt = dt;
  out.energy_balance_error = energy_scale > 0 ? worst_residual / energy_scale : 0.0;
  out.n_fe = pb.fe_active;
  out.n_de = pb.de ? pb.de->num_particles() : 0;
  out.n_beams = pb.de ? pb.de->num_beams() : 0;
  out.n_beams_broken = pb.de ? pb.de->num_broken_beams() : 0;
  out.wall_seconds = seconds_since(wall0);

  Summary sm;
  sm.strings.emplace_back("title", pb.c.title);
  sm.strings.emplace_back("version", version());
  sm.numbers = {{"n_fe_initial", static_cast<double>(n_fe_initial)},
                {"n_fe_final", static_cast<double>(out.n_fe)},
                {"n_de_final", static_cast<double>(out.n_de)},
                {"n_beams", static_cast<double>(out.n_beams)},
                {"n_beams_broken", static_cast<double>(out.n_beams_broken)},
                {"n_substitutions", 0.0},
                {"n_coupled_des", static_cast<double>(pb.coupling.num_points())},
                {"energy_balance_error", out.energy_balance_error},
                {"steps", static_cast<double>(steps)},
                {"dt", dt},
                {"dt_fe", dt_fe},
                {"dt_de", dt_de},
                {"seed", static_cast<double>(pb.c.de.seed)}};
  sm.arrays.emplace_back("substitution_times", std::vector<double>{});
  sm.objects.emplace_back("wall_time_s", std::vector<std::pair<std::string, double>>{
                                             {"total", out.wall_seconds},
                                             {"packing", pb.pack_seconds},
                                             {"coupling_setup", pb.coupling_seconds},
                                             {"time_loop", loop_seconds}});
  writer.finish(sm);
  log::info("done: ", steps, " steps in ", loop_seconds, " s (", out.wall_seconds,
            " s in all); energy balance error ", out.energy_balance_error, "; results in ",
            options.output.string());
  return out;
}

} // namespace fdem
