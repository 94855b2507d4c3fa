#include "solver/run/model_factory.hpp"

#include "shared/io/calibration_recipes.hpp"
#include "shared/mesh/generators.hpp"
#include "shared/mesh/gmsh_reader.hpp"
#include "shared/util/error.hpp"
#include "shared/util/input_file.hpp"
#include "shared/util/log.hpp"
#include "shared/util/memory_budget.hpp"
#include "solver/fem/boundary_conditions.hpp"
#include "solver/remesh/field_transfer.hpp"
#include "solver/run/memory_estimate.hpp"

#include <algorithm>
#include <cmath>

namespace fdem {

namespace {

namespace fs = std::filesystem;

Vec3 vec(const std::array<double, 3>& a) {
  return Vec3(a[0], a[1], a[2]);
}

Box3 box_of(const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
  Box3 b;
  b.lo = vec(lo);
  b.hi = vec(hi);
  return b;
}

} // namespace

VolumeMesh build_mesh(const MeshSection& m, const fs::path& case_dir) {
  const ElementType type = m.element;
  if (m.source == MeshSource::file) {
    if (m.file.empty()) throw_input("mesh.file: required when mesh.source is file");
    const fs::path p = fs::path(m.file).is_absolute() ? fs::path(m.file) : case_dir / m.file;
    return read_gmsh(p);
  }
  if (m.source == MeshSource::notched_plate) {
    const NotchedPlateSection& n = m.notched_plate;
    NotchedPlateSpec s;
    s.length = n.length;
    s.width = n.width;
    s.thickness = n.thickness;
    s.notch_depth = n.notch_depth;
    s.notch_width = n.notch_width;
    s.notch_both_edges = n.both_edges;
    s.element_size = n.element_size;
    s.notch_element_size = n.notch_element_size;
    s.layers = n.layers;
    s.type = type;
    return make_notched_plate(s);
  }
  if (m.source == MeshSource::kalthoff) {
    const KalthoffSection& k = m.kalthoff;
    KalthoffSpec s;
    s.length = k.length;
    s.height = k.height;
    s.thickness = k.thickness;
    s.notch_offset = k.notch_offset;
    s.notch_length = k.notch_length;
    s.notch_width = k.notch_width;
    s.element_size = k.element_size;
    s.notch_element_size = k.notch_element_size;
    s.layers = k.layers;
    s.type = type;
    return make_kalthoff_half_plate(s);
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
  return make_box(vec(m.lo), vec(m.hi), n, type);
}

namespace {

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

// The time function and the selector of a condition or a load (`what` names it in errors).
template <class S>
TimeFunction function_of(const S& b, const std::string& what) {
  if (b.function == FunctionKind::ramp) {
    if (!(b.t1 > b.t0)) throw_input(what, ": ramp t1 = ", b.t1, " must exceed t0 = ", b.t0);
    return TimeFunction::ramp(b.t0, b.t1, b.v0, b.v1);
  }
  if (b.function == FunctionKind::sinusoid)
    return TimeFunction::sinusoid(b.amplitude, b.period, b.phase, b.offset);
  if (b.function == FunctionKind::table) {
    if (b.times.empty() || b.times.size() != b.values.size())
      throw_input(what, ": table needs as many values as times (", b.times.size(), " times, ",
                  b.values.size(), " values, at least one)");
    for (std::size_t k = 1; k < b.times.size(); ++k)
      if (!(b.times[k] > b.times[k - 1]))
        throw_input(what, ": table times must increase (entry ", k, ")");
    return TimeFunction::table(b.times, b.values);
  }
  return TimeFunction::constant(b.value);
}

template <class S>
NodeSelector node_selector_of(const S& b, const std::string& what) {
  if (b.select == NodeSelection::plane) {
    if (vec(b.normal).norm() == 0.0) throw_input(what, ": plane normal is zero");
    return NodeSelector::on_plane(vec(b.point), vec(b.normal), b.tolerance);
  }
  if (b.select == NodeSelection::box)
    return NodeSelector::in_box(box_of(b.box_lo, b.box_hi), b.tolerance);
  if (b.select == NodeSelection::group) return NodeSelector::named(b.group);
  return NodeSelector::all_nodes();
}

std::string condition_name(const BoundarySection& b) {
  return "boundary condition '" + b.name + "'";
}

BoundaryCondition fe_condition_of(const BoundarySection& b) {
  const NodeSelector sel = node_selector_of(b, condition_name(b));
  if (b.kind == ConditionKind::symmetry) return BoundaryCondition::symmetry(b.name, sel, b.axis);
  if (b.kind == ConditionKind::displacement)
    return BoundaryCondition::displacement(b.name, sel, components_of(b),
                                           function_of(b, condition_name(b)));
  if (b.kind == ConditionKind::velocity)
    return BoundaryCondition::velocity(b.name, sel, components_of(b),
                                       function_of(b, condition_name(b)));
  return BoundaryCondition::fixed(b.name, sel, components_of(b));
}

// DEs a condition holds: those whose surface reaches the plane or box (within the
// tolerance); boundary DEs sit one radius inside the surface they were packed against.
std::vector<Index> select_particles(const BoundarySection& b, const MatX3d& reference,
                                    const Eigen::VectorXd& radius, double tol) {
  std::vector<Index> out;
  if (b.select == NodeSelection::group) return out; // mesh node groups name FE nodes only
  const Vec3 n = vec(b.normal).normalized();
  const Box3 box = box_of(b.box_lo, b.box_hi);
  for (Index p = 0; p < reference.rows(); ++p) {
    const Vec3 x = reference.row(p).transpose();
    const double reach = 1.05 * radius[p] + tol;
    bool take = false;
    if (b.select == NodeSelection::all)
      take = true;
    else if (b.select == NodeSelection::plane)
      take = std::abs((x - vec(b.point)).dot(n)) <= reach;
    else
      take = (x.array() >= box.lo.array() - reach).all() &&
             (x.array() <= box.hi.array() + reach).all();
    if (take) out.push_back(p);
  }
  return out;
}

KinematicBC de_condition_of(const BoundarySection& b, std::vector<Index> particles) {
  KinematicBC bc(b.name, std::move(particles));
  if (b.kind == ConditionKind::symmetry) {
    bc.displacement(b.axis, TimeFunction::constant(0.0));
    return bc;
  }
  const std::array<bool, 3> c = components_of(b);
  if (b.kind == ConditionKind::fixed) {
    for (int k = 0; k < 3; ++k)
      if (c[k]) bc.displacement(k, TimeFunction::constant(0.0));
    if (c[0] && c[1] && c[2]) bc.hold_rotation();
    return bc;
  }
  const TimeFunction f = function_of(b, condition_name(b));
  for (int k = 0; k < 3; ++k)
    if (c[k]) {
      if (b.kind == ConditionKind::displacement)
        bc.displacement(k, f);
      else
        bc.velocity(k, f);
    }
  return bc;
}

} // namespace

FemModel make_fe_model(const CaseFile& c, const fs::path& case_dir) {
  std::vector<std::string> names;
  for (const auto& b : c.boundary_conditions) names.push_back(b.name);
  for (const auto& l : c.loads) names.push_back(l.name);
  for (const auto& i : c.impactors) names.push_back("impactor " + i.name);
  for (const auto& p : c.probes) names.push_back("probe " + p.name);
  std::sort(names.begin(), names.end());
  const auto dup = std::adjacent_find(names.begin(), names.end());
  if (dup != names.end())
    throw_input("boundary_conditions/loads/impactors/probes: name '", *dup, "' used twice");
  // The run's memory is checked before anything that scales with it is built (the mesh
  // of a box is refused from its cell counts alone, docs/memory.md).
  if (const std::optional<RunMemoryCounts> box = box_memory_counts(c.mesh))
    check_run_memory(estimate_run_memory(*box));
  VolumeMesh mesh = build_mesh(c.mesh, case_dir);
  const RunMemoryEstimate memory = estimate_run_memory(c, mesh);
  log::info("memory estimate: ", format_bytes(memory.bytes), " (", describe(memory), ")");
  check_run_memory(memory);
  std::vector<BoundaryCondition> fe_bcs;
  for (const BoundarySection& b : c.boundary_conditions) fe_bcs.push_back(fe_condition_of(b));
  const MaterialSection& m = c.material;
  std::vector<InitialVelocity> initial;
  if (vec(c.initial_velocity).norm() > 0.0)
    initial.push_back(InitialVelocity{NodeSelector::all_nodes(), vec(c.initial_velocity)});
  FemModel fe = make_fem_model(std::move(mesh), ElasticMaterial{m.young, m.poisson, m.density},
                               std::move(fe_bcs), std::move(initial));
  if (!c.loads.empty()) {
    const FaceAdjacency adjacency = build_face_adjacency(fe.mesh);
    for (const LoadSection& l : c.loads) {
      const std::string what = "load '" + l.name + "'";
      SurfaceLoad load;
      load.name = l.name;
      load.kind =
          l.kind == LoadKind::pressure ? SurfaceLoad::Kind::pressure : SurfaceLoad::Kind::traction;
      load.traction = vec(l.traction);
      if (load.kind == SurfaceLoad::Kind::pressure && load.traction.norm() > 0.0)
        throw_input(what, ": kind pressure takes no `traction` (the function gives p in Pa; "
                          "use kind traction for a vector)");
      load.scale = function_of(l, what);
      resolve_surface_load(fe.mesh, adjacency, node_selector_of(l, what), load);
      fe.surface_loads.push_back(std::move(load));
    }
  }
  fe.body_acceleration = vec(c.body_force.acceleration);
  if (!fe.body_acceleration.allFinite()) throw_input("body_force.acceleration must be finite");
  return fe;
}

std::optional<DeCalibration> look_up_calibration(const CaseFile& c, const fs::path& case_dir) {
  const bool needs_de = c.de.initial_region != InitialRegion::none || c.remesh.enabled;
  if (c.remesh.enabled && !(c.remesh.threshold > 0.0))
    throw_input("remesh.threshold: required (> 0) when remesh.enabled is true");
  if (!needs_de) return std::nullopt;
  if (!(c.de.radius_mean > 0.0)) throw_input("de.radius_mean: required (> 0) when there are DEs");
  // Below a nanometre a DE is no continuum's particle, and r³ soon underflows.
  if (c.de.radius_mean < 1e-9)
    throw_input("de.radius_mean: ", c.de.radius_mean,
                " m (allowed: at least 1e-9 m when there are DEs)");
  const DeSection& d = c.de;
  const MaterialSection& m = c.material;
  const fs::path cache_path = fs::path(d.calibration_cache).is_absolute()
                                  ? fs::path(d.calibration_cache)
                                  : case_dir / d.calibration_cache;
  const CalibrationRecipe recipe = calibration::recipe_by_name(d.recipe);
  if (recipe.radius_distribution != d.radius_distribution ||
      std::abs(recipe.radius_spread - d.radius_spread) > 1e-12)
    throw_input("de: radius_distribution ", d.radius_distribution, " and radius_spread ",
                d.radius_spread, " differ from recipe '", d.recipe, "' (",
                recipe.radius_distribution, ", ", recipe.radius_spread,
                "): the calibration would not apply");
  const std::string key = calibration_key(recipe, d.nu_mu, m.young, m.poisson);
  const std::string calibrate_command =
      cat("calibrate --E ", m.young, " --nu ", m.poisson, " --recipe ", d.recipe, " --nu-mu ",
          d.nu_mu, " --cache ", cache_path.string());
  std::error_code ec;
  if (!fs::exists(cache_path, ec))
    throw_input("de.calibration_cache: ", cache_path.string(),
                ": no such file (relative paths resolve against the case file's directory); "
                "create it with: ",
                calibrate_command);
  require_regular_file(cache_path, "calibration cache (de.calibration_cache)");
  const CalibrationCache cache = CalibrationCache::open(cache_path);
  const std::optional<CalibrationEntry> cal = cache.find(key);
  if (!cal)
    throw_input("de: no calibration for E = ", m.young, " Pa, nu = ", m.poisson, " (recipe ",
                d.recipe, ", nu_mu ", d.nu_mu, ") in ", cache_path.string(),
                "; run: ", calibrate_command);
  DeCalibration out;
  out.coordination_target = cal->recipe.coordination_target;
  out.calibrated_gap_factor = cal->bond_gap_factor;
  if (c.remesh.enabled && c.remesh.coalescence == Coalescence::extend &&
      d.bond_rule == BondRule::calibrated && !(out.calibrated_gap_factor >= 0.0))
    throw_input("de.bond_rule: calibrated, but the calibration entry ", key,
                " has no bond gap factor; recalibrate (calibrate --E ", m.young, " --nu ",
                m.poisson, " --recipe ", d.recipe,
                " --cache NEW.h5) or set de.bond_rule: "
                "coordination");
  DemParameters& p = out.parameters;
  p.density = m.density; // replaced per particle (automatic density)
  p.beam = BeamMaterial{cal->E_mu, cal->nu_mu, cal->r_mu};
  p.contact = d.contact;
  if (d.failure != FailureLaw::none) {
    double threshold = d.failure_threshold;
    if (threshold < 0.0) {
      if (d.failure != FailureLaw::axial_strain || !std::isfinite(cal->failure_strain))
        throw_input("de.failure_threshold: required for failure ",
                    d.failure == FailureLaw::beam_stress ? "beam_stress" : "axial_strain",
                    " (the calibration entry has no calibrated failure strain; run calibrate "
                    "with --strength to add one)");
      threshold = cal->failure_strain;
    }
    p.failure = d.failure == FailureLaw::beam_stress ? FailureCriterion::beam_stress(threshold)
                                                     : FailureCriterion::axial_strain(threshold);
  }
  return out;
}

Impactor impactor_of(const ImpactorSection& s) {
  Impactor imp;
  imp.name = s.name;
  imp.shape = s.shape == ImpactorShape::cylinder     ? Impactor::Shape::cylinder
              : s.shape == ImpactorShape::half_space ? Impactor::Shape::half_space
                                                     : Impactor::Shape::sphere;
  imp.position = vec(s.position);
  imp.axis = vec(s.axis);
  imp.radius = s.radius;
  imp.length = s.length;
  imp.mass = s.mass;
  imp.velocity = vec(s.velocity);
  imp.imposed = s.motion == ImpactorMotion::imposed;
  imp.kappa = s.kappa;
  return imp;
}

std::unique_ptr<CoupledModel> make_coupled_model(const CaseFile& c, FemModel fe,
                                                 const std::optional<DeCalibration>& calibration) {
  const double diag = mesh_bbox(fe.mesh).size().norm();
  // The DE side of each condition, selected anew for every DE set.
  DeConditionFactory conditions = [sections = c.boundary_conditions,
                                   diag](const MatX3d& reference, const Eigen::VectorXd& radius) {
    std::vector<std::optional<KinematicBC>> out;
    for (const BoundarySection& b : sections) {
      const double tol = b.tolerance > 0 ? b.tolerance : 1e-9 * diag;
      std::vector<Index> parts = select_particles(b, reference, radius, tol);
      if (parts.empty())
        out.emplace_back();
      else
        out.emplace_back(de_condition_of(b, std::move(parts)));
    }
    return out;
  };
  CouplingSettings coupling;
  coupling.point_fraction = coupling_point_fraction(c.de.coupling_point);
  coupling.lever_arm = c.de.lever_arm;
  return std::make_unique<CoupledModel>(std::move(fe),
                                        calibration ? calibration->parameters : DemParameters{},
                                        std::move(conditions), coupling);
}

std::unique_ptr<Remesher> make_remesher(const CaseFile& c,
                                        const std::optional<DeCalibration>& calibration) {
  RemeshSettings s;
  const RemeshSection& r = c.remesh;
  s.coalescence = r.coalescence;
  s.source = r.packing;
  // A body that starts all DE needs every tile at once: one packing of it is cheaper.
  s.template_on_demand =
      r.template_mode == TemplateMode::on_demand && c.de.initial_region != InitialRegion::all;
  s.template_tile_size = r.template_tile_size;
  s.grow_layers = static_cast<int>(r.grow_layers);
  s.max_events = r.max_events;
  s.compatibility_correction = r.compatibility_correction;
  s.correction.relax = r.relax_new_des;
  s.correction.relax_depth = r.relax_depth;
  s.correction.lever_arm = c.de.lever_arm;
  PackingSettings& p = s.packing;
  p.radius_distribution = c.de.radius_distribution;
  p.radius_mean = c.de.radius_mean;
  p.radius_spread = c.de.radius_spread;
  p.seed = static_cast<std::uint64_t>(c.de.seed);
  p.fe_density = c.material.density;
  p.calibrated_bond_rule = c.de.bond_rule == BondRule::calibrated;
  if (calibration) {
    p.coordination_target = calibration->coordination_target;
    p.calibrated_gap_factor = calibration->calibrated_gap_factor;
  }
  std::optional<SubstitutionCriterion> criterion;
  if (calibration && r.enabled)
    criterion = SubstitutionCriterion::from_name(r.criterion, r.threshold);
  return std::make_unique<Remesher>(std::move(s), std::move(criterion));
}

} // namespace fdem
