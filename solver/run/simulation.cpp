#include "solver/run/simulation.hpp"

#include "calibrate/reference_block.hpp"
#include "cooker/bonding.hpp"
#include "shared/io/calibration_cache.hpp"
#include "shared/mesh/generators.hpp"
#include "shared/mesh/gmsh_reader.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "solver/coupling/face_projection.hpp"
#include "solver/fem/central_difference.hpp"
#include "solver/fem/deactivation.hpp"
#include "solver/fem/gauss_fields.hpp"
#include "solver/remesh/compatibility_correction.hpp"
#include "solver/remesh/de_interpolation.hpp"
#include "solver/remesh/field_transfer.hpp"
#include "solver/remesh/substitution.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <numbers>
#include <numeric>
#include <set>
#include <tuple>
#include <unordered_map>

namespace fdem {

namespace {

namespace fs = std::filesystem;

struct RegionNotPackable : InputError {
  using InputError::InputError;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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

VolumeMesh build_mesh(const MeshSection& m, const fs::path& case_dir) {
  const ElementType type = m.element == "T4" ? ElementType::T4 : ElementType::H8;
  if (m.source == "file") {
    if (m.file.empty()) throw_input("mesh.file: required when mesh.source is file");
    const fs::path p = fs::path(m.file).is_absolute() ? fs::path(m.file) : case_dir / m.file;
    return read_gmsh(p);
  }
  if (m.source == "notched_plate") {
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
  if (m.source == "kalthoff") {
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
std::vector<Index> select_particles(const BoundarySection& b, const MatX3d& reference,
                                    const Eigen::VectorXd& radius, double tol) {
  std::vector<Index> out;
  if (b.select == "group") return out; // mesh node groups name FE nodes only
  const Vec3 n = vec(b.normal).normalized();
  const Box3 box = box_of(b.box_lo, b.box_hi);
  for (Index p = 0; p < reference.rows(); ++p) {
    const Vec3 x = reference.row(p).transpose();
    const double reach = 1.05 * radius[p] + tol;
    bool take = false;
    if (b.select == "all")
      take = true;
    else if (b.select == "plane")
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

Index count_active(const FemState& s) {
  return static_cast<Index>(std::count(s.element_active.begin(), s.element_active.end(), 1));
}

// ½ Σ m v² + ½ u·f_int of the active FE part as it is now (f_int recomputed).
double fe_mechanical_energy(const FemModel& fe, FemState& fs) {
  compute_internal_force(fe, fs);
  double e = 0.0;
  for (Index i = 0; i < fe.num_nodes(); ++i)
    if (fs.node_active[static_cast<std::size_t>(i)])
      e += 0.5 * fs.mass[i] * fs.v.row(i).squaredNorm() + 0.5 * fs.u.row(i).dot(fs.f_int.row(i));
  return e;
}

// Junction bonds of the extend mode. Even packed against the old DEs (the part's spheres
// nest into the old wall layer, which itself was packed against a wall), fewer pairs cross
// the junction within the packings' gap ε than cross a plane inside a packing; packed
// against a wall, the junction was crossed by 0.5–2e5 beams per m² on the Kalthoff case
// for 4–7e5 inside, a weak plane where beams strain and break first. So the junction gets
// the density of a plane inside (`target` beams, see the call): pairs of spheres facing it
// from both sides, smallest gap first, at least every pair within `gap_factor` and none
// beyond max_auto_gap_factor (the cooker's limit for a cohesive link).
std::vector<std::array<Index, 2>> junction_bonds(const MatX3d& x, const Eigen::VectorXd& r,
                                                 const std::vector<Index>& old_candidates,
                                                 const std::vector<Index>& new_candidates,
                                                 std::size_t target, double gap_factor) {
  struct Pair {
    double gap;
    Index i, j;
  };
  std::vector<Pair> pairs;
  const double r_max = r.maxCoeff();
  const double cell = 2.0 * (1.0 + max_auto_gap_factor) * r_max;
  std::map<std::array<long, 3>, std::vector<Index>> grid;
  auto key = [&](const Vec3& p) {
    return std::array<long, 3>{static_cast<long>(std::floor(p.x() / cell)),
                               static_cast<long>(std::floor(p.y() / cell)),
                               static_cast<long>(std::floor(p.z() / cell))};
  };
  for (const Index j : new_candidates) grid[key(x.row(j).transpose())].push_back(j);
  for (const Index i : old_candidates) {
    const auto k = key(x.row(i).transpose());
    for (long a = -1; a <= 1; ++a)
      for (long b = -1; b <= 1; ++b)
        for (long c = -1; c <= 1; ++c) {
          const auto it = grid.find({k[0] + a, k[1] + b, k[2] + c});
          if (it == grid.end()) continue;
          for (const Index j : it->second) {
            const double g = (x.row(i) - x.row(j)).norm() / (r[i] + r[j]) - 1.0;
            if (g <= max_auto_gap_factor) pairs.push_back({g, std::min(i, j), std::max(i, j)});
          }
        }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.gap != b.gap ? a.gap < b.gap : std::tie(a.i, a.j) < std::tie(b.i, b.j);
  });
  std::size_t within = 0;
  while (within < pairs.size() && pairs[within].gap <= gap_factor) ++within;
  const std::size_t take = std::min(pairs.size(), std::max(target, within));
  std::vector<std::array<Index, 2>> out;
  for (std::size_t k = 0; k < take; ++k) out.push_back({pairs[k].i, pairs[k].j});
  log::info("junction: ", old_candidates.size(), " + ", new_candidates.size(), " facing spheres, ",
            take, " beams (target ", target, ", ", pairs.size(), " pairs within reach, gap up to ",
            take > 0 ? pairs[take - 1].gap : 0.0, ")");
  std::sort(out.begin(), out.end());
  return out;
}

// The old DEs an extension is packed against: those of the merged regions whose reference
// centre lies within two of the largest radii of the new elements' box (more are harmless:
// they stay fixed and only cost neighbour searches).
cooker::Surroundings junction_surroundings(const MatX3d& reference, const Eigen::VectorXd& radius,
                                           const std::vector<Index>& region,
                                           const std::set<Index>& merged, const VolumeMesh& mesh,
                                           std::span<const Index> elements, double r_max) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Index e : elements)
    for (Index a = 0; a < mesh.elements.cols(); ++a) {
      const Vec3 p = mesh.nodes.row(mesh.elements(e, a)).transpose();
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  lo.array() -= 2.0 * r_max;
  hi.array() += 2.0 * r_max;
  std::vector<Index> ids;
  for (Index q = 0; q < radius.size(); ++q) {
    const Vec3 p = reference.row(q).transpose();
    if (merged.count(region[static_cast<std::size_t>(q)]) && (p.array() >= lo.array()).all() &&
        (p.array() <= hi.array()).all())
      ids.push_back(q);
  }
  cooker::Surroundings out;
  out.fixed_position.resize(static_cast<Index>(ids.size()), 3);
  out.fixed_radius.resize(static_cast<Index>(ids.size()));
  for (std::size_t k = 0; k < ids.size(); ++k) {
    out.fixed_position.row(static_cast<Index>(k)) = reference.row(ids[k]);
    out.fixed_radius[static_cast<Index>(k)] = radius[ids[k]];
  }
  return out;
}

// Where the FE field of `elements` (about to be replaced) puts the old ends (below
// `first_new`) of the junction bonds: the relaxed centre x − u_FE(X) and orientation
// exp(−θ_FE) q, with u_FE extrapolated linearly from the nearest element (the old centres
// lie up to two radii outside the new elements) and θ_FE = axial(∇u) there. A beam bonded
// there sees its old end displaced and rotated as the FE field says.
std::map<Index, std::pair<Vec3, Quat>>
fe_relaxed_ends(const FemModel& fe, const FemState& fs, std::span<const Index> elements,
                const std::vector<std::array<Index, 2>>& bonds, Index first_new,
                const MatX3d& reference, const MatX3d& position,
                const std::vector<Quat>& orientation) {
  std::map<Index, std::pair<Vec3, Quat>> out;
  if (bonds.empty()) return out;
  const ElementLocator locator(fe.mesh, elements);
  for (const auto& b : bonds)
    for (const Index p : b) {
      if (p >= first_new || out.count(p)) continue;
      const Point3 x_ref = reference.row(p).transpose();
      const ElementPoint ep = locator.locate(x_ref);
      const Point3 at = map_to_reference(fe.mesh, ep.element, ep.xi);
      const Mat3 g = field_gradient(fe.mesh, fs.u, ep.element, ep.xi);
      const Vec3 u = interpolate(fe.mesh, fs.u, ep.element, ep.xi) + g * (x_ref - at);
      const Vec3 theta(0.5 * (g(2, 1) - g(1, 2)), 0.5 * (g(0, 2) - g(2, 0)),
                       0.5 * (g(1, 0) - g(0, 1)));
      out[p] = {Vec3(position.row(p).transpose()) - u,
                quat_from_rotation_vector(-theta) * orientation[static_cast<std::size_t>(p)]};
    }
  return out;
}

// The parts an extend event packs one after the other: the new elements' face-connected
// pieces when together they are not packable (they touch each other only along an edge or
// at a corner, across kept DEs) but each piece is; otherwise the new elements as one part.
std::vector<std::vector<Index>> extend_pieces(const VolumeMesh& mesh,
                                              const FaceAdjacency& adjacency,
                                              const std::vector<Index>& new_elements) {
  if (extract_boundary_shell(mesh, adjacency, new_elements).manifold()) return {new_elements};
  std::map<Index, std::size_t> slot;
  for (std::size_t k = 0; k < new_elements.size(); ++k) slot[new_elements[k]] = k;
  std::vector<int> piece_of(new_elements.size(), -1);
  std::vector<std::vector<Index>> pieces;
  const int fpe = faces_per_element(mesh.type);
  for (std::size_t k = 0; k < new_elements.size(); ++k) {
    if (piece_of[k] >= 0) continue;
    const int id = static_cast<int>(pieces.size());
    pieces.emplace_back();
    std::vector<std::size_t> stack{k};
    piece_of[k] = id;
    while (!stack.empty()) {
      const Index e = new_elements[stack.back()];
      stack.pop_back();
      pieces.back().push_back(e);
      for (int f = 0; f < fpe; ++f) {
        const auto it = slot.find(adjacency.across(e, f));
        if (it == slot.end() || piece_of[it->second] >= 0) continue;
        piece_of[it->second] = id;
        stack.push_back(it->second);
      }
    }
    std::sort(pieces.back().begin(), pieces.back().end());
  }
  if (pieces.size() < 2) return {new_elements};
  for (const auto& p : pieces)
    if (!extract_boundary_shell(mesh, adjacency, p).manifold()) return {new_elements};
  return pieces;
}

} // namespace

void Simulation::make_template() {
  try {
    // The case's seed, not the event counter: a resumed run makes the same template.
    template_ = make_packing_template(fe_.mesh, adjacency_,
                                      cook_config(static_cast<std::uint64_t>(c_.de.seed)));
  } catch (const InputError& e) {
    throw_input("remesh.packing template (one packing of the whole mesh): ", e.what(),
                "; remesh.packing per_region packs only the substituted parts");
  }
  pack_seconds_ += template_->seconds;
  log::info("packing template: ", template_->size(), " DEs, ", template_->packing.num_bonds(),
            " bonds over the whole mesh in ", template_->seconds, " s");
}

CookConfig Simulation::cook_config(std::uint64_t seed) const {
  CookConfig cook;
  cook.radii.kind = radius_kind_from_string(c_.de.radius_distribution);
  cook.radii.mean = c_.de.radius_mean;
  cook.radii.spread = c_.de.radius_spread;
  cook.seed = seed;
  cook.coordination = coordination_target_;
  return cook;
}

Simulation::Simulation(CaseFile c, fs::path case_dir)
    : c_(std::move(c)), case_dir_(std::move(case_dir)) {
  {
    std::vector<std::string> names;
    for (const auto& b : c_.boundary_conditions) names.push_back(b.name);
    for (const auto& p : c_.probes) names.push_back("probe " + p.name);
    std::sort(names.begin(), names.end());
    const auto dup = std::adjacent_find(names.begin(), names.end());
    if (dup != names.end()) throw_input("boundary_conditions/probes: name '", *dup, "' used twice");
  }
  VolumeMesh mesh = build_mesh(c_.mesh, case_dir_);
  std::vector<BoundaryCondition> fe_bcs;
  for (const BoundarySection& b : c_.boundary_conditions) fe_bcs.push_back(fe_condition_of(b));
  const MaterialSection& m = c_.material;
  fe_density_ = m.density;
  std::vector<InitialVelocity> initial;
  if (vec(c_.initial_velocity).norm() > 0.0)
    initial.push_back(InitialVelocity{NodeSelector::all_nodes(), vec(c_.initial_velocity)});
  fe_ = make_fem_model(std::move(mesh), ElasticMaterial{m.young, m.poisson, m.density},
                       std::move(fe_bcs), std::move(initial));
  fs_ = make_state(fe_);
  adjacency_ = build_face_adjacency(fe_.mesh);
  element_region_.assign(static_cast<std::size_t>(fe_.num_elements()), -1);
  fe_active_ = count_active(fs_);
  pack_seed_ = static_cast<std::uint64_t>(c_.de.seed);

  const bool needs_de = c_.de.initial_region != "none" || c_.remesh.enabled;
  if (c_.remesh.enabled && !(c_.remesh.threshold > 0.0))
    throw_input("remesh.threshold: required (> 0) when remesh.enabled is true");
  if (needs_de) {
    if (!(c_.de.radius_mean > 0.0))
      throw_input("de.radius_mean: required (> 0) when there are DEs");
    const DeSection& d = c_.de;
    const fs::path cache_path = fs::path(d.calibration_cache).is_absolute()
                                    ? fs::path(d.calibration_cache)
                                    : case_dir_ / d.calibration_cache;
    const CalibrationRecipe recipe = calibration::recipe_by_name(d.recipe);
    if (recipe.radius_distribution != d.radius_distribution ||
        std::abs(recipe.radius_spread - d.radius_spread) > 1e-12)
      throw_input("de: radius_distribution ", d.radius_distribution, " and radius_spread ",
                  d.radius_spread, " differ from recipe '", d.recipe, "' (",
                  recipe.radius_distribution, ", ", recipe.radius_spread,
                  "): the calibration would not apply");
    const std::string key = calibration_key(recipe, d.nu_mu, m.young, m.poisson);
    const CalibrationCache cache = CalibrationCache::open(cache_path);
    const std::optional<CalibrationEntry> cal = cache.find(key);
    if (!cal)
      throw_input("de: no calibration for E = ", m.young, " Pa, nu = ", m.poisson, " (recipe ",
                  d.recipe, ", nu_mu ", d.nu_mu, ") in ", cache_path.string(),
                  "; run: calibrate --E ", m.young, " --nu ", m.poisson, " --recipe ", d.recipe,
                  " --nu-mu ", d.nu_mu, " --cache ", cache_path.string());
    coordination_target_ = cal->recipe.coordination_target;
    calibrated_gap_factor_ = cal->bond_gap_factor;
    if (c_.remesh.enabled && c_.remesh.coalescence == "extend" && d.bond_rule == "calibrated" &&
        !(calibrated_gap_factor_ >= 0.0))
      throw_input("de.bond_rule: calibrated, but the calibration entry ", key,
                  " has no bond gap factor; recalibrate (calibrate --E ", m.young, " --nu ",
                  m.poisson, " --recipe ", d.recipe,
                  " --cache NEW.h5) or set de.bond_rule: "
                  "coordination");
    de_params_.density = m.density; // replaced per particle (automatic density)
    de_params_.beam = BeamMaterial{cal->E_mu, cal->nu_mu, cal->r_mu};
    de_params_.contact = d.contact;
    if (d.failure != "none") {
      double threshold = d.failure_threshold;
      if (threshold < 0.0) {
        if (d.failure != "axial_strain" || !std::isfinite(cal->failure_strain))
          throw_input("de.failure_threshold: required for failure ", d.failure,
                      " (the calibration entry has no calibrated failure strain; run calibrate "
                      "with --strength to add one)");
        threshold = cal->failure_strain;
      }
      de_params_.failure = FailureCriterion::from_name(d.failure, threshold);
    }
    criterion_ = c_.remesh.enabled
                     ? std::make_unique<SubstitutionCriterion>(SubstitutionCriterion::from_name(
                           c_.remesh.criterion, c_.remesh.threshold))
                     : nullptr;
  }

  // The template is made before the run, so that a body too large to pack whole is refused
  // before any output is written.
  if (c_.remesh.coalescence == "extend" && c_.remesh.packing == "template" &&
      (c_.remesh.enabled || c_.de.initial_region != "none"))
    make_template();

  if (c_.de.initial_region != "none") {
    std::vector<Index> elements;
    const Box3 box = box_of(c_.de.region_lo, c_.de.region_hi);
    for (Index e = 0; e < fe_.num_elements(); ++e)
      if (c_.de.initial_region == "all" || box.contains(element_centroid(fe_.mesh, e)))
        elements.push_back(e);
    if (elements.empty())
      throw_input("de.region_lo/region_hi: the box [", box.lo.transpose(), "] - [",
                  box.hi.transpose(), "] contains no element centroid");
    substitute(elements, {}, 0.0, /*initial=*/true);
  }

  // Conditions that hold nothing in either part are mistakes.
  for (std::size_t k = 0; k < c_.boundary_conditions.size(); ++k) {
    bool fe_holds = false;
    for (const ConstrainedDof& cd : fe_.constrained)
      if (cd.condition == static_cast<int>(k) && fs_.node_active[static_cast<std::size_t>(cd.node)])
        fe_holds = true;
    const bool de_holds = de_ && de_bc_index_[k] >= 0;
    if (!fe_holds && !de_holds)
      throw_input("boundary condition '", c_.boundary_conditions[k].name,
                  "': selects no node of an active element and no DE");
  }
  if (!c_.probes.empty() && !coupled())
    throw_input("probes: '", c_.probes.front().name,
                "' needs an FE-DE interface, and this case has none at the start");
}

Simulation::~Simulation() = default;

double Simulation::dt_fe() const {
  return fe_active_ > 0 ? critical_time_step(fe_, fs_) : std::numeric_limits<double>::infinity();
}
double Simulation::dt_de() const {
  return de_ ? de_->critical_time_step() : std::numeric_limits<double>::infinity();
}
double Simulation::stable_step() const {
  return c_.time.safety * std::min(dt_fe(), dt_de());
}

void Simulation::start(double dt) {
  if (coupled()) start_coupled(fe_, fs_, *de_, coupling_, dt, work_);
  if (de_) de_->prepare();
}

void Simulation::step(double dt) {
  if (coupled())
    coupled_step(fe_, fs_, *de_, coupling_, dt, dt, work_);
  else if (de_)
    de_->step(dt);
  else
    fdem::step(fe_, fs_, dt);
  time_ += dt;
}

Simulation::DeArrays Simulation::current_de() const {
  DeArrays a;
  if (!de_) return a;
  const ParticleState& ps = de_->particles();
  a.reference = ps.reference;
  a.position = ps.position;
  a.velocity = ps.velocity;
  a.angular_velocity = ps.angular_velocity;
  a.radius = ps.radius;
  a.on_boundary = de_->on_boundary();
  a.orientation = ps.orientation;
  a.pairs = de_->beams().pairs;
  a.broken = de_->beams().broken;
  a.region = de_region_;
  a.template_id = de_template_;
  a.rest = beam_rest_;
  a.density = ps.mass.array() / (4.0 / 3.0 * std::numbers::pi * ps.radius.array().cube());
  return a;
}

void Simulation::install_de(const DeArrays& a, bool strict_interface) {
  install_model(a);
  install_coupling(a, strict_interface);
}

void Simulation::install_model(const DeArrays& a) {
  // The old model's budget stays in the run's books.
  if (de_) {
    const DemEnergies& e = de_->energies();
    retired_dissipated_ += e.dissipated();
    retired_external_ += e.external_work() - e.work_coupling;
    retired_coupling_ += e.work_coupling;
    retired_residual_ += de_->energy_balance_residual();
  }
  de_ = std::make_unique<DemModel>(a.reference, a.radius, a.pairs, de_params_, a.on_boundary);
  de_->set_densities(a.density);
  for (const BeamRest& r : a.rest) de_->rebond_beam(r.beam, r.x_i, r.q_i, r.x_j, r.q_j);
  beam_rest_ = a.rest;
  for (Index b = 0; b < static_cast<Index>(a.broken.size()); ++b)
    if (a.broken[static_cast<std::size_t>(b)]) de_->break_beam(b);
  de_->set_configuration(a.position, a.orientation);
  de_->set_velocities(a.velocity, a.angular_velocity);
  de_region_ = a.region;
  de_template_ = a.template_id;
  de_template_.resize(a.region.size(), -1);

  const double diag = mesh_bbox(fe_.mesh).size().norm();
  de_bc_index_.clear();
  for (const BoundarySection& b : c_.boundary_conditions) {
    const double tol = b.tolerance > 0 ? b.tolerance : 1e-9 * diag;
    std::vector<Index> parts = select_particles(b, a.reference, a.radius, tol);
    de_bc_index_.push_back(
        parts.empty() ? -1 : de_->add_boundary_condition(de_condition_of(b, std::move(parts))));
  }
}

void Simulation::install_coupling(const DeArrays& a, bool strict_interface) {
  fe_active_ = count_active(fs_);
  coupling_ = LagrangeCoupling();
  if (fe_active_ > 0) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<Index> de_elements;
    for (Index e = 0; e < fe_.num_elements(); ++e)
      if (element_region_[static_cast<std::size_t>(e)] >= 0) de_elements.push_back(e);
    // The element holding each flagged DE: the template files its DEs by element; others
    // are located among the DE region's elements.
    const std::span<const std::uint8_t> flagged = de_->on_boundary();
    std::vector<Index> holder(flagged.size(), -1);
    std::unique_ptr<ElementLocator> locator;
    for (std::size_t p = 0; p < flagged.size(); ++p) {
      if (!flagged[p]) continue;
      const Index t = p < a.template_id.size() ? a.template_id[p] : -1;
      if (t >= 0 && template_) {
        holder[p] = template_->element[static_cast<std::size_t>(t)];
        continue;
      }
      if (!locator) locator = std::make_unique<ElementLocator>(fe_.mesh, de_elements);
      holder[p] = locator->locate(a.reference.row(static_cast<Index>(p)).transpose()).element;
    }
    CouplingInterface iface =
        find_coupling_interface(fe_.mesh, adjacency_, de_elements, fs_.element_active, a.reference,
                                a.radius, flagged, strict_interface, holder);
    // The row's point between the face point (0) and the DE centre (1): see
    // docs/coupling.md, "Where a row reads the FE field".
    if (const double f = coupling_point_fraction(c_.de.coupling_point); f > 0.0)
      extrapolate_to_centres(fe_.mesh, iface, a.reference, f);
    log::info("coupling: ", iface.points.size(), " DEs on ", iface.coupling_faces, " FE faces (",
              iface.coupling_faces_without_point, " faces without a DE)");
    coupling_ = LagrangeCoupling(std::move(iface), fe_, fs_, *de_, c_.de.lever_arm);
    coupling_seconds_ += seconds_since(t0);
  }
}

EventRecord Simulation::substitute(const std::vector<Index>& new_elements,
                                   const std::vector<Index>& merged_regions, double dt,
                                   bool initial) {
  const auto t_all = std::chrono::steady_clock::now();
  EventRecord rec;
  rec.time = time_;
  bool repack = c_.remesh.coalescence == "repack" && !merged_regions.empty();
  // Parts cut from the template need no shell of their own, so any new set extends.
  const bool from_template = c_.remesh.coalescence == "extend" && c_.remesh.packing == "template";
  if (!repack && !from_template && !merged_regions.empty() &&
      !extract_boundary_shell(fe_.mesh, adjacency_, new_elements).manifold()) {
    // The merged union is packable (select_regions makes it so) but the new elements alone
    // touch themselves along an edge or at a corner: this event repacks the union.
    log::warn("substitution at t = ", time_, " s: the ", new_elements.size(),
              " new elements alone are not packable (edge or corner contacts); repacking the "
              "merged region instead (its broken beams are lost)");
    repack = true;
  }
  const std::set<Index> merged(merged_regions.begin(), merged_regions.end());

  // What to pack: the new elements, and in repack mode the merged regions' elements too.
  std::vector<Index> pack_elements = new_elements;
  if (repack)
    for (Index e = 0; e < fe_.num_elements(); ++e)
      if (merged.count(element_region_[static_cast<std::size_t>(e)])) pack_elements.push_back(e);
  std::sort(pack_elements.begin(), pack_elements.end());

  const double energy_before = fe_mechanical_energy(fe_, fs_) +
                               (de_ ? de_->energies().kinetic() + de_->energies().elastic() : 0.0);
  DeArrays old = current_de();

  auto t0 = std::chrono::steady_clock::now();
  std::optional<PackedRegion> packed;
  std::vector<Index> template_ids; // of the new DEs, with from_template
  if (from_template) {
    if (!template_) make_template();
    try {
      packed = cut_from_template(
          *template_, fe_.mesh, adjacency_, pack_elements, fe_density_,
          initial ? "de.initial_region" : "substitution", template_ids,
          [&](Index e) { return fs_.element_active[static_cast<std::size_t>(e)] != 0; });
    } catch (const std::runtime_error& e) {
      // Elements smaller than the spheres may hold none: the caller grows the region.
      if (initial) throw;
      throw RegionNotPackable(e.what());
    }
  } else
    try {
      CookConfig cook = cook_config(pack_seed_++);
      // Extending a region: the new part is bonded to it across the junction, its other
      // walls coupled. With `calibrated` (the default) the part takes the calibration's own
      // gap factor, so its bulk is the calibrated lattice; reusing the largest ε of the
      // packings so far (`coordination`: a small first region's, raised by its free walls)
      // pushed a large part's bulk to Z ≈ 8.5 and the Kalthoff events' energy jumps up to
      // 7 % (under 1.3 % calibrated). Either way a small part need not reach the target
      // coordination alone (its surface dominates): the junction bonds supply what its wall
      // layer lacks. New and repacked regions keep the coordination rule, which also refuses
      // parts too thin for the particles (with a fixed ε a one-DE-wide column of the notched
      // plate packed as unbonded rubble).
      std::function<bool(Index)> open_across;
      if (!repack && !merged.empty()) {
        if (c_.de.bond_rule == "calibrated")
          cook.bond_gap_factor = calibrated_gap_factor_;
        else if (bond_gap_factor_ > 0.0)
          cook.bond_gap_factor = bond_gap_factor_;
        // The part is packed against the old DEs: its faces towards them are open, so its
        // spheres nest into the old wall layer as inside a packing. Against a wall there, two
        // flat wall layers met; a Kalthoff element packed alone held 21 DEs at r = 0.5 mm, 32
        // packed against its neighbours, and its seams broke first: the fully DEM crack at ~70°
        // came out as a band along the notch line, along the rows of one-element parts.
        open_across = [&](Index e) {
          return merged.count(element_region_[static_cast<std::size_t>(e)]) > 0;
        };
        cook.around = junction_surroundings(old.reference, old.radius, old.region, merged, fe_.mesh,
                                            pack_elements, cook.radii.r_max());
      }
      try {
        packed = pack_region(fe_.mesh, adjacency_, pack_elements, cook, fe_density_,
                             initial ? "de.initial_region" : "substitution", open_across);
      } catch (const RuntimeError& e) {
        // The relaxation did not reach the overlap tolerance (narrow slots, sharp corners):
        // once more, a little looser and with more sweeps.
        log::info("packing: ", e.what(), "; retrying at a volume fraction ",
                  cook.volume_fraction - 0.02);
        cook.volume_fraction -= 0.02;
        cook.max_sweeps *= 2;
        packed = pack_region(fe_.mesh, adjacency_, pack_elements, cook, fe_density_,
                             initial ? "de.initial_region" : "substitution", open_across);
      }
    } catch (const std::runtime_error& e) {
      // Too thin for the particles, or a relaxation that did not converge: nothing has
      // changed yet, so the caller may grow the region and retry (with the next seed).
      if (initial) throw;
      throw RegionNotPackable(e.what());
    }
  PackedRegion& region = *packed;
  if (bond_gap_factor_ <= 0.0 || repack || merged.empty())
    bond_gap_factor_ = std::max(bond_gap_factor_, region.report.quality.gap_factor);
  for (const auto& w : region.report.warnings) log::warn(w);
  rec.seconds_packing = seconds_since(t0);
  pack_seconds_ += rec.seconds_packing;
  const Packing& pk = region.packing;
  const Index n_new = pk.num_particles();

  // Fields of the new DEs: from the FE, or in repack mode from the old DEs for those in
  // the old regions' elements.
  t0 = std::chrono::steady_clock::now();
  TransferredFields tf = transfer_from_fe(fe_, fs_, pack_elements, pk.position);
  if (repack) {
    std::vector<Index> from_de;
    for (Index p = 0; p < n_new; ++p)
      if (merged.count(
              element_region_[static_cast<std::size_t>(tf.element[static_cast<std::size_t>(p)])]))
        from_de.push_back(p);
    std::vector<Index> old_ids;
    for (Index q = 0; q < static_cast<Index>(old.region.size()); ++q)
      if (merged.count(old.region[static_cast<std::size_t>(q)])) old_ids.push_back(q);
    if (!from_de.empty() && old_ids.size() >= 4) {
      MatX3d old_ref(static_cast<Index>(old_ids.size()), 3),
          query(static_cast<Index>(from_de.size()), 3);
      Eigen::MatrixXd values(static_cast<Index>(old_ids.size()), 12);
      for (std::size_t k = 0; k < old_ids.size(); ++k) {
        const Index q = old_ids[k];
        old_ref.row(static_cast<Index>(k)) = old.reference.row(q);
        values.row(static_cast<Index>(k)) << old.position.row(q) - old.reference.row(q),
            old.velocity.row(q),
            rotation_vector_from_quat(old.orientation[static_cast<std::size_t>(q)]).transpose(),
            old.angular_velocity.row(q);
      }
      for (std::size_t k = 0; k < from_de.size(); ++k)
        query.row(static_cast<Index>(k)) = pk.position.row(from_de[k]);
      const DeInterpolator interp(old_ref);
      const Eigen::MatrixXd v = interpolate(interp.weights(query), values);
      for (std::size_t k = 0; k < from_de.size(); ++k) {
        const Index p = from_de[k];
        tf.displacement.row(p) = v.row(static_cast<Index>(k)).segment<3>(0);
        tf.velocity.row(p) = v.row(static_cast<Index>(k)).segment<3>(3);
        tf.orientation[static_cast<std::size_t>(p)] =
            quat_from_rotation_vector(v.row(static_cast<Index>(k)).segment<3>(6).transpose());
        tf.angular_velocity.row(p) = v.row(static_cast<Index>(k)).segment<3>(9);
      }
    }
  }
  rec.seconds_transfer = seconds_since(t0);

  // Momentum: the new DEs carry exactly what they replace (FE shares of the replaced
  // elements at v^{n+1}, and in repack mode the dropped DEs).
  const Eigen::VectorXd new_mass =
      region.density * 4.0 / 3.0 * std::numbers::pi * pk.radius.array().cube();
  Vec3 p_replaced = Vec3::Zero();
  const int npe = fe_.nodes_per_element;
  for (const Index e : new_elements)
    for (int a = 0; a < npe; ++a)
      p_replaced += fe_.element_node_mass[static_cast<std::size_t>(e * npe + a)] *
                    fs_.v.row(fe_.mesh.elements(e, a)).transpose();
  if (repack)
    for (Index q = 0; q < static_cast<Index>(old.region.size()); ++q)
      if (merged.count(old.region[static_cast<std::size_t>(q)]))
        p_replaced += old.density[q] * 4.0 / 3.0 * std::numbers::pi * std::pow(old.radius[q], 3) *
                      old.velocity.row(q).transpose();
  Vec3 p_new = Vec3::Zero();
  for (Index p = 0; p < n_new; ++p) p_new += new_mass[p] * tf.velocity.row(p).transpose();
  const Vec3 dv = (p_replaced - p_new) / new_mass.sum();
  for (Index p = 0; p < n_new; ++p) tf.velocity.row(p) += dv.transpose();

  // The new region id: the lowest of the merged ones, or a fresh one.
  const Index region_id = merged.empty() ? next_region_++ : *merged.begin();
  for (const Index e : pack_elements) element_region_[static_cast<std::size_t>(e)] = region_id;
  for (Index e = 0; e < fe_.num_elements(); ++e)
    if (merged.count(element_region_[static_cast<std::size_t>(e)]))
      element_region_[static_cast<std::size_t>(e)] = region_id;

  // The combined DE arrays: kept old DEs, then the new ones.
  DeArrays all;
  std::vector<Index> keep, old_to_new(static_cast<std::size_t>(old.radius.size()), -1);
  for (Index q = 0; q < old.radius.size(); ++q)
    if (!repack || !merged.count(old.region[static_cast<std::size_t>(q)])) {
      old_to_new[static_cast<std::size_t>(q)] = static_cast<Index>(keep.size());
      keep.push_back(q);
    }
  const Index n_keep = static_cast<Index>(keep.size()), n_all = n_keep + n_new;
  all.reference.resize(n_all, 3);
  all.position.resize(n_all, 3);
  all.velocity.resize(n_all, 3);
  all.angular_velocity.resize(n_all, 3);
  all.radius.resize(n_all);
  all.density.resize(n_all);
  all.on_boundary.resize(static_cast<std::size_t>(n_all));
  all.orientation.resize(static_cast<std::size_t>(n_all));
  all.region.resize(static_cast<std::size_t>(n_all));
  all.template_id.resize(static_cast<std::size_t>(n_all));
  for (Index k = 0; k < n_keep; ++k) {
    const Index q = keep[static_cast<std::size_t>(k)];
    all.reference.row(k) = old.reference.row(q);
    all.position.row(k) = old.position.row(q);
    all.velocity.row(k) = old.velocity.row(q);
    all.angular_velocity.row(k) = old.angular_velocity.row(q);
    all.radius[k] = old.radius[q];
    all.density[k] = old.density[q];
    all.on_boundary[static_cast<std::size_t>(k)] = old.on_boundary[static_cast<std::size_t>(q)];
    all.orientation[static_cast<std::size_t>(k)] = old.orientation[static_cast<std::size_t>(q)];
    const Index r = old.region[static_cast<std::size_t>(q)];
    all.region[static_cast<std::size_t>(k)] = merged.count(r) ? region_id : r;
    all.template_id[static_cast<std::size_t>(k)] = old.template_id[static_cast<std::size_t>(q)];
  }
  for (Index p = 0; p < n_new; ++p) {
    const Index k = n_keep + p;
    all.reference.row(k) = pk.position.row(p);
    all.position.row(k) = pk.position.row(p) + tf.displacement.row(p);
    all.velocity.row(k) = tf.velocity.row(p);
    all.angular_velocity.row(k) = tf.angular_velocity.row(p);
    all.radius[k] = pk.radius[p];
    all.density[k] = region.density;
    all.on_boundary[static_cast<std::size_t>(k)] = pk.on_boundary[static_cast<std::size_t>(p)];
    all.orientation[static_cast<std::size_t>(k)] = tf.orientation[static_cast<std::size_t>(p)];
    all.region[static_cast<std::size_t>(k)] = region_id;
    all.template_id[static_cast<std::size_t>(k)] =
        from_template ? template_ids[static_cast<std::size_t>(p)] : -1;
  }
  std::vector<std::array<Index, 2>> pairs;
  std::vector<std::uint8_t> broken;
  std::size_t next_rest = 0;
  for (Index b = 0; b < old.pairs.rows(); ++b) {
    const Index i = old_to_new[static_cast<std::size_t>(old.pairs(b, 0))];
    const Index j = old_to_new[static_cast<std::size_t>(old.pairs(b, 1))];
    while (next_rest < old.rest.size() && old.rest[next_rest].beam < b) ++next_rest;
    if (i < 0 || j < 0) continue;
    if (next_rest < old.rest.size() && old.rest[next_rest].beam == b) {
      BeamRest r = old.rest[next_rest];
      r.beam = static_cast<Index>(pairs.size());
      all.rest.push_back(r);
    }
    pairs.push_back({i, j});
    broken.push_back(old.broken[static_cast<std::size_t>(b)]);
  }
  for (Index b = 0; b < pk.num_bonds(); ++b) {
    pairs.push_back({n_keep + pk.pairs(b, 0), n_keep + pk.pairs(b, 1)});
    broken.push_back(0);
  }
  Index junction = 0;
  const std::size_t junction_rest_begin = all.rest.size();
  if (!repack && (from_template ? n_keep > 0 : !merged.empty())) {
    std::vector<std::array<Index, 2>> bonds;
    if (from_template) {
      // The template's own bonds between the new DEs and the old ones, those of regions met
      // only along an edge or at a corner included: the spheres of a cut reach across it,
      // and the solid is one.
      std::unordered_map<Index, Index> old_of;
      for (Index k = 0; k < n_keep; ++k)
        if (all.template_id[static_cast<std::size_t>(k)] >= 0)
          old_of.emplace(all.template_id[static_cast<std::size_t>(k)], k);
      for (Index p = 0; p < n_new; ++p) {
        const Index tp = template_ids[static_cast<std::size_t>(p)];
        for (Index q = template_->bond_offset[static_cast<std::size_t>(tp)];
             q < template_->bond_offset[static_cast<std::size_t>(tp + 1)]; ++q) {
          const auto it = old_of.find(
              template_->other_end(template_->bond_list[static_cast<std::size_t>(q)], tp));
          if (it != old_of.end()) bonds.push_back({it->second, n_keep + p});
        }
      }
      std::sort(bonds.begin(), bonds.end());
    } else {
      // Extend: bond old and new DEs across the junction (junction_bonds above). The spheres
      // facing it are the wall spheres of either side within 2 radii of a face the new
      // elements share with the region they extend.
      std::set<Index> fresh(new_elements.begin(), new_elements.end());
      std::vector<std::array<Point3, 4>> faces;
      const int npf = nodes_per_face(fe_.mesh.type);
      for (const SubsetFace& f : subset_boundary_faces(fe_.mesh, adjacency_, new_elements)) {
        if (f.outside_element < 0 || fresh.count(f.outside_element) ||
            element_region_[static_cast<std::size_t>(f.outside_element)] != region_id)
          continue;
        const std::array<Index, 4> nodes = element_face(fe_.mesh, f.element, f.local_face);
        std::array<Point3, 4> c;
        for (int a = 0; a < npf; ++a)
          c[static_cast<std::size_t>(a)] =
              fe_.mesh.nodes.row(nodes[static_cast<std::size_t>(a)]).transpose();
        faces.push_back(c);
      }
      const auto facing = [&](Index k) {
        const Point3 p = all.reference.row(k).transpose();
        for (const auto& c : faces) {
          const FaceProjection pr =
              npf == 4 ? project_onto_q4(c, p) : project_onto_t3({c[0], c[1], c[2]}, p);
          if (pr.distance <= 2.0 * all.radius[k]) return true;
        }
        return false;
      };
      // A plane is crossed by n_b l̄ / 2 isotropic beams of mean length l̄ per unit area, n_b
      // per unit volume: those of the merged region (its junction beams aside) over its
      // elements' volume, times the junction's area.
      double volume = 0.0, area = 0.0, length = 0.0;
      for (Index e = 0; e < fe_.num_elements(); ++e)
        if (element_region_[static_cast<std::size_t>(e)] == region_id)
          volume += element_volume(fe_.mesh, e);
      for (const auto& c : faces)
        area += npf == 4 ? 0.5 * (c[2] - c[0]).cross(c[3] - c[1]).norm()
                         : 0.5 * (c[1] - c[0]).cross(c[2] - c[0]).norm();
      for (const auto& pr : pairs)
        if (all.region[static_cast<std::size_t>(pr[0])] == region_id &&
            all.region[static_cast<std::size_t>(pr[1])] == region_id)
          length += (all.reference.row(pr[0]) - all.reference.row(pr[1])).norm();
      // The part was packed against the old DEs, so the new spheres that nest in may touch
      // the old second layer: every DE facing the junction is a candidate. The gap rule alone
      // still leaves the junction below the inside density (a packed box against another:
      // 64 % of a plane inside), so the target stays.
      const std::size_t target =
          volume > 0 ? static_cast<std::size_t>(std::lround(0.5 * length / volume * area)) : 0;
      std::vector<Index> old_c, new_c;
      for (Index k = 0; k < n_keep; ++k)
        if (all.region[static_cast<std::size_t>(k)] == region_id && facing(k)) old_c.push_back(k);
      for (Index p = 0; p < n_new; ++p)
        if (facing(n_keep + p)) new_c.push_back(n_keep + p);
      bonds = junction_bonds(all.reference, all.radius, old_c, new_c, target,
                             region.report.quality.gap_factor);
    }
    // The old end of a junction beam is relaxed where the FE field of the new elements
    // puts it, not at its reference: the DEs that were coupled to the replaced faces have
    // rolled on them (the lever-arm coupling leaves that mode to the beams) by up to
    // 1e-2 rad more than the FE rotates, which sits their centres 2–24 µm off the FE field
    // and, bonded at the reference, pre-strained junction beams by 5e-3–1e-2 (more than
    // the Kalthoff case's failure strain). Relaxed this way a junction beam starts with the
    // FE strain along it, as the beams inside the new part do.
    const std::map<Index, std::pair<Vec3, Quat>> relaxed = fe_relaxed_ends(
        fe_, fs_, new_elements, bonds, n_keep, all.reference, all.position, all.orientation);
    for (const auto& pr : bonds) {
      const Index i = pr[0], j = pr[1]; // i < j: the old end first (old DEs come first)
      const auto& [x_i, q_i] = relaxed.at(i);
      all.rest.push_back({static_cast<Index>(pairs.size()), x_i,
                          Vec3(all.reference.row(j).transpose()), q_i, Quat::Identity()});
      pairs.push_back(pr);
      broken.push_back(0);
      ++junction;
    }
  }
  all.pairs.resize(static_cast<Index>(pairs.size()), 2);
  for (std::size_t b = 0; b < pairs.size(); ++b)
    all.pairs.row(static_cast<Index>(b)) << pairs[b][0], pairs[b][1];
  all.broken = std::move(broken);

  // The rows of the coupling before the event, by the DEs' indices in the new arrays.
  std::vector<std::pair<Index, Vec3>> old_rows;
  for (const CouplingPoint& cp : coupling_.interface().points)
    if (const Index p = old_to_new[static_cast<std::size_t>(cp.particle)]; p >= 0)
      old_rows.emplace_back(p, cp.point);
  // The state at t^n is (u^n, v^n): removing elements changes the forces from now on, not
  // the velocities the nodes have. deactivate_elements puts v^n = v^{n−½} + ½Δt a^n with
  // the accelerations of the trimmed mesh alone (right for an FE part on its own), which
  // on the interface nodes lack both the removed elements' and the coupling's forces: the
  // rows still met before the event then missed by 0.3–1 m/s on the Kalthoff case at
  // 16.5 m/s, and the first coupled step took that out as an impulse on the DEs. Remove
  // the replaced elements, then install the new DE model and its coupling.
  const MatX3d v_at_event = fs_.v;
  deactivate_elements(fe_, fs_, new_elements);
  for (Index i = 0; i < fe_.num_nodes(); ++i)
    if (fs_.node_active[static_cast<std::size_t>(i)]) fs_.v.row(i) = v_at_event.row(i);
  const double coupling_before = coupling_seconds_;
  install_de(all, initial);
  rec.seconds_factorisation = coupling_seconds_ - coupling_before;
  std::vector<Index> junction_beams;
  for (std::size_t k = junction_rest_begin; k < all.rest.size(); ++k)
    junction_beams.push_back(all.rest[k].beam);
  bool junction_relaxed = false;
  if (c_.remesh.compatibility_correction && coupling_.num_points() > 0) {
    t0 = std::chrono::steady_clock::now();
    junction_relaxed = correct_new_des(all, n_keep, junction_beams, old_rows);
    rec.seconds_correction = seconds_since(t0);
  }
  // Without the relaxation, the new end of a junction beam is relaxed at its reference
  // moved by what the correction changed, so the beam keeps the FE strain along it: the
  // correction, which holds the old DEs, would otherwise load the junction with its whole
  // change (it raised the junction beams' mean strain 1.5–2× on the Kalthoff case). The
  // relaxation balances the junction beams with the rest instead.
  if (!junction_beams.empty() && !junction_relaxed) {
    const ParticleState& ps = de_->particles();
    for (std::size_t k = junction_rest_begin; k < all.rest.size(); ++k) {
      BeamRest& r = all.rest[k];
      const Index j = pairs[static_cast<std::size_t>(r.beam)][1];
      r.x_j =
          all.reference.row(j).transpose() + (ps.position.row(j) - all.position.row(j)).transpose();
      r.q_j = all.orientation[static_cast<std::size_t>(j)].conjugate() *
              ps.orientation[static_cast<std::size_t>(j)];
      de_->rebond_beam(r.beam, r.x_i, r.q_i, r.x_j, r.q_j);
    }
    beam_rest_ = all.rest;
  }
  if (!initial) start(dt);
  if (junction > 0) {
    double worst = 0.0, sum = 0.0;
    for (Index b = static_cast<Index>(pairs.size()) - junction;
         b < static_cast<Index>(pairs.size()); ++b) {
      const double e = de_->beam_response(b).elongation / de_->beams().section[b].length;
      worst = std::max(worst, std::abs(e));
      sum += std::abs(e);
    }
    log::info("junction beams start at axial strains up to ", worst, " (mean |strain| ",
              sum / static_cast<double>(junction), ")");
  }

  rec.elements_removed = static_cast<Index>(new_elements.size());
  rec.des_added = n_new;
  rec.beams_added = pk.num_bonds() + junction;
  const double energy_after =
      fe_mechanical_energy(fe_, fs_) + de_->energies().kinetic() + de_->energies().elastic();
  rec.energy_jump = energy_before > 0 ? (energy_after - energy_before) / energy_before : 0.0;
  if (!initial) {
    ++num_events_;
    event_times_.push_back(time_);
    worst_energy_jump_ = std::max(worst_energy_jump_, std::abs(rec.energy_jump));
  }
  log::info(initial ? "initial DE region: " : "substitution at t = ",
            initial ? "" : std::to_string(time_), initial ? "" : " s: ", new_elements.size(),
            " elements -> ", n_new, " DEs, ", rec.beams_added, " beams (", junction,
            " across the junction), merged regions ", merged_regions.size(),
            repack ? " (repacked)" : "", ", energy jump ", rec.energy_jump, ", ",
            seconds_since(t_all), " s");
  return rec;
}

bool Simulation::correct_new_des(const DeArrays& a, Index first_new,
                                 std::span<const Index> junction_beams,
                                 const std::vector<std::pair<Index, Vec3>>& old_rows) {
  const Index n = a.radius.size();
  const std::vector<Quat> identity(static_cast<std::size_t>(n), Quat::Identity());
  MatX3d u = a.position - a.reference, theta(n, 3);
  for (Index p = 0; p < n; ++p)
    theta.row(p) =
        rotation_vector_from_quat(a.orientation[static_cast<std::size_t>(p)]).transpose();
  MatX3d v = a.velocity, w = a.angular_velocity;
  const bool relax = c_.remesh.relax_new_des;
  CompatibilityInput in;
  in.reference = &a.reference;
  in.orientation0 = &identity;
  in.movable.assign(static_cast<std::size_t>(n), 0);
  for (Index p = first_new; p < n; ++p) in.movable[static_cast<std::size_t>(p)] = 1;
  BeamSet beams = de_->beams();
  if (relax) {
    // The old DEs at the junction take part: each lost the coupling force that held it (or
    // has a new row) and gained junction beams, and held where it was it met the new part
    // with unbalanced forces. On the Kalthoff case at 16.5 m/s they and the new DEs beside
    // them started at 4–6e7 m/s² (F/m; a relaxed part alone: 3e5) and rang.
    for (const Index b : junction_beams)
      for (int e = 0; e < 2; ++e) in.movable[static_cast<std::size_t>(beams.pairs(b, e))] = 1;
    std::map<Index, Vec3> before(old_rows.begin(), old_rows.end());
    for (const CouplingPoint& cp : coupling_.interface().points) {
      if (cp.particle >= first_new) continue;
      const auto it = before.find(cp.particle);
      if (it == before.end() || (it->second - cp.point).norm() > 1e-12 * a.radius[cp.particle])
        in.movable[static_cast<std::size_t>(cp.particle)] = 1;
      before.erase(cp.particle);
    }
    for (const auto& [p, point] : before) in.movable[static_cast<std::size_t>(p)] = 1;
    // ... and those up to relax_depth beams behind them: relaxed alone, the junction DEs
    // moved by µm and loaded the held DEs behind them instead (the impact block: 1.1 m/s
    // of non-affine velocity noise in the DE regions after its events, 0.5 m/s at depth 4,
    // where the fully DEM block shows 0.2 m/s and one event alone 0.5 m/s; the Kalthoff
    // case at 16.5 m/s: 91 broken beams by 30 µs, 73 at depth 4, fully DEM 38).
    for (std::int64_t h = 0; h < c_.remesh.relax_depth; ++h) {
      std::vector<std::uint8_t> grown = in.movable;
      for (Index b = 0; b < beams.size(); ++b) {
        if (beams.broken[static_cast<std::size_t>(b)]) continue;
        const Index i = beams.pairs(b, 0), j = beams.pairs(b, 1);
        if (in.movable[static_cast<std::size_t>(i)]) grown[static_cast<std::size_t>(j)] = 1;
        if (in.movable[static_cast<std::size_t>(j)]) grown[static_cast<std::size_t>(i)] = 1;
      }
      in.movable = std::move(grown);
    }
  } else {
    // Without the relaxation the junction beams keep their bonding state and take no part
    // (flagged broken in a copy).
    for (const Index b : junction_beams) beams.broken[static_cast<std::size_t>(b)] = 1;
  }
  in.beams = &beams;
  // The components a boundary condition prescribes keep their transferred values: the
  // condition holds them, so a relaxation that moved them would leave the beams strained
  // against it for good (on the reduced notched plate, 39 broken beams at the held end);
  // the other components relax (a DE on a symmetry plane slides along it).
  in.held.assign(static_cast<std::size_t>(6 * n), 0);
  for (const KinematicBC& bc : de_->boundary_conditions())
    for (const Index p : bc.particles) {
      if (!in.movable[static_cast<std::size_t>(p)]) continue;
      for (int k = 0; k < 3; ++k)
        if (bc.mode[static_cast<std::size_t>(k)] != DofMode::free)
          in.held[static_cast<std::size_t>(6 * p + k)] = 1;
      if (bc.fix_rotation)
        for (int k = 3; k < 6; ++k) in.held[static_cast<std::size_t>(6 * p + k)] = 1;
    }
  // A cluster of movable DEs that nothing holds (no coupled DE, no held dof, no beam to a
  // DE kept as it is: a fragment the crack set free, a sphere without beams) has no
  // equilibrium to find: it is left as it is. (The linear forces −K U are orthogonal to its
  // rigid motions, the actual beam forces on a cluster that has turned are not quite, and
  // the solve ran away on such clusters.)
  {
    std::vector<Index> root(static_cast<std::size_t>(n));
    std::iota(root.begin(), root.end(), Index{0});
    const auto find = [&](Index x) {
      while (root[static_cast<std::size_t>(x)] != x)
        x = root[static_cast<std::size_t>(x)] =
            root[static_cast<std::size_t>(root[static_cast<std::size_t>(x)])];
      return x;
    };
    std::vector<std::uint8_t> held_by(static_cast<std::size_t>(n), 0);
    for (const CouplingPoint& cp : coupling_.interface().points)
      held_by[static_cast<std::size_t>(cp.particle)] = 1;
    for (Index p = 0; p < n; ++p)
      for (int k = 0; k < 6; ++k)
        if (in.held[static_cast<std::size_t>(6 * p + k)]) held_by[static_cast<std::size_t>(p)] = 1;
    for (Index b = 0; b < beams.size(); ++b) {
      if (beams.broken[static_cast<std::size_t>(b)]) continue;
      const Index i = beams.pairs(b, 0), j = beams.pairs(b, 1);
      const bool mi = in.movable[static_cast<std::size_t>(i)],
                 mj = in.movable[static_cast<std::size_t>(j)];
      if (mi && mj)
        root[static_cast<std::size_t>(find(i))] = find(j);
      else if (mi)
        held_by[static_cast<std::size_t>(i)] = 1;
      else if (mj)
        held_by[static_cast<std::size_t>(j)] = 1;
    }
    std::vector<std::uint8_t> anchored(static_cast<std::size_t>(n), 0);
    for (Index p = 0; p < n; ++p)
      if (in.movable[static_cast<std::size_t>(p)] && held_by[static_cast<std::size_t>(p)])
        anchored[static_cast<std::size_t>(find(p))] = 1;
    for (Index p = 0; p < n; ++p)
      if (in.movable[static_cast<std::size_t>(p)] && !anchored[static_cast<std::size_t>(find(p))])
        in.movable[static_cast<std::size_t>(p)] = 0;
  }
  // Balanced are the forces the beams exert, junction beams (whose rest state is not the
  // reference) included; contacts are left out (the tangent has no contact stiffness: a
  // DE held by contacts alone would have nothing to balance them with). Only beams with a
  // movable end load a solved dof.
  if (relax) {
    in.residual_force = Eigen::VectorXd::Zero(6 * n);
    for (Index b = 0; b < beams.size(); ++b) {
      const Index i = beams.pairs(b, 0), j = beams.pairs(b, 1);
      if (beams.broken[static_cast<std::size_t>(b)] ||
          !(in.movable[static_cast<std::size_t>(i)] || in.movable[static_cast<std::size_t>(j)]))
        continue;
      const BeamResponse r = de_->beam_response(b);
      in.residual_force.segment<3>(6 * i) += r.force_i;
      in.residual_force.segment<3>(6 * j) -= r.force_i;
      in.residual_force.segment<3>(6 * i + 3) += r.torque_i;
      in.residual_force.segment<3>(6 * j + 3) += r.torque_j;
    }
  }
  // Each coupled DE is pinned at its row's point: its translation puts the point on the FE
  // field and its rotation is solved for, so that with the relaxation the moment of its
  // beams about the point is balanced too. Kept at the transferred rotation (as before),
  // the coupled DEs of the Kalthoff case at 16.5 m/s started with 1.6e11 rad/s² about
  // their points (6e8 pinned) and spun up to 1–4e4 rad/s within a few steps.
  in.hold_coupled_rotations = false;
  // The transferred state is the FE field, affine across each element; a random beam
  // lattice in it is stiffer than in its own equilibrium (σ_zz 1.28× the FE stress against
  // 1.07× relaxed), and left to relax dynamically it rang: on the Kalthoff case at 16.5 m/s
  // the new tip region broke 183 beams by 30 µs where the fully DEM plate breaks 35, and
  // 41 % more beams in all. Relaxed statically at the event: 96 and 2,467 (fully DEM
  // 2,161), largest energy jump 0.46 % (1.22 %).
  in.relax = relax;
  std::vector<std::pair<Vec3, Vec3>> targets;
  std::vector<Vec3> arms;
  for (const CouplingPoint& cp : coupling_.interface().points) {
    if (!in.movable[static_cast<std::size_t>(cp.particle)]) continue;
    const Vec3 d =
        c_.de.lever_arm ? Vec3(cp.point - a.reference.row(cp.particle).transpose()) : Vec3::Zero();
    Vec3 uf = Vec3::Zero(), vf = Vec3::Zero();
    for (int k = 0; k < cp.num_nodes; ++k) {
      uf += cp.shape[k] * fs_.u.row(cp.nodes[k]).transpose();
      vf += cp.shape[k] * fs_.v.row(cp.nodes[k]).transpose();
    }
    in.coupled.push_back(cp.particle);
    // A coupled DE whose face point the FE puts more than 0.3 of its radius from where the
    // transfer put it is not moved there: corrections are of small misalignments (up to
    // 0.2 radii measured), and on the reduced notched plate a part substituted beside the
    // open crack was moved whole by 1.2 radii, which loaded its junction (a 42 % energy
    // jump). Cut from the template, a part of that plate in an element the crack had
    // sheared took 0.4 r moves under half a radius of reach: a 13.8 % jump (1.0 % at 0.3).
    in.target_reach.push_back(0.3 * a.radius[cp.particle]);
    arms.push_back(d);
    targets.emplace_back(uf - theta.row(cp.particle).transpose().cross(d),
                         vf - w.row(cp.particle).transpose().cross(d));
  }
  in.pin_arm.resize(static_cast<Index>(arms.size()), 3);
  for (std::size_t k = 0; k < arms.size(); ++k)
    in.pin_arm.row(static_cast<Index>(k)) = arms[k].transpose();
  in.target_displacement.resize(static_cast<Index>(targets.size()), 3);
  in.target_velocity.resize(static_cast<Index>(targets.size()), 3);
  for (std::size_t k = 0; k < targets.size(); ++k) {
    in.target_displacement.row(static_cast<Index>(k)) = targets[k].first.transpose();
    in.target_velocity.row(static_cast<Index>(k)) = targets[k].second.transpose();
  }
  if (in.coupled.empty()) return false; // no new DE is coupled: nothing to put on a face
  CompatibilityResult r = correct_compatibility(in, u, theta, v, w);
  if (!r.solved) {
    // Pinned DEs bonded to nothing but other pinned ones can turn together about the line
    // through their points at no cost (two bonded only to each other: a mechanism, and the
    // solve runs away; the reduced notched plate's thin column). Those keep their rotations.
    std::vector<std::uint8_t> is_coupled(static_cast<std::size_t>(n), 0),
        has_free(static_cast<std::size_t>(n), 0);
    for (const Index p : in.coupled) is_coupled[static_cast<std::size_t>(p)] = 1;
    const auto free_de = [&](Index p) {
      return in.movable[static_cast<std::size_t>(p)] && !is_coupled[static_cast<std::size_t>(p)];
    };
    for (Index b = 0; b < beams.size(); ++b) {
      if (beams.broken[static_cast<std::size_t>(b)]) continue;
      const Index i = beams.pairs(b, 0), j = beams.pairs(b, 1);
      if (free_de(j)) has_free[static_cast<std::size_t>(i)] = 1;
      if (free_de(i)) has_free[static_cast<std::size_t>(j)] = 1;
    }
    for (const Index p : in.coupled) in.pinned.push_back(has_free[static_cast<std::size_t>(p)]);
    r = correct_compatibility(in, u, theta, v, w);
    if (!r.solved) {
      log::warn("compatibility correction with the coupled DEs pinned failed (", r.failure,
                "); holding their rotations");
      in.pin_arm.resize(0, 3);
      in.pinned.clear();
      in.hold_coupled_rotations = true;
      r = correct_compatibility(in, u, theta, v, w);
    }
  }
  if (!r.solved) {
    log::warn("compatibility correction skipped: ", r.failure);
    return false;
  }
  std::vector<Quat> q(static_cast<std::size_t>(n));
  for (Index p = 0; p < n; ++p)
    q[static_cast<std::size_t>(p)] = quat_from_rotation_vector(theta.row(p).transpose());
  de_->set_configuration(a.reference + u, q);
  de_->set_velocities(v, w);
  if (r.left_free > 0)
    log::warn("compatibility correction: ", r.left_free,
              " coupled DEs would move by more than 0.3 of their radius onto their FE faces; "
              "solved for like the free ones instead");
  log::info("compatibility correction: ", in.coupled.size(), " coupled DEs moved by up to ",
            r.max_coupled_change, " m, the others by up to ", r.max_change, " m");
  return relax;
}

EventRecord Simulation::substitute_now(std::span<const Index> elements, double dt) {
  const bool extend = c_.remesh.coalescence != "repack";
  SelectionRule rule;
  rule.grow_layers = static_cast<int>(c_.remesh.grow_layers);
  rule.new_part_manifold = extend;
  const std::vector<RegionPlan> plans =
      select_regions(fe_.mesh, adjacency_, elements, fs_.element_active, element_region_, rule);
  if (plans.size() != 1)
    throw_input("substitute_now: the ", elements.size(), " elements form ", plans.size(),
                " regions (allowed: one)");
  const RegionPlan& plan = plans.front();
  const std::vector<std::vector<Index>> pieces =
      extend && !plan.merged_regions.empty()
          ? extend_pieces(fe_.mesh, adjacency_, plan.new_elements)
          : std::vector<std::vector<Index>>{plan.new_elements};
  // The pieces as one record: counts and timings add up, the energy jump is the worst.
  EventRecord all = substitute(pieces.front(), plan.merged_regions, dt, false);
  for (std::size_t k = 1; k < pieces.size(); ++k) {
    const Index region = element_region_[static_cast<std::size_t>(pieces.front().front())];
    const EventRecord r = substitute(pieces[k], {region}, dt, false);
    all.elements_removed += r.elements_removed;
    all.des_added += r.des_added;
    all.beams_added += r.beams_added;
    all.seconds_packing += r.seconds_packing;
    all.seconds_transfer += r.seconds_transfer;
    all.seconds_correction += r.seconds_correction;
    all.seconds_factorisation += r.seconds_factorisation;
    if (std::abs(r.energy_jump) > std::abs(all.energy_jump)) all.energy_jump = r.energy_jump;
  }
  return all;
}

std::vector<EventRecord> Simulation::remesh_if_needed(double dt) {
  std::vector<EventRecord> out;
  if (!criterion_ || fe_active_ == 0) return out;
  for (int round = 0; round < 16 && num_events_ < c_.remesh.max_events; ++round) {
    const std::vector<Index> seeds = criterion_->elements_meeting(fe_, fs_);
    if (seeds.empty()) break;
    // A region thinner than the particles cannot be packed: grow it by one layer at a time
    // (elements smaller than the DEs, at a notch for instance).
    constexpr int kMaxExtraLayers = 4;
    const bool extend = c_.remesh.coalescence != "repack";
    for (int extra = 0;; ++extra) {
      SelectionRule rule;
      rule.grow_layers = static_cast<int>(c_.remesh.grow_layers) + extra;
      rule.new_part_manifold = extend;
      const std::vector<RegionPlan> plans =
          select_regions(fe_.mesh, adjacency_, seeds, fs_.element_active, element_region_, rule);
      if (plans.empty()) return out;
      const RegionPlan& plan = plans.front();
      const std::vector<std::vector<Index>> pieces =
          extend && !plan.merged_regions.empty()
              ? extend_pieces(fe_.mesh, adjacency_, plan.new_elements)
              : std::vector<std::vector<Index>>{plan.new_elements};
      try {
        out.push_back(substitute(pieces.front(), plan.merged_regions, dt, false));
        // The other pieces extend the region just made; one that cannot be packed waits for
        // the next round (the state has changed, so this plan cannot be grown and retried).
        for (std::size_t k = 1; k < pieces.size(); ++k) {
          const Index region = element_region_[static_cast<std::size_t>(pieces.front().front())];
          try {
            out.push_back(substitute(pieces[k], {region}, dt, false));
          } catch (const RegionNotPackable& e) {
            log::info("piece of ", pieces[k].size(), " elements not packable (", e.what(),
                      "); left to the next round");
            break;
          }
        }
        break;
      } catch (const RegionNotPackable& e) {
        if (extra == kMaxExtraLayers)
          throw_runtime("substitution at t = ", time_, " s: the region of ",
                        plans.front().new_elements.size(),
                        " elements cannot be packed even grown by ", extra, " layers: ", e.what());
        log::info("region of ", plans.front().new_elements.size(), " elements not packable (",
                  e.what(), "); growing it by one layer");
      }
    }
    if (fe_active_ == 0) break;
  }
  return out;
}

EnergyBudget Simulation::budget() const {
  EnergyBudget b;
  if (fe_active_ > 0 || num_events_ > 0 || !de_) {
    b.kinetic += fs_.energy.kinetic;
    b.elastic += fs_.energy.strain;
    b.external += fs_.energy.external_work - work_.fe;
    b.residual -= fs_.energy.balance_residual();
  }
  b.dissipated = retired_dissipated_;
  b.external += retired_external_;
  b.coupling = retired_coupling_ + work_.fe;
  b.residual += retired_residual_;
  if (de_) {
    const DemEnergies& e = de_->energies();
    b.kinetic += e.kinetic();
    b.elastic += e.elastic();
    b.dissipated += e.dissipated();
    b.external += e.external_work() - e.work_coupling;
    b.coupling += e.work_coupling;
    b.residual += de_->energy_balance_residual();
  }
  return b;
}

namespace {

// The displacement of the material point X* of a coupled DE (its centre's displacement
// plus the rotation of its lever arm d = X* − X) and the FE displacement at X*.
Vec3 de_point_displacement(const DemModel& de, const CouplingPoint& cp) {
  const ParticleState& ps = de.particles();
  const Vec3 x0 = ps.reference.row(cp.particle).transpose();
  const Vec3 d = cp.point - x0;
  return ps.position.row(cp.particle).transpose() - x0 +
         ps.orientation[static_cast<std::size_t>(cp.particle)] * d - d;
}

Vec3 fe_point_displacement(const FemState& fs, const CouplingPoint& cp) {
  Vec3 u = Vec3::Zero();
  for (int a = 0; a < cp.num_nodes; ++a) u += cp.shape[a] * fs.u.row(cp.nodes[a]).transpose();
  return u;
}

} // namespace

HistoryRow Simulation::history_row() const {
  HistoryRow row;
  row.time = time_;
  const EnergyBudget b = budget();
  row.energy_kinetic = b.kinetic;
  row.energy_elastic = b.elastic;
  row.energy_dissipated = b.dissipated;
  row.work_external = b.external;
  for (std::size_t k = 0; k < c_.boundary_conditions.size(); ++k) {
    Vec3 r = Vec3::Zero();
    if (fe_active_ > 0 && k < fs_.reaction.size()) r += fs_.reaction[k];
    if (de_ && de_bc_index_[k] >= 0) r += de_->reaction(de_bc_index_[k]);
    row.reaction.emplace_back(c_.boundary_conditions[k].name, r);
  }
  row.series.emplace_back("work_coupling", std::vector<double>{b.coupling});
  row.series.emplace_back("energy_residual", std::vector<double>{b.residual});
  row.series.emplace_back(
      "fe_de_counts",
      std::vector<double>{static_cast<double>(fe_active_),
                          de_ ? static_cast<double>(de_->num_particles()) : 0.0,
                          de_ ? static_cast<double>(de_->num_broken_beams()) : 0.0});
  // Largest |u_FE(X*) − u_DE(X*)| over the coupled DEs, and the largest |u_FE(X*)|.
  double gap = 0.0, scale = 0.0;
  if (coupled())
    for (const CouplingPoint& cp : coupling_.interface().points) {
      const Vec3 uf = fe_point_displacement(fs_, cp);
      gap = std::max(gap, (uf - de_point_displacement(*de_, cp)).norm());
      scale = std::max(scale, uf.norm());
    }
  row.series.emplace_back("interface_gap", std::vector<double>{gap, scale});
  for (const ProbeSection& p : c_.probes) {
    // The coupled DE whose face point X* is nearest the probe: the paper's virtual points
    // X*_m (DE side) and X*_M (FE side) of Figure 15 are the same material point seen
    // from both sides.
    Vec3 uf = Vec3::Zero(), ud = Vec3::Zero();
    if (coupled() && coupling_.num_points() > 0) {
      const auto& pts = coupling_.interface().points;
      std::size_t best = 0;
      for (std::size_t k = 1; k < pts.size(); ++k)
        if ((pts[k].point - vec(p.point)).norm() < (pts[best].point - vec(p.point)).norm())
          best = k;
      uf = fe_point_displacement(fs_, pts[best]);
      ud = de_point_displacement(*de_, pts[best]);
    }
    row.series.emplace_back(p.name + "_fe", std::vector<double>{uf.x(), uf.y(), uf.z()});
    row.series.emplace_back(p.name + "_de", std::vector<double>{ud.x(), ud.y(), ud.z()});
  }
  return row;
}

FrameData Simulation::frame() const {
  FrameData f;
  f.time = time_;
  f.fe_type = fe_.mesh.type;
  if (fe_active_ > 0) {
    const int npe = fe_.nodes_per_element;
    std::vector<Index> compact(static_cast<std::size_t>(fe_.num_nodes()), -1);
    std::vector<Index> nodes;
    for (Index e = 0; e < fe_.num_elements(); ++e)
      if (fs_.element_active[static_cast<std::size_t>(e)])
        for (int a = 0; a < npe; ++a) {
          const Index i = fe_.mesh.elements(e, a);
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
      f.fe_nodes.row(static_cast<Index>(k)) = fe_.mesh.nodes.row(nodes[k]);
      f.fe_displacement.row(static_cast<Index>(k)) = fs_.u.row(nodes[k]);
    }
    const Eigen::VectorXd strain = element_max_principal_strain(fe_, fs_);
    f.fe_elements.resize(fe_active_, npe);
    f.fe_max_principal_strain.resize(fe_active_);
    Index row = 0;
    for (Index e = 0; e < fe_.num_elements(); ++e) {
      if (!fs_.element_active[static_cast<std::size_t>(e)]) continue;
      for (int a = 0; a < npe; ++a)
        f.fe_elements(row, a) = compact[static_cast<std::size_t>(fe_.mesh.elements(e, a))];
      f.fe_max_principal_strain[row] = strain[e];
      ++row;
    }
  }
  if (de_) {
    const ParticleState& ps = de_->particles();
    f.de_position = ps.position;
    f.de_radius = ps.radius;
    f.de_velocity = ps.velocity;
    f.de_rotation.resize(ps.size(), 4);
    for (Index p = 0; p < ps.size(); ++p) {
      const Quat& q = ps.orientation[static_cast<std::size_t>(p)];
      f.de_rotation.row(p) << q.w(), q.x(), q.y(), q.z();
    }
    f.de_coupled.assign(static_cast<std::size_t>(ps.size()), 0);
    for (const CouplingPoint& c : coupling_.interface().points)
      f.de_coupled[static_cast<std::size_t>(c.particle)] = 1;
    const BeamSet& beams = de_->beams();
    f.beam_pairs = beams.pairs;
    f.beam_broken = beams.broken;
    f.beam_axial_strain.resize(beams.size());
    for (Index b = 0; b < beams.size(); ++b) {
      const double l =
          (ps.position.row(beams.pairs(b, 1)) - ps.position.row(beams.pairs(b, 0))).norm();
      const double l0 = beams.section[static_cast<std::size_t>(b)].length;
      f.beam_axial_strain[b] = (l - l0) / l0;
    }
  }
  return f;
}

} // namespace fdem
