#include "solver/model/coupled_model.hpp"

#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "shared/util/scoped_timer.hpp"
#include "solver/common/state_archive.hpp"
#include "solver/fem/central_difference.hpp"
#include "solver/fem/deactivation.hpp"
#include "solver/fem/element_locator.hpp"
#include "solver/fem/fem_checkpoint.hpp"

#include <algorithm>
#include <limits>
#include <numbers>
#include <optional>
#include <unordered_map>

namespace fdem {

namespace {

Index count_active(const FemState& s) {
  return static_cast<Index>(std::count(s.element_active.begin(), s.element_active.end(), 1));
}

} // namespace

CoupledModel::CoupledModel(FemModel fe, DemParameters de_parameters,
                           DeConditionFactory de_conditions, CouplingSettings coupling)
    : fe_(std::move(fe)), de_params_(std::move(de_parameters)),
      de_conditions_(std::move(de_conditions)), coupling_settings_(coupling) {
  fs_ = make_state(fe_);
  adjacency_ = build_face_adjacency(fe_.mesh);
  element_region_.assign(static_cast<std::size_t>(fe_.num_elements()), -1);
  fe_active_ = count_active(fs_);
}

CoupledModel::~CoupledModel() = default;

double CoupledModel::dt_fe() const {
  return fe_active_ > 0 ? critical_time_step(fe_, fs_) : std::numeric_limits<double>::infinity();
}

double CoupledModel::dt_de() const {
  if (!de_) return std::numeric_limits<double>::infinity();
  if (dt_de_from_ >= 0) {
    dt_de_ = std::min(dt_de_, de_->critical_time_step(dt_de_from_));
    dt_de_from_ = -1;
  }
  return dt_de_;
}

void CoupledModel::start(double dt) {
  if (coupled()) start_coupled(fe_, fs_, *de_, coupling_, dt, work_);
  if (de_) de_->prepare();
  for (Impactor& imp : impactors_) imp.force = force_on_impactor(imp);
}

void CoupledModel::step(double dt) {
  // The impactors drift first: the parts' forces at t^{n+1} read where they are then.
  for (Impactor& imp : impactors_) imp.predict(dt);
  if (coupled())
    coupled_step(fe_, fs_, *de_, coupling_, dt, dt, work_);
  else if (de_)
    de_->step(dt);
  else
    fdem::step(fe_, fs_, dt);
  // Each part's forces at t^{n+1} were its last evaluation: the impactor takes their opposite.
  for (Impactor& imp : impactors_) {
    imp.force = (fe_active_ > 0 ? imp.from_fe : Vec3(Vec3::Zero())) +
                (de_ ? imp.from_de : Vec3(Vec3::Zero()));
    imp.correct();
  }
  time_ += dt;
}

void CoupledModel::add_impactor(Impactor imp) {
  const std::string what = "impactor '" + imp.name + "'";
  if (!(imp.axis.norm() > 0.0) || !imp.axis.allFinite())
    throw_input(what, ": axis must be a non-zero vector");
  imp.axis.normalize();
  if (imp.shape != Impactor::Shape::half_space && !(imp.radius > 0.0))
    throw_input(what, ": radius ", imp.radius, " m (allowed > 0)");
  if (!imp.imposed && !(imp.mass > 0.0))
    throw_input(what, ": mass ", imp.mass, " kg (allowed > 0, or motion: imposed)");
  if (!(imp.kappa > 0.0 && imp.kappa <= 1.0))
    throw_input(what, ": kappa ", imp.kappa, " (allowed (0, 1])");
  if (!imp.position.allFinite() || !imp.velocity.allFinite())
    throw_input(what, ": position and velocity must be finite");
  Vec3 n;
  for (Index i = 0; i < fe_.num_nodes(); ++i) {
    if (!fs_.node_active[static_cast<std::size_t>(i)]) continue;
    const Vec3 x = (fe_.mesh.nodes.row(i) + fs_.u.row(i)).transpose();
    if (imp.gap(x, n) < 0.0)
      throw_input(what, ": starts inside the body (FE node ", i, " at (", x.transpose(), ") is ",
                  -imp.gap(x, n), " m inside it); move it clear of the body");
  }
  if (de_)
    for (Index p = 0; p < de_->num_particles(); ++p) {
      const Vec3 x = de_->particles().position.row(p).transpose();
      if (imp.gap(x, n) < de_->particles().radius[p])
        throw_input(what, ": starts inside the body (DE ", p, " at (", x.transpose(),
                    ") overlaps it); move it clear of the body");
    }
  impactors_.push_back(std::move(imp));
  install_state_forces();
}

// Each part asks the impactors for its contact forces at every force evaluation.
void CoupledModel::install_state_forces() {
  if (impactors_.empty()) return;
  fe_.state_force = [this](const FemState& st, MatX3d& f_ext) {
    for (Impactor& imp : impactors_) imp.from_fe.setZero();
    for (Index i = 0; i < fe_.num_nodes(); ++i) {
      if (!st.node_active[static_cast<std::size_t>(i)]) continue;
      const Vec3 x = (fe_.mesh.nodes.row(i) + st.u.row(i)).transpose();
      for (Impactor& imp : impactors_) {
        const Vec3 f = imp.contact_force(x, 0.0, st.mass[i]);
        f_ext.row(i) += f.transpose();
        imp.from_fe -= f;
      }
    }
  };
  if (de_)
    de_->set_state_force(
        [this](const ParticleState& ps, std::vector<Index>& particles, std::vector<Vec3>& forces) {
          for (Impactor& imp : impactors_) imp.from_de.setZero();
          for (Index p = 0; p < ps.position.rows(); ++p) {
            Vec3 f = Vec3::Zero();
            for (Impactor& imp : impactors_) {
              const Vec3 fi =
                  imp.contact_force(ps.position.row(p).transpose(), ps.radius[p], ps.mass[p]);
              f += fi;
              imp.from_de -= fi;
            }
            if (f.squaredNorm() > 0.0) {
              particles.push_back(p);
              forces.push_back(f);
            }
          }
        });
}

// The same forces the parts receive, from the state as it is, summed as the parts' own
// evaluations sum them (from_fe + from_de): for start(), where a part may not have
// evaluated its forces in this state (a resumed run), with the same bits the step gets.
Vec3 CoupledModel::force_on_impactor(const Impactor& imp) const {
  Vec3 fe = Vec3::Zero(), de = Vec3::Zero();
  if (fe_active_ > 0)
    for (Index i = 0; i < fe_.num_nodes(); ++i) {
      if (!fs_.node_active[static_cast<std::size_t>(i)]) continue;
      const Vec3 x = (fe_.mesh.nodes.row(i) + fs_.u.row(i)).transpose();
      fe -= imp.contact_force(x, 0.0, fs_.mass[i]);
    }
  if (de_) {
    const ParticleState& ps = de_->particles();
    for (Index p = 0; p < ps.position.rows(); ++p)
      de -= imp.contact_force(ps.position.row(p).transpose(), ps.radius[p], ps.mass[p]);
  }
  return fe + de;
}

DeSet CoupledModel::de_set() const {
  DeSet a;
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

namespace {

// ½ Σ m v² + ½ u·f_int over the active nodes, with the internal forces the state holds.
double fe_energy_of(const FemModel& fe, const FemState& fs) {
  double e = 0.0;
  for (Index i = 0; i < fe.num_nodes(); ++i)
    if (fs.node_active[static_cast<std::size_t>(i)])
      e += 0.5 * fs.mass[i] * fs.v.row(i).squaredNorm() + 0.5 * fs.u.row(i).dot(fs.f_int.row(i));
  return e;
}

} // namespace

double CoupledModel::fe_mechanical_energy() {
  compute_internal_force(fe_, fs_);
  return fe_energy_of(fe_, fs_);
}

double CoupledModel::mechanical_energy_now() const {
  double e = fe_energy_of(fe_, fs_);
  if (de_) e += de_->energies().kinetic() + de_->energies().elastic();
  return e;
}

EnergyBudget CoupledModel::budget() const {
  EnergyBudget b;
  if (fe_active_ > 0 || replacements_ > 0 || !de_) {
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

double CoupledModel::replace(std::span<const Index> removed, std::vector<Index> element_region,
                             const DeSet& des, Index first_new, bool initial) {
  if (element_region.size() != element_region_.size())
    throw_input("model update: a region map of ", element_region.size(), " elements for ",
                element_region_.size());
  if (first_new < 0 || first_new > des.size())
    throw_input("model update: first new DE ", first_new, " of ", des.size(), " (allowed 0 to ",
                des.size(), ")");
  // DEs added by an earlier update whose step was not asked for yet are examined in the
  // model that holds them.
  (void)dt_de();
  // The state at tⁿ is (uⁿ, vⁿ): removing elements changes the forces from now on, not the
  // velocities the nodes have. deactivate_elements puts vⁿ = v^{n−½} + ½Δt aⁿ with the
  // accelerations of the trimmed mesh alone (right for an FE part on its own), which on
  // the interface nodes lack both the removed elements' and the coupling's forces; the
  // first coupled step would take that miss out as an impulse on the DEs
  // (docs/remeshing.md, "Events start from the state they replace").
  const MatX3d v_at_event = fs_.v;
  deactivate_elements(fe_, fs_, removed);
  for (Index i = 0; i < fe_.num_nodes(); ++i)
    if (fs_.node_active[static_cast<std::size_t>(i)]) fs_.v.row(i) = v_at_event.row(i);
  element_region_ = std::move(element_region);
  const double before = coupling_seconds_;
  install_de(des);
  install_coupling(des, /*strict_interface=*/initial);
  dt_de_from_ = first_new < des.size() ? first_new : -1;
  if (!initial) ++replacements_;
  return coupling_seconds_ - before;
}

void CoupledModel::set_de_state(const MatX3d& position, const std::vector<Quat>& orientation,
                                const MatX3d& velocity, const MatX3d& angular_velocity) {
  de_->set_configuration(position, orientation);
  de_->set_velocities(velocity, angular_velocity);
}

void CoupledModel::rebond_beams(std::span<const BeamRest> rests) {
  for (const BeamRest& r : rests) {
    de_->rebond_beam(r.beam, r.x_i, r.q_i, r.x_j, r.q_j);
    const auto it = std::lower_bound(beam_rest_.begin(), beam_rest_.end(), r.beam,
                                     [](const BeamRest& a, Index b) { return a.beam < b; });
    if (it != beam_rest_.end() && it->beam == r.beam)
      *it = r;
    else
      beam_rest_.insert(it, r);
  }
}

void CoupledModel::use_template_elements(std::span<const Index> element_of_template_de) {
  template_element_ = element_of_template_de;
}

void CoupledModel::install_de(const DeSet& a) {
  // The old model's budget stays in the run's books.
  if (de_) {
    const DemEnergies& e = de_->energies();
    retired_dissipated_ += e.dissipated();
    retired_external_ += e.external_work() - e.work_coupling;
    retired_coupling_ += e.work_coupling;
    retired_residual_ += de_->energy_balance_residual();
  }
  const std::unique_ptr<DemModel> previous = std::move(de_);
  de_ = std::make_unique<DemModel>(a.reference, a.radius, a.pairs, de_params_, a.on_boundary,
                                   previous.get());
  de_->set_densities(a.density);
  de_->set_time(time_);
  for (const BeamRest& r : a.rest) de_->rebond_beam(r.beam, r.x_i, r.q_i, r.x_j, r.q_j);
  beam_rest_ = a.rest;
  for (Index b = 0; b < static_cast<Index>(a.broken.size()); ++b)
    if (a.broken[static_cast<std::size_t>(b)]) de_->break_beam(b);
  de_->set_configuration(a.position, a.orientation);
  de_->set_velocities(a.velocity, a.angular_velocity);
  // An event that only adds DEs searches contacts around them alone.
  if (previous) de_->continue_contact_candidates(*previous);
  de_region_ = a.region;
  de_template_ = a.template_id;
  de_bc_index_.clear();
  for (std::optional<KinematicBC>& bc : de_conditions_(a.reference, a.radius))
    de_bc_index_.push_back(bc ? de_->add_boundary_condition(std::move(*bc)) : -1);
  install_de_loads(a);
  install_state_forces();
}

namespace {

// Whether the DE centred at x with radius r stands for `face`: at most 1.5 r behind its
// plane (DEs at a free surface sit about one radius inside it) or a tolerance in front, and
// within r of its outline in the plane.
bool de_at_face(const LoadedFace& face, const MatX3d& nodes, const Vec3& x, double r, double tol) {
  const double depth = (face.centroid - x).dot(face.normal);
  if (depth < -tol || depth > 1.5 * r + tol) return false;
  for (int a = 0; a < face.num_nodes; ++a) {
    const Vec3 p = nodes.row(face.nodes[static_cast<std::size_t>(a)]).transpose();
    const Vec3 q =
        nodes.row(face.nodes[static_cast<std::size_t>((a + 1) % face.num_nodes)]).transpose();
    const Vec3 edge = q - p;
    // Positive inside (outward-ordered nodes): the distance from the edge's line, inward.
    const double inside = edge.cross(x - p).dot(face.normal) / edge.norm();
    if (inside < -r - tol) return false;
  }
  return true;
}

// The DEs by cell of a uniform grid, to find those near a face without a pass over all.
struct DeGrid {
  Vec3 lo;
  double h = 1.0;
  std::unordered_map<std::int64_t, std::vector<Index>> cells;

  DeGrid(const MatX3d& x, double cell) : h(cell) {
    lo = x.rows() > 0 ? Vec3(x.colwise().minCoeff().transpose()) : Vec3::Zero();
    for (Index p = 0; p < x.rows(); ++p) cells[key(cell_of(x.row(p).transpose()))].push_back(p);
  }
  Eigen::Array3i cell_of(const Vec3& y) const { return ((y - lo) / h).array().floor().cast<int>(); }
  static std::int64_t key(const Eigen::Array3i& c) {
    return (static_cast<std::int64_t>(c.x()) * 2097152 + c.y()) * 2097152 + c.z();
  }
  // The DEs in the cells that a ball of radius `reach` about `c` overlaps, ascending.
  std::vector<Index> near(const Vec3& c, double reach) const {
    const Eigen::Array3i a = cell_of(c - Vec3::Constant(reach));
    const Eigen::Array3i b = cell_of(c + Vec3::Constant(reach));
    std::vector<Index> out;
    for (int i = a.x(); i <= b.x(); ++i)
      for (int j = a.y(); j <= b.y(); ++j)
        for (int k = a.z(); k <= b.z(); ++k)
          if (const auto it = cells.find(key(Eigen::Array3i(i, j, k))); it != cells.end())
            out.insert(out.end(), it->second.begin(), it->second.end());
    std::sort(out.begin(), out.end());
    return out;
  }
};

} // namespace

void CoupledModel::install_de_loads(const DeSet& a) {
  de_load_index_.assign(fe_.surface_loads.size(), -1);
  const Index n = a.reference.rows();
  if (fe_.body_acceleration.squaredNorm() > 0.0) {
    LoadBC body;
    body.name = "body_force";
    for (Index p = 0; p < n; ++p) {
      body.particles.push_back(p);
      body.forces.push_back(de_->particles().mass[p] * fe_.body_acceleration);
    }
    de_->add_load(std::move(body));
  }
  const double tol =
      1e-9 * (fe_.mesh.nodes.colwise().maxCoeff() - fe_.mesh.nodes.colwise().minCoeff()).norm();
  const double r_max = n > 0 ? a.radius.maxCoeff() : 0.0;
  std::optional<DeGrid> grid;
  for (std::size_t k = 0; k < fe_.surface_loads.size(); ++k) {
    const SurfaceLoad& load = fe_.surface_loads[k];
    // Each substituted face's resultant, shared among the DEs at it by r² (the area a DE
    // stands for), so the load's resultant is the same before and after the event.
    std::vector<Vec3> force(static_cast<std::size_t>(n), Vec3::Zero());
    std::vector<std::uint8_t> loaded(static_cast<std::size_t>(n), 0);
    Index orphans = 0;
    Vec3 lost = Vec3::Zero();
    for (const LoadedFace& face : load.faces) {
      if (fs_.element_active[static_cast<std::size_t>(face.element)]) continue;
      if (!grid) grid.emplace(a.reference, std::max(2.5 * r_max, 1e-12));
      // A DE at the face lies within r of its outline and 1.5 r behind it.
      double face_radius = 0.0;
      for (int c = 0; c < face.num_nodes; ++c)
        face_radius = std::max(
            face_radius, (fe_.mesh.nodes.row(face.nodes[static_cast<std::size_t>(c)]).transpose() -
                          face.centroid)
                             .norm());
      const double reach = face_radius + 2.5 * r_max + tol;
      std::vector<Index> at;
      double weight = 0.0;
      for (const Index p : grid->near(face.centroid, reach)) {
        const Vec3 x = a.reference.row(p).transpose();
        if ((x - face.centroid).norm() > reach) continue;
        if (!de_at_face(face, fe_.mesh.nodes, x, a.radius[p], tol)) continue;
        at.push_back(p);
        weight += a.radius[p] * a.radius[p];
      }
      if (at.empty()) {
        ++orphans;
        lost += face.resultant;
        continue;
      }
      for (const Index p : at) {
        force[static_cast<std::size_t>(p)] += (a.radius[p] * a.radius[p] / weight) * face.resultant;
        loaded[static_cast<std::size_t>(p)] = 1;
      }
    }
    if (orphans > 0)
      log::warn("load '", load.name, "': ", orphans,
                " substituted faces have no DE at them; their share of the load (", lost.norm(),
                " N at scale 1) is no longer applied");
    LoadBC de_load;
    de_load.name = load.name;
    de_load.scale = load.scale;
    for (Index p = 0; p < n; ++p)
      if (loaded[static_cast<std::size_t>(p)]) {
        de_load.particles.push_back(p);
        de_load.forces.push_back(force[static_cast<std::size_t>(p)]);
      }
    if (!de_load.particles.empty()) de_load_index_[k] = de_->add_load(std::move(de_load));
  }
}

Vec3 CoupledModel::load_resultant(std::size_t k) const {
  const SurfaceLoad& load = fe_.surface_loads[k];
  const double s = load.scale.value(time_);
  Vec3 r = load.resultant_if(
      [&](const LoadedFace& f) { return fs_.element_active[static_cast<std::size_t>(f.element)]; });
  if (de_ && k < de_load_index_.size() && de_load_index_[k] >= 0)
    for (const Vec3& f : de_->loads()[static_cast<std::size_t>(de_load_index_[k])].forces) r += f;
  return s * r;
}

void CoupledModel::install_coupling(const DeSet& a, bool strict_interface) {
  fe_active_ = count_active(fs_);
  coupling_ = LagrangeCoupling();
  if (fe_active_ == 0) return;
  ScopedTimer timer(coupling_seconds_);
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
    if (t >= 0 && !template_element_.empty()) {
      holder[p] = template_element_[static_cast<std::size_t>(t)];
      continue;
    }
    if (!locator) locator = std::make_unique<ElementLocator>(fe_.mesh, de_elements);
    holder[p] = locator->locate(a.reference.row(static_cast<Index>(p)).transpose()).element;
  }
  CouplingInterface iface =
      find_coupling_interface(fe_.mesh, adjacency_, de_elements, fs_.element_active, a.reference,
                              a.radius, flagged, strict_interface, holder);
  if (coupling_settings_.point_fraction > 0.0)
    extrapolate_to_centres(fe_.mesh, iface, a.reference, coupling_settings_.point_fraction);
  log::info("coupling: ", iface.points.size(), " DEs on ", iface.coupling_faces, " FE faces (",
            iface.coupling_faces_without_point, " faces without a DE)");
  coupling_ = LagrangeCoupling(std::move(iface), fe_, fs_, *de_, coupling_settings_.lever_arm);
}

void CoupledModel::save_state(StateArchive& a) const {
  const std::string p = "sim/";
  a.put_scalar(p + "time", time_);
  for (std::size_t k = 0; k < impactors_.size(); ++k) {
    const Impactor& imp = impactors_[k];
    const std::string q = p + "impactors/" + std::to_string(k) + "/";
    const std::vector<double> v{imp.position.x(), imp.position.y(), imp.position.z(),
                                imp.velocity.x(), imp.velocity.y(), imp.velocity.z(),
                                imp.force.x(),    imp.force.y(),    imp.force.z(),
                                imp.dt,           imp.last_step};
    a.put(q + "state", std::span<const double>(v));
  }
  fdem::save_state(fs_, a, p + "fe/");
  a.put(p + "element_region", std::span<const std::int64_t>(element_region_));
  a.put_scalar(p + "work_fe", work_.fe);
  const std::vector<double> retired{retired_dissipated_, retired_external_, retired_coupling_,
                                    retired_residual_};
  a.put(p + "retired", std::span<const double>(retired));
  a.put_index(p + "replacements", replacements_);
  a.put_scalar(p + "coupling_seconds", coupling_seconds_);
  a.put_scalar(p + "dt_de", dt_de());
  a.put_index(p + "has_de", de_ ? 1 : 0);
  if (!de_) return;
  de_set().save_topology(a, p + "de/");
  de_->save_state(a, p + "de/model/");
  a.put_matrix(p + "coupling/lambda", coupling_.multipliers());
  a.put_matrix(p + "coupling/fe_force", coupling_.fe_force());
}

void CoupledModel::restore_state(const StateArchive& a) {
  const std::string p = "sim/";
  fdem::restore_state(a, p + "fe/", fs_);
  const std::vector<std::int64_t> regions = a.integers(p + "element_region");
  if (regions.size() != element_region_.size()) throw_bad_shape(p + "element_region");
  element_region_.assign(regions.begin(), regions.end());
  if (a.index(p + "has_de")) {
    const DeSet d = DeSet::restore_topology(a, p + "de/", de_params_.density);
    // A different template (another case or version) would bond these DEs to the wrong
    // spheres at the next event.
    for (const Index id : d.template_id)
      if (id < -1 || (id >= 0 && id >= static_cast<Index>(template_element_.size())))
        throw_input("checkpoint: a DE names template DE ", id, " but this case's template holds ",
                    template_element_.size(), " (the checkpoint is from another case or version)");
    install_de(d);
    de_->restore_state(a, p + "de/model/");
    // The coupling is built from the restored masses, as the saved run built it.
    install_coupling(d, /*strict_interface=*/false);
    coupling_.restore_last_forces(a.matrix<MatX3d>(p + "coupling/lambda"),
                                  a.matrix<MatX3d>(p + "coupling/fe_force"));
  } else if (de_) {
    throw_input("checkpoint: the case starts with DEs but the checkpoint has none");
  }
  fe_active_ = count_active(fs_);
  time_ = a.scalar(p + "time");
  for (std::size_t k = 0; k < impactors_.size(); ++k) {
    const std::string q = p + "impactors/" + std::to_string(k) + "/state";
    const std::vector<double> v = a.doubles(q);
    if (v.size() != 11) throw_bad_shape(q);
    Impactor& imp = impactors_[k];
    imp.position = Vec3(v[0], v[1], v[2]);
    imp.velocity = Vec3(v[3], v[4], v[5]);
    imp.force = Vec3(v[6], v[7], v[8]);
    imp.dt = v[9];
    imp.last_step = v[10];
  }
  work_.fe = a.scalar(p + "work_fe");
  const std::vector<double> retired = a.doubles(p + "retired");
  if (retired.size() != 4) throw_bad_shape(p + "retired");
  retired_dissipated_ = retired[0];
  retired_external_ = retired[1];
  retired_coupling_ = retired[2];
  retired_residual_ = retired[3];
  replacements_ = a.index(p + "replacements");
  coupling_seconds_ = a.scalar(p + "coupling_seconds");
  dt_de_ = a.scalar(p + "dt_de");
  dt_de_from_ = -1;
}

} // namespace fdem
