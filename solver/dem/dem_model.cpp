#include "solver/dem/dem_model.hpp"

#include "shared/util/error.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace fdem {

namespace {

// Fixed block size for partial sums: the blocks, not the threads, define the summation
// order, so energies are bitwise the same for any thread count. Loops shorter than two
// blocks run serially: a fork-join costs more than they do (and results do not change).
constexpr Index kBlock = 1024;

Index num_blocks(Index n) {
  return (n + kBlock - 1) / kBlock;
}

double ordered_sum(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s;
}

double sign(double v) {
  return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
}

} // namespace

double automatic_density(double total_mass, const Eigen::VectorXd& radius) {
  const double volume = 4.0 / 3.0 * std::numbers::pi * radius.array().cube().sum();
  if (!(total_mass > 0.0) || !(volume > 0.0))
    throw_input("automatic density: total mass ", total_mass, " kg and sphere volume ", volume,
                " m^3 must both be > 0");
  return total_mass / volume;
}

DemModel::DemModel(const Packing& packing, const DemParameters& parameters)
    : DemModel(packing.position, packing.radius, packing.pairs, parameters, packing.on_boundary) {}

DemModel::DemModel(const MatX3d& position, const Eigen::VectorXd& radius, const MatX2i& pairs,
                   const DemParameters& parameters, std::vector<std::uint8_t> on_boundary,
                   const DemModel* grown_from)
    : params_(parameters), on_boundary_(std::move(on_boundary)) {
  const Index n = position.rows();
  if (n < 1) throw_input("DEM model: the packing has no particles");
  if (radius.size() != n)
    throw_input("DEM model: ", radius.size(), " radii for ", n, " particles (need one each)");
  if (on_boundary_.empty()) on_boundary_.assign(n, 0);
  if (static_cast<Index>(on_boundary_.size()) != n)
    throw_input("DEM model: ", on_boundary_.size(), " on_boundary flags for ", n, " particles");
  for (Index p = 0; p < n; ++p) {
    if (!position.row(p).allFinite())
      throw_input("DEM model: particle ", p, " has a non-finite position");
    if (!(radius[p] > 0.0) || !std::isfinite(radius[p]))
      throw_input("DEM model: particle ", p, " has radius ", radius[p], " (allowed > 0)");
  }
  if (!(params_.density > 0.0) || !std::isfinite(params_.density))
    throw_input("DEM model: density ", params_.density, " kg/m^3 (allowed > 0)");
  if (!(params_.local_damping >= 0.0 && params_.local_damping < 1.0))
    throw_input("DEM model: local damping ", params_.local_damping, " (allowed in [0, 1))");
  if (!(params_.contact_skin >= 0.0) || !std::isfinite(params_.contact_skin))
    throw_input("DEM model: contact skin ", params_.contact_skin, " m (allowed >= 0)");

  state_.position = position;
  state_.reference = position;
  state_.orientation.assign(n, Quat::Identity());
  state_.velocity = MatX3d::Zero(n, 3);
  state_.angular_velocity = MatX3d::Zero(n, 3);
  state_.force = MatX3d::Zero(n, 3);
  state_.torque = MatX3d::Zero(n, 3);
  state_.radius = radius;
  state_.mass = params_.density * 4.0 / 3.0 * std::numbers::pi * radius.array().cube();
  state_.inertia = 0.4 * state_.mass.array() * radius.array().square();

  // extends() reads the pairs from beams_.
  beams_.pairs = pairs;
  const bool grown = grown_from && extends(*grown_from);
  beams_ = make_beams(position, state_.orientation, radius, pairs, params_.beam,
                      grown ? &grown_from->beams_ : nullptr);
  // Summed in beam order, a grown model's sum continues its predecessor's: the same bits
  // as a sum over beams all bonded here.
  Index b0 = 0;
  if (grown) {
    axial_stiffness_sum_ = grown_from->axial_stiffness_sum_;
    b0 = grown_from->num_beams();
  }
  for (Index b = b0; b < beams_.size(); ++b) axial_stiffness_sum_ += beams_.stiffness[b].axial;

  if (params_.contact) {
    ContactLaw& law = params_.contact_law;
    if (law.normal == ContactLaw::Normal::linear && law.stiffness == 0.0) {
      if (beams_.size() == 0) {
        // No beams to average (a small DE region bonded with a fixed gap factor): the
        // axial stiffness of a beam between two spheres of the mean radius in contact.
        const double r = radius.mean();
        law.stiffness = beam_stiffness(make_beam_section(params_.beam, r, r, 2.0 * r)).axial;
      } else {
        law.stiffness = axial_stiffness_sum_ / static_cast<double>(beams_.size());
      }
    }
    contact_model_ = ContactModel(law);
  }
  skin_ = params_.contact_skin > 0.0 ? params_.contact_skin : 0.25 * radius.mean();

  rotation_.assign(n, Mat3::Identity());
  damping_force_ = MatX3d::Zero(n, 3);
  damping_torque_ = MatX3d::Zero(n, 3);
  contact_dissipative_force_ = MatX3d::Zero(n, 3);
  contact_dissipative_torque_ = MatX3d::Zero(n, 3);
  beam_out_.setZero(beams_.size(), 9);
  mask_.assign(n, 0);
}

// ---------------------------------------------------------------- boundary conditions

Index DemModel::add_boundary_condition(KinematicBC bc) {
  const Index id = static_cast<Index>(bcs_.size());
  for (Index p : bc.particles)
    if (p < 0 || p >= num_particles())
      throw_input("boundary condition '", bc.name, "': particle ", p, " out of range [0, ",
                  num_particles(), ")");
  for (Index p : bc.particles) {
    for (int c = 0; c < 3; ++c) {
      if (bc.mode[c] == DofMode::free) continue;
      if (mask_[p] & (1u << c)) {
        std::string other;
        for (const PrescribedDof& d : prescribed_)
          if (d.particle == p && d.component == c) other = bcs_[d.bc].name;
        throw_input("boundary condition '", bc.name, "': particle ", p, " component ", c,
                    " is already prescribed by '", other, "' (one condition per dof)");
      }
    }
  }
  for (Index p : bc.particles) {
    for (int c = 0; c < 3; ++c) {
      if (bc.mode[c] == DofMode::free || (mask_[p] & (1u << c))) continue; // repeated p
      mask_[p] |= static_cast<std::uint8_t>(1u << c);
      PrescribedDof d;
      d.particle = p;
      d.component = c;
      d.bc = id;
      prescribed_.push_back(d);
      damping_force_(p, c) = 0.0;
      if (!initialized_) {
        state_.velocity(p, c) = bc.mode[c] == DofMode::displacement
                                    ? bc.function[c].derivative(time_)
                                    : bc.function[c].value(time_);
      }
    }
    if (bc.fix_rotation) {
      mask_[p] |= 8u;
      damping_torque_.row(p).setZero();
      if (!initialized_) state_.angular_velocity.row(p).setZero();
    }
  }
  bcs_.push_back(std::move(bc));
  bc_reaction_.push_back(Vec3::Zero());
  bc_work_.push_back(0.0);
  return id;
}

Index DemModel::add_load(LoadBC load) {
  for (Index p : load.particles)
    if (p < 0 || p >= num_particles())
      throw_input("load '", load.name, "': particle ", p, " out of range [0, ", num_particles(),
                  ")");
  if (!load.force.allFinite() || !load.torque.allFinite())
    throw_input("load '", load.name, "': force and torque must be finite");
  if (!load.forces.empty() && load.forces.size() != load.particles.size())
    throw_input("load '", load.name, "': ", load.forces.size(), " forces for ",
                load.particles.size(), " particles");
  for (const Vec3& f : load.forces)
    if (!f.allFinite()) throw_input("load '", load.name, "': forces must be finite");
  loads_.push_back(std::move(load));
  // The load enters the force at the current time only from the next evaluation on.
  if (initialized_) compute_forces();
  return static_cast<Index>(loads_.size()) - 1;
}

void DemModel::set_state_force(StateForce f) {
  state_force_ = std::move(f);
  state_force_particles_.clear();
  state_forces_.clear();
  if (initialized_) compute_forces();
}

// ---------------------------------------------------------------- velocity fields

void DemModel::change_velocities(const std::vector<Index>& set,
                                 const std::function<void()>& change) {
  for (Index p : set)
    if (p < 0 || p >= num_particles())
      throw_input("setting velocities: particle ", p, " out of range [0, ", num_particles(), ")");
  // Once running, a velocity reset is an external intervention: its kinetic energy counts
  // as boundary work so the balance still closes.
  auto kinetic = [&] {
    double k = 0.0;
    for (Index p : set)
      k += 0.5 * state_.mass[p] * state_.velocity.row(p).squaredNorm() +
           0.5 * state_.inertia[p] * state_.angular_velocity.row(p).squaredNorm();
    return k;
  };
  const double before = initialized_ ? kinetic() : 0.0;
  change();
  if (initialized_) energies_.work_boundary += kinetic() - before;
}

void DemModel::set_velocity(const std::vector<Index>& set, const Vec3& v) {
  set_velocity_field(set, [&](const Vec3&) { return v; });
}

void DemModel::set_angular_velocity(const std::vector<Index>& set, const Vec3& omega) {
  change_velocities(set, [&] {
    for (Index p : set) state_.angular_velocity.row(p) = omega.transpose();
  });
}

void DemModel::set_rigid_velocity(const std::vector<Index>& set, const Vec3& v0, const Vec3& omega,
                                  const Vec3& centre) {
  set_velocity_field(set, [&](const Vec3& x) { return Vec3(v0 + omega.cross(x - centre)); });
  set_angular_velocity(set, omega);
}

void DemModel::set_velocity_field(const std::vector<Index>& set,
                                  const std::function<Vec3(const Vec3& x)>& field) {
  std::vector<Vec3> values;
  values.reserve(set.size());
  for (Index p : set) {
    if (p < 0 || p >= num_particles())
      throw_input("setting velocities: particle ", p, " out of range [0, ", num_particles(), ")");
    values.push_back(field(state_.position.row(p).transpose()));
    if (!values.back().allFinite())
      throw_input("setting velocities: non-finite velocity for particle ", p);
  }
  change_velocities(set, [&] {
    for (std::size_t k = 0; k < set.size(); ++k)
      state_.velocity.row(set[k]) = values[k].transpose();
  });
}

void DemModel::set_time(double t) {
  if (steps_ > 0) throw_runtime("set_time: the DEM model has already taken ", steps_, " steps");
  if (!std::isfinite(t)) throw_input("set_time: time ", t, " is not finite");
  time_ = t;
  initialized_ = false;
}

void DemModel::set_densities(const Eigen::VectorXd& density) {
  if (steps_ > 0)
    throw_runtime("set_densities: the DEM model has already taken ", steps_, " steps");
  if (density.size() != num_particles())
    throw_input("set_densities: ", density.size(), " densities for ", num_particles(),
                " particles");
  for (Index p = 0; p < num_particles(); ++p)
    if (!(density[p] > 0.0) || !std::isfinite(density[p]))
      throw_input("set_densities: particle ", p, " has density ", density[p], " (allowed > 0)");
  state_.mass = density.array() * 4.0 / 3.0 * std::numbers::pi * state_.radius.array().cube();
  state_.inertia = 0.4 * state_.mass.array() * state_.radius.array().square();
  initialized_ = false;
}

void DemModel::set_velocities(const MatX3d& velocity, const MatX3d& angular_velocity) {
  if (velocity.rows() != num_particles() || angular_velocity.rows() != num_particles())
    throw_input("set_velocities: ", velocity.rows(), " velocities and ", angular_velocity.rows(),
                " angular velocities for ", num_particles(), " particles");
  if (!velocity.allFinite() || !angular_velocity.allFinite())
    throw_input("set_velocities: non-finite velocity");
  change_velocities(select_all(num_particles()), [&] {
    state_.velocity = velocity;
    state_.angular_velocity = angular_velocity;
  });
}

void DemModel::set_configuration(const MatX3d& position, const std::vector<Quat>& orientation) {
  if (steps_ > 0)
    throw_runtime("set_configuration: the DEM model has already taken ", steps_, " steps");
  if (position.rows() != num_particles() ||
      static_cast<Index>(orientation.size()) != num_particles())
    throw_input("set_configuration: ", position.rows(), " positions and ", orientation.size(),
                " orientations for ", num_particles(), " particles");
  for (Index p = 0; p < num_particles(); ++p)
    if (!position.row(p).allFinite() || !orientation[p].coeffs().allFinite() ||
        !(orientation[p].norm() > 0.0))
      throw_input("set_configuration: particle ", p, " has a non-finite position or orientation");
  state_.position = position;
  for (Index p = 0; p < num_particles(); ++p) state_.orientation[p] = orientation[p].normalized();
  update_rotation_matrices();
  initialized_ = false; // forces and the energy baseline follow the new configuration
}

void DemModel::rebond_beam(Index b, const Vec3& x_i, const Quat& q_i, const Vec3& x_j,
                           const Quat& q_j) {
  if (steps_ > 0) throw_runtime("rebond_beam: the DEM model has already taken ", steps_, " steps");
  if (b < 0 || b >= num_beams()) throw_input("rebond_beam: beam ", b, " out of range");
  if (!x_i.allFinite() || !x_j.allFinite() || !q_i.coeffs().allFinite() ||
      !q_j.coeffs().allFinite() || !(q_i.norm() > 0.0) || !(q_j.norm() > 0.0))
    throw_input("rebond_beam: beam ", b, " has a non-finite relaxed configuration");
  const Index i = beams_.pairs(b, 0), j = beams_.pairs(b, 1);
  fdem::rebond_beam(beams_, b, x_i, q_i.normalized(), state_.radius[i], x_j, q_j.normalized(),
                    state_.radius[j], params_.beam);
  initialized_ = false;
}

void DemModel::break_beam(Index b) {
  if (b < 0 || b >= num_beams()) throw_input("break_beam: beam ", b, " out of range");
  if (beams_.broken[b]) return;
  const BeamResponse r = beam_response(b);
  if (initialized_) energies_.dissipated_breakage += r.energy;
  beams_.broken[b] = 1;
  beams_.contact_distance[b] =
      std::min(beams_.contact_distance[b], beams_.section[b].length + r.elongation);
  ++num_broken_;
  if (initialized_) compute_forces();
}

// ---------------------------------------------------------------- forces

void DemModel::update_rotation_matrices() {
  const Index n = num_particles();
#pragma omp parallel for schedule(static) if (n >= 2 * kBlock)
  for (Index p = 0; p < n; ++p) rotation_[p] = state_.orientation[p].toRotationMatrix();
}

template <FailureCriterion::Kind kind>
void DemModel::beam_pass() {
  const Index nb = beams_.size();
  const Index nblk = num_blocks(nb);
  block_a_.assign(nblk, 0.0);
  block_b_.assign(nblk, 0.0);
  block_count_.assign(nblk, 0);
  const FailureCriterion failure = params_.failure;
#pragma omp parallel for schedule(static) if (nblk > 1)
  for (Index blk = 0; blk < nblk; ++blk) {
    double elastic = 0.0, released = 0.0;
    Index broke = 0;
    const Index end = std::min(nb, (blk + 1) * kBlock);
    for (Index b = blk * kBlock; b < end; ++b) {
      auto out = beam_out_.row(b);
      if (beams_.broken[b]) {
        out.setZero();
        continue;
      }
      const Index i = beams_.pairs(b, 0), j = beams_.pairs(b, 1);
      const Mat3& r_i = rotation_[i];
      const Mat3& r_j = rotation_[j];
      const BeamEnds& e = beams_.ends[b];
      const Vec3 d = (state_.position.row(j) - state_.position.row(i)).transpose();
      const BeamStiffness& k = beams_.stiffness[b];
      const BeamResponse r =
          beam_response_world<double>(k, d, Vec3(r_i * e.axis_i), Vec3(r_i * e.perp_i),
                                      Vec3(r_j * e.axis_j), Vec3(r_j * e.perp_j));
      if constexpr (kind != FailureCriterion::Kind::none) {
        // l_μ from the stiffness record the kernel has just read (the section holds the
        // same value): the section is only loaded where the criterion needs it.
        BeamLoad load;
        load.axial_strain = r.elongation / k.length;
        load.axial_force = r.axial_force;
        if constexpr (kind == FailureCriterion::Kind::beam_stress) {
          const BeamSection& s = beams_.section[b];
          load.moment_i = r.moment_i.norm();
          load.moment_j = r.moment_j.norm();
          load.torsion = std::abs(r.twist_moment);
          load.area = s.area;
          load.inertia = s.inertia;
          load.radius = s.radius;
        }
        if (failure.breaks(load)) {
          beams_.broken[b] = 1;
          beams_.contact_distance[b] =
              std::min(beams_.contact_distance[b], k.length + r.elongation);
          // The energy the beam takes with it: what it held at t^{n+1}, plus the half step
          // of work Δt/2 (f·v) its force would have done in the second kick. This keeps
          // the balance exact to O(Δt²) however many beams break (the force drops within
          // one step; counting only the held energy leaves an O(Δt) gap per breakage).
          const double power =
              r.force_i.dot((state_.velocity.row(i) - state_.velocity.row(j)).transpose()) +
              r.torque_i.dot(state_.angular_velocity.row(i).transpose()) +
              r.torque_j.dot(state_.angular_velocity.row(j).transpose());
          released += r.energy + 0.5 * current_dt_ * power;
          ++broke;
          out.setZero();
          continue;
        }
      }
      elastic += r.energy;
      out.template segment<3>(0) = r.force_i.transpose();
      out.template segment<3>(3) = r.torque_i.transpose();
      out.template segment<3>(6) = r.torque_j.transpose();
    }
    block_a_[blk] = elastic;
    block_b_[blk] = released;
    block_count_[blk] = broke;
  }
  energies_.beam_elastic = ordered_sum(block_a_);
  energies_.dissipated_breakage += ordered_sum(block_b_);
  for (Index c : block_count_) num_broken_ += c;
}

void DemModel::gather_beams() {
  const Index n = num_particles();
#pragma omp parallel for schedule(static) if (n >= 2 * kBlock)
  for (Index p = 0; p < n; ++p) {
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    for (Index k = beams_.incidence_offset[p]; k < beams_.incidence_offset[p + 1]; ++k) {
      const Index e = beams_.incidence[k], b = e >> 1;
      if (e & 1) {
        f -= beam_out_.row(b).segment<3>(0).transpose();
        t += beam_out_.row(b).segment<3>(6).transpose();
      } else {
        f += beam_out_.row(b).segment<3>(0).transpose();
        t += beam_out_.row(b).segment<3>(3).transpose();
      }
    }
    state_.force.row(p) = f.transpose();
    state_.torque.row(p) = t.transpose();
  }
}

void DemModel::contact_pass() {
  const Index n = num_particles();
  // The list's own skin: one continued from an earlier model keeps the skin it was built
  // with (continue_contact_candidates).
  if (max_displacement_since_build(state_.position, candidates_) > 0.5 * candidates_.skin)
    find_contact_candidates(state_.position, state_.radius, skin_, beams_.pairs,
                            beams_.incidence_offset, beams_.incidence, candidates_);
  const Index nk = candidates_.size();
  // Only touching pairs write a row; the gather below reads the flag, not a row of zeros,
  // which halves the memory this pass moves (most candidates are bonded neighbours).
  // Skipping the zeros leaves every sum bitwise as it was: x + 0 = x, and a sum that
  // starts at +0 never becomes −0.
  contact_out_.resize(nk, 12);
  contact_touching_.resize(static_cast<std::size_t>(nk));
  const Index nblk = num_blocks(nk);
  block_a_.assign(nblk, 0.0);
  block_count_.assign(nblk, 0);
#pragma omp parallel for schedule(static) if (nblk > 1)
  for (Index blk = 0; blk < nblk; ++blk) {
    double energy = 0.0;
    Index touching = 0;
    const Index end = std::min(nk, (blk + 1) * kBlock);
    for (Index k = blk * kBlock; k < end; ++k) {
      const Index b = candidates_.beam[k];
      const Index i = candidates_.first[k], j = candidates_.second[k];
      contact_touching_[static_cast<std::size_t>(k)] = 0;
      if (b >= 0 && !beams_.broken[b]) continue;
      const double touch =
          b >= 0 ? beams_.contact_distance[b] : state_.radius[i] + state_.radius[j];
      if ((state_.position.row(j) - state_.position.row(i)).squaredNorm() >= touch * touch)
        continue;
      contact_touching_[static_cast<std::size_t>(k)] = 1;
      auto out = contact_out_.row(k);
      ContactPairInput in;
      in.x_i = state_.position.row(i).transpose();
      in.x_j = state_.position.row(j).transpose();
      in.v_i = state_.velocity.row(i).transpose();
      in.v_j = state_.velocity.row(j).transpose();
      in.w_i = state_.angular_velocity.row(i).transpose();
      in.w_j = state_.angular_velocity.row(j).transpose();
      in.r_i = state_.radius[i];
      in.r_j = state_.radius[j];
      in.m_i = state_.mass[i];
      in.m_j = state_.mass[j];
      in.inertia_i = state_.inertia[i];
      in.inertia_j = state_.inertia[j];
      in.touch_distance = touch;
      in.dt = current_dt_;
      const ContactPairResult res = contact_model_.pair(in);
      out.segment<3>(0) = res.force_i.transpose();
      out.segment<3>(3) = res.dissipative_force_i.transpose();
      out.segment<3>(6) = res.torque_i.transpose();
      out.segment<3>(9) = res.torque_j.transpose();
      energy += res.energy;
      touching += res.touching ? 1 : 0;
    }
    block_a_[blk] = energy;
    block_count_[blk] = touching;
  }
  energies_.contact_elastic = ordered_sum(block_a_);
  num_contacts_ = 0;
  for (Index c : block_count_) num_contacts_ += c;

#pragma omp parallel for schedule(static) if (n >= 2 * kBlock)
  for (Index p = 0; p < n; ++p) {
    Vec3 f = Vec3::Zero(), fd = Vec3::Zero(), t = Vec3::Zero();
    for (Index q = candidates_.offset[p]; q < candidates_.offset[p + 1]; ++q) {
      const Index e = candidates_.entry[q], k = e >> 1;
      if (!contact_touching_[static_cast<std::size_t>(k)]) continue;
      const auto row = contact_out_.row(k);
      if (e & 1) {
        f -= row.segment<3>(0).transpose();
        fd -= row.segment<3>(3).transpose();
        t += row.segment<3>(9).transpose();
      } else {
        f += row.segment<3>(0).transpose();
        fd += row.segment<3>(3).transpose();
        t += row.segment<3>(6).transpose();
      }
    }
    state_.force.row(p) += f.transpose();
    state_.torque.row(p) += t.transpose();
    contact_dissipative_force_.row(p) = fd.transpose();
    contact_dissipative_torque_.row(p) = t.transpose();
  }
}

void DemModel::compute_forces() {
  switch (params_.failure.kind()) {
  case FailureCriterion::Kind::none:
    beam_pass<FailureCriterion::Kind::none>();
    break;
  case FailureCriterion::Kind::axial_strain:
    beam_pass<FailureCriterion::Kind::axial_strain>();
    break;
  case FailureCriterion::Kind::beam_stress:
    beam_pass<FailureCriterion::Kind::beam_stress>();
    break;
  }
  gather_beams();
  if (params_.contact) {
    contact_pass();
  } else {
    energies_.contact_elastic = 0.0;
    num_contacts_ = 0;
  }
  for (const LoadBC& load : loads_) {
    const double s = load.scale.value(time_);
    for (std::size_t k = 0; k < load.particles.size(); ++k) {
      const Index p = load.particles[k];
      state_.force.row(p) += s * load.force_on(k).transpose();
      state_.torque.row(p) += s * load.torque.transpose();
    }
  }
  if (state_force_) {
    state_force_particles_.clear();
    state_forces_.clear();
    state_force_(state_, state_force_particles_, state_forces_);
    for (std::size_t k = 0; k < state_force_particles_.size(); ++k)
      state_.force.row(state_force_particles_[k]) += state_forces_[k].transpose();
  }
}

bool DemModel::extends(const DemModel& previous) const {
  const Index n0 = previous.num_particles(), m0 = previous.beams_.pairs.rows();
  const Index n = state_.reference.rows(), m = beams_.pairs.rows();
  const BeamMaterial &a = params_.beam, &b = previous.params_.beam;
  if (n0 > n || m0 > m || a.young != b.young || a.poisson != b.poisson ||
      a.radius_ratio != b.radius_ratio)
    return false;
  if (state_.reference.topRows(n0) != previous.state_.reference ||
      state_.radius.head(n0) != previous.state_.radius ||
      beams_.pairs.topRows(m0) != previous.beams_.pairs)
    return false;
  for (Index k = m0; k < m; ++k)
    if (beams_.pairs(k, 1) < n0) return false;
  return true;
}

void DemModel::continue_contact_candidates(const DemModel& previous) {
  const Index n0 = previous.num_particles();
  if (!params_.contact || !previous.params_.contact || steps_ > 0 ||
      previous.candidates_.position_at_build.rows() != n0 || !extends(previous))
    return;
  extend_contact_candidates(state_.position, state_.radius, n0, beams_.pairs,
                            beams_.incidence_offset, beams_.incidence, previous.candidates_,
                            candidates_);
}

// ---------------------------------------------------------------- integration

void DemModel::initialize() {
  current_dt_ = 0.0; // forces at t0 have not acted yet
  for (const PrescribedDof& d : prescribed_) {
    const KinematicBC& bc = bcs_[d.bc];
    state_.velocity(d.particle, d.component) = bc.mode[d.component] == DofMode::displacement
                                                   ? bc.function[d.component].derivative(time_)
                                                   : bc.function[d.component].value(time_);
  }
  for (Index p = 0; p < num_particles(); ++p)
    if (mask_[p] & 8u) state_.angular_velocity.row(p).setZero();
  update_rotation_matrices();
  compute_forces();
  const double alpha = params_.local_damping;
  double kinetic_t = 0.0, kinetic_r = 0.0;
  for (Index p = 0; p < num_particles(); ++p) {
    for (int c = 0; c < 3; ++c) {
      const bool free = !(mask_[p] & (1u << c));
      damping_force_(p, c) =
          free ? -alpha * std::abs(state_.force(p, c)) * sign(state_.velocity(p, c)) : 0.0;
      damping_torque_(p, c) = !(mask_[p] & 8u) ? -alpha * std::abs(state_.torque(p, c)) *
                                                     sign(state_.angular_velocity(p, c))
                                               : 0.0;
    }
    kinetic_t += 0.5 * state_.mass[p] * state_.velocity.row(p).squaredNorm();
    kinetic_r += 0.5 * state_.inertia[p] * state_.angular_velocity.row(p).squaredNorm();
  }
  energies_.kinetic_translational = kinetic_t;
  energies_.kinetic_rotational = kinetic_r;
  total_at_start_ = energies_.total();
  input_scale_ = energies_.kinetic() + energies_.elastic();
  initialized_ = true;
}

void DemModel::apply_prescribed_half(double dt) {
  const double h = 0.5 * dt;
  double contact_dissipation = 0.0;
  for (PrescribedDof& d : prescribed_) {
    const Index p = d.particle;
    const int c = d.component;
    const KinematicBC& bc = bcs_[d.bc];
    const double v_start = state_.velocity(p, c);
    double v_half;
    if (bc.mode[c] == DofMode::displacement) {
      const double x_new = state_.reference(p, c) + bc.function[c].value(time_ + dt);
      v_half = (x_new - state_.position(p, c)) / dt;
      state_.position(p, c) = x_new;
    } else {
      v_half = bc.function[c].value(time_ + h);
      state_.position(p, c) += dt * v_half;
    }
    state_.velocity(p, c) = v_half;
    d.v_start = v_start;
    d.pending = -0.5 * state_.mass[p] * v_start * v_start - h * v_half * state_.force(p, c);
    contact_dissipation -= h * v_half * contact_dissipative_force_(p, c);
  }
  energies_.dissipated_contact += contact_dissipation;
}

void DemModel::finish_prescribed(double dt, double& kinetic_prescribed,
                                 double& contact_dissipation) {
  const double h = 0.5 * dt;
  for (Vec3& r : bc_reaction_) r.setZero();
  for (PrescribedDof& d : prescribed_) {
    const Index p = d.particle;
    const int c = d.component;
    const KinematicBC& bc = bcs_[d.bc];
    const double m = state_.mass[p];
    const double v_half = state_.velocity(p, c), f = state_.force(p, c);
    contact_dissipation -= h * v_half * contact_dissipative_force_(p, c);
    const double v_end = bc.mode[c] == DofMode::displacement ? bc.function[c].derivative(time_)
                                                             : bc.function[c].value(time_);
    const double work = 0.5 * m * v_end * v_end + d.pending - h * v_half * f;
    bc_work_[d.bc] += work;
    energies_.work_boundary += work;
    bc_reaction_[d.bc][c] += m * (v_end - d.v_start) / dt - f;
    state_.velocity(p, c) = v_end;
    kinetic_prescribed += 0.5 * m * v_end * v_end;
  }
}

double DemModel::load_power_half(double t, double half_dt) const {
  double w = 0.0;
  for (const LoadBC& load : loads_) {
    const double s = load.scale.value(t);
    for (std::size_t k = 0; k < load.particles.size(); ++k) {
      const Index p = load.particles[k];
      w += half_dt * s *
           (load.force_on(k).dot(state_.velocity.row(p).transpose()) +
            load.torque.dot(state_.angular_velocity.row(p).transpose()));
    }
  }
  for (std::size_t k = 0; k < state_force_particles_.size(); ++k)
    w += half_dt * state_forces_[k].dot(state_.velocity.row(state_force_particles_[k]).transpose());
  return w;
}

namespace {

// q ← exp(θ)·q needs the quaternion of θ = Δt ω, which is tiny in practice: below 1e-3 rad
// the series of cos(a/2) and sin(a/2)/a through a⁴ are exact in double precision (the next
// terms are < 3e-23), and avoid a sin and a cos per particle and step.
inline Quat rotation_increment(const Vec3& theta) {
  const double a2 = theta.squaredNorm();
  if (a2 < 1e-6) {
    const double c = 1.0 - a2 / 8.0 + a2 * a2 / 384.0;
    const double s = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0;
    return Quat(c, s * theta.x(), s * theta.y(), s * theta.z());
  }
  return quat_from_rotation_vector(theta);
}

} // namespace

template <bool kDamped, bool kContact>
void DemModel::first_half(double dt) {
  const double h = 0.5 * dt;
  const Index n = num_particles();
  const Index nblk = num_blocks(n);
  block_a_.assign(nblk, 0.0);
  block_b_.assign(nblk, 0.0);
#pragma omp parallel for schedule(static) if (nblk > 1)
  for (Index blk = 0; blk < nblk; ++blk) {
    double damping = 0.0, contact = 0.0;
    const Index end = std::min(n, (blk + 1) * kBlock);
    for (Index p = blk * kBlock; p < end; ++p) {
      const unsigned mask = mask_[p];
      const double inv_m = 1.0 / state_.mass[p];
      for (int c = 0; c < 3; ++c) {
        if (mask & (1u << c)) continue;
        double f = state_.force(p, c);
        if constexpr (kDamped) f += damping_force_(p, c);
        const double v = state_.velocity(p, c) + h * inv_m * f;
        state_.velocity(p, c) = v;
        state_.position(p, c) += dt * v;
        if constexpr (kDamped) damping -= h * v * damping_force_(p, c);
        if constexpr (kContact) contact -= h * v * contact_dissipative_force_(p, c);
      }
      if (mask & 8u) {
        state_.angular_velocity.row(p).setZero();
      } else {
        Vec3 t = state_.torque.row(p).transpose();
        if constexpr (kDamped) t += damping_torque_.row(p).transpose();
        const Vec3 w = state_.angular_velocity.row(p).transpose() + h / state_.inertia[p] * t;
        state_.angular_velocity.row(p) = w.transpose();
        Quat& q = state_.orientation[p];
        q = rotation_increment(dt * w) * q;
        q.normalize();
        if constexpr (kDamped) damping -= h * w.dot(damping_torque_.row(p).transpose());
        if constexpr (kContact)
          contact -= h * w.dot(contact_dissipative_torque_.row(p).transpose());
      }
      rotation_[p] = state_.orientation[p].toRotationMatrix();
    }
    block_a_[blk] = damping;
    block_b_[blk] = contact;
  }
}

template <bool kDamped, bool kContact>
void DemModel::second_half(double dt) {
  const double h = 0.5 * dt;
  const double alpha = params_.local_damping;
  const Index n = num_particles();
  const Index nblk = num_blocks(n);
  block_a_.assign(nblk, 0.0);
  block_b_.assign(nblk, 0.0);
  block_c_.assign(2 * nblk, 0.0);
#pragma omp parallel for schedule(static) if (nblk > 1)
  for (Index blk = 0; blk < nblk; ++blk) {
    double damping = 0.0, contact = 0.0, kinetic_t = 0.0, kinetic_r = 0.0;
    const Index end = std::min(n, (blk + 1) * kBlock);
    for (Index p = blk * kBlock; p < end; ++p) {
      const unsigned mask = mask_[p];
      const double m = state_.mass[p], inv_m = 1.0 / m;
      for (int c = 0; c < 3; ++c) {
        if (mask & (1u << c)) continue;
        const double v = state_.velocity(p, c);
        double f = state_.force(p, c);
        if constexpr (kDamped) {
          const double fd = -alpha * std::abs(f) * sign(v);
          damping_force_(p, c) = fd;
          damping -= h * v * fd;
          f += fd;
        }
        if constexpr (kContact) contact -= h * v * contact_dissipative_force_(p, c);
        const double v_end = v + h * inv_m * f;
        state_.velocity(p, c) = v_end;
        kinetic_t += 0.5 * m * v_end * v_end;
      }
      if (!(mask & 8u)) {
        const double inertia = state_.inertia[p], inv_i = 1.0 / inertia;
        for (int c = 0; c < 3; ++c) {
          const double w = state_.angular_velocity(p, c);
          double t = state_.torque(p, c);
          if constexpr (kDamped) {
            const double td = -alpha * std::abs(t) * sign(w);
            damping_torque_(p, c) = td;
            damping -= h * w * td;
            t += td;
          }
          if constexpr (kContact) contact -= h * w * contact_dissipative_torque_(p, c);
          const double w_end = w + h * inv_i * t;
          state_.angular_velocity(p, c) = w_end;
          kinetic_r += 0.5 * inertia * w_end * w_end;
        }
      }
    }
    block_a_[blk] = damping;
    block_b_[blk] = contact;
    block_c_[2 * blk] = kinetic_t;
    block_c_[2 * blk + 1] = kinetic_r;
  }
}

void DemModel::prepare() {
  if (!initialized_) initialize();
}

void DemModel::step(double dt) {
  begin_step(dt);
  end_step();
}

void DemModel::begin_step(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw_input("DEM step: time step ", dt, " s (allowed > 0)");
  if (!initialized_) initialize();
  const double h = 0.5 * dt;
  const double alpha = params_.local_damping;
  current_dt_ = dt;

  // (3)–(5): first half kick and drift of the free dofs, with the first half of the
  // dissipated work (dissipative forces at t^n, velocities v^{n+½}).
  const bool damped = alpha > 0.0, contact = params_.contact;
  if (damped && contact)
    first_half<true, true>(dt);
  else if (damped)
    first_half<true, false>(dt);
  else if (contact)
    first_half<false, true>(dt);
  else
    first_half<false, false>(dt);
  energies_.dissipated_damping += ordered_sum(block_a_);
  energies_.dissipated_contact += ordered_sum(block_b_);
  apply_prescribed_half(dt);
  energies_.work_loads += load_power_half(time_, h);
  energies_.work_coupling += coupling_power_half(h);
  coupling_particles_.clear();
  coupling_forces_.clear();
  coupling_torques_.clear();

  // (6): forces at t^{n+1}.
  time_ += dt;
  compute_forces();
  energies_.work_loads += load_power_half(time_, h);
  in_step_ = true;
}

void DemModel::add_coupling_force(Index p, const Vec3& f, const Vec3& torque) {
  if (p < 0 || p >= num_particles())
    throw_input("DEM coupling force on particle ", p, " (allowed 0 to ", num_particles() - 1, ")");
  state_.force.row(p) += f.transpose();
  state_.torque.row(p) += torque.transpose();
  coupling_particles_.push_back(p);
  coupling_forces_.push_back(f);
  coupling_torques_.push_back(torque);
  // The second half of this step's trapezoidal work (v is v^{n+½} inside a step; at the
  // start no half step has been taken yet and the first half comes next).
  if (in_step_)
    energies_.work_coupling += 0.5 * current_dt_ *
                               (f.dot(state_.velocity.row(p).transpose()) +
                                torque.dot(state_.angular_velocity.row(p).transpose()));
}

double DemModel::coupling_power_half(double h) const {
  double w = 0.0;
  for (std::size_t k = 0; k < coupling_particles_.size(); ++k) {
    const Index p = coupling_particles_[k];
    w += h * (coupling_forces_[k].dot(state_.velocity.row(p).transpose()) +
              coupling_torques_[k].dot(state_.angular_velocity.row(p).transpose()));
  }
  return w;
}

void DemModel::end_step() {
  if (!in_step_) throw_runtime("DEM end_step() without begin_step()");
  in_step_ = false;
  const double dt = current_dt_;
  const double h = 0.5 * dt;
  const double alpha = params_.local_damping;
  const Index nblk = num_blocks(num_particles());
  const bool damped = alpha > 0.0, contact = params_.contact;

  // (7): second half kick of the free dofs, local damping from f^{n+1} and v^{n+½}.
  if (damped && contact)
    second_half<true, true>(dt);
  else if (damped)
    second_half<true, false>(dt);
  else if (contact)
    second_half<false, true>(dt);
  else
    second_half<false, false>(dt);
  energies_.dissipated_damping += ordered_sum(block_a_);
  double contact_dissipation = ordered_sum(block_b_);
  double kinetic_t = 0.0, kinetic_r = 0.0;
  for (Index blk = 0; blk < nblk; ++blk) {
    kinetic_t += block_c_[2 * blk];
    kinetic_r += block_c_[2 * blk + 1];
  }
  finish_prescribed(dt, kinetic_t, contact_dissipation);
  energies_.dissipated_contact += contact_dissipation;
  energies_.kinetic_translational = kinetic_t;
  energies_.kinetic_rotational = kinetic_r;
  ++steps_;

  // Stability: the mechanical energy of a stable run is bounded by what was put in, plus
  // the Δt²|f|²/(8m) a load can give a particle within one step without doing work yet
  // (the central difference's kinetic-energy offset); an unstable mode outgrows any bound.
  double load_offset = 0.0;
  for (const LoadBC& load : loads_) {
    const double s = load.scale.value(time_);
    for (std::size_t k = 0; k < load.particles.size(); ++k) {
      const Index p = load.particles[k];
      load_offset += 0.5 * h * h * s * s *
                     (load.force_on(k).squaredNorm() / state_.mass[p] +
                      load.torque.squaredNorm() / state_.inertia[p]);
    }
  }
  for (std::size_t k = 0; k < state_force_particles_.size(); ++k)
    load_offset +=
        0.5 * h * h * state_forces_[k].squaredNorm() / state_.mass[state_force_particles_[k]];
  for (std::size_t k = 0; k < coupling_particles_.size(); ++k) {
    const Index p = coupling_particles_[k];
    load_offset += 0.5 * h * h *
                   (coupling_forces_[k].squaredNorm() / state_.mass[p] +
                    coupling_torques_[k].squaredNorm() / state_.inertia[p]);
  }
  const double mechanical = energies_.kinetic() + energies_.elastic();
  const double supplied = input_scale_ + std::abs(energies_.work_loads) +
                          std::abs(energies_.work_boundary) + std::abs(energies_.work_coupling) +
                          load_offset;
  // The absolute floor keeps round-off-sized energies (a coupled region reached by an FE
  // precursor of 1e-160 m/s while no work has been counted yet) from tripping the check.
  if (!std::isfinite(mechanical) || mechanical > 10.0 * supplied + 1e-30)
    throw_runtime("DEM integration unstable at step ", steps_, " (t = ", time_,
                  " s): mechanical energy ", mechanical, " J exceeds 10x the ", supplied,
                  " J supplied; dt = ", dt, " s, critical estimate ", critical_time_step(), " s");
}

// ---------------------------------------------------------------- diagnostics

ContactPairs DemModel::pairs_within_skin(std::span<const std::uint8_t> flagged) const {
  return find_pairs_near(state_.position, state_.radius, skin_, flagged, beams_.pairs,
                         beams_.incidence_offset, beams_.incidence);
}

ContactPairs DemModel::all_pairs_within_skin() const {
  if (candidates_.skin == skin_ &&
      max_displacement_since_build(state_.position, candidates_) <= 0.5 * skin_)
    return candidates_;
  ContactCandidates fresh;
  find_contact_candidates(state_.position, state_.radius, skin_, beams_.pairs,
                          beams_.incidence_offset, beams_.incidence, fresh);
  return fresh;
}

double DemModel::critical_time_step(Index first_new) const {
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  const Index n = num_particles();
  if (first_new < 0 || first_new > n)
    throw_input("critical_time_step: first new DE ", first_new, " (allowed 0 to ", n, ")");
  // The rows examined: the new DEs and every DE that shares a beam or an unbonded contact
  // candidate with one of them (their rows gained pairs). The other rows keep the pairs
  // they were examined with, up to the unbonded contacts the motion made or undid since,
  // which the step between events does not follow either; their contact springs are an
  // estimate (see the top of this file) and time.safety covers the difference (on the
  // Kalthoff case the step of the whole network differs by 0.06 %, docs/remeshing.md).
  std::vector<Index> slot(static_cast<std::size_t>(n), -1);
  Index rows = 0;
  const auto flag = [&](Index p) {
    if (slot[static_cast<std::size_t>(p)] < 0) slot[static_cast<std::size_t>(p)] = rows++;
  };
  for (Index p = first_new; p < n; ++p) flag(p);
  if (first_new > 0)
    for (Index b = 0; b < num_beams(); ++b) {
      const Index i = beams_.pairs(b, 0), j = beams_.pairs(b, 1);
      if (i >= first_new || j >= first_new) {
        flag(i);
        flag(j);
      }
    }
  // Unbonded pairs within r_i + r_j + skin now: for the whole network the contact law's own
  // list when it is valid (a model that has stepped or been prepared), around new DEs a
  // search of their neighbourhoods, which gives the same pairs in the same order.
  ContactPairs near;
  const auto examined = [&](Index p) { return slot[static_cast<std::size_t>(p)] >= 0; };
  if (params_.contact && first_new > 0) {
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(n), 0);
    std::fill(mask.begin() + first_new, mask.end(), std::uint8_t{1});
    const ContactPairs around_new = pairs_within_skin(mask);
    for (Index q = 0; q < around_new.size(); ++q)
      if (around_new.beam[q] < 0) {
        flag(around_new.first[q]);
        flag(around_new.second[q]);
      }
    for (Index p = 0; p < n; ++p) mask[static_cast<std::size_t>(p)] = examined(p) ? 1 : 0;
    near = pairs_within_skin(mask);
  } else if (params_.contact) {
    near = all_pairs_within_skin();
  }
  std::vector<Mat6> diagonal(static_cast<std::size_t>(rows), Mat6::Zero());
  std::vector<double> off(static_cast<std::size_t>(rows), 0.0);
  // Adds one pair's 12×12 stiffness, scaled by the masses, to the block Gershgorin sums of
  // its examined ends.
  auto add_pair = [&](Index i, Index j, const Matrix12d& k) {
    Eigen::Matrix<double, 12, 1> s;
    s << Vec3::Constant(1.0 / std::sqrt(state_.mass[i])),
        Vec3::Constant(1.0 / std::sqrt(state_.inertia[i])),
        Vec3::Constant(1.0 / std::sqrt(state_.mass[j])),
        Vec3::Constant(1.0 / std::sqrt(state_.inertia[j]));
    const Matrix12d scaled = s.asDiagonal() * k * s.asDiagonal();
    const std::size_t si = static_cast<std::size_t>(slot[static_cast<std::size_t>(i)]);
    const std::size_t sj = static_cast<std::size_t>(slot[static_cast<std::size_t>(j)]);
    if (examined(i)) diagonal[si] += scaled.block<6, 6>(0, 0);
    if (examined(j)) diagonal[sj] += scaled.block<6, 6>(6, 6);
    const Mat6 coupling = scaled.block<6, 6>(0, 6);
    const double norm =
        std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Mat6>(coupling.transpose() * coupling,
                                                                    Eigen::EigenvaluesOnly)
                                    .eigenvalues()
                                    .maxCoeff()));
    if (examined(i)) off[si] += norm;
    if (examined(j)) off[sj] += norm;
  };
  // A contact spring along d. Hertz: its tangent at an overlap of 1 % of the effective
  // radius. The dashpot lowers the stable step of an oscillator by √(1+ζ²) − ζ, which is
  // the same as a stiffer spring.
  const double zeta = contact_model_.damping_ratio();
  const double damping_factor = std::pow(std::sqrt(1.0 + zeta * zeta) - zeta, -2.0);
  auto add_contact = [&](Index i, Index j, const Vec3& d, Matrix12d& k) {
    const double r_eff =
        state_.radius[i] * state_.radius[j] / (state_.radius[i] + state_.radius[j]);
    const double kc = damping_factor * contact_model_.normal_stiffness(r_eff, 0.01 * r_eff);
    const Vec3 x = d.normalized();
    const Mat3 kxx = kc * x * x.transpose();
    k.block<3, 3>(0, 0) += kxx;
    k.block<3, 3>(6, 6) += kxx;
    k.block<3, 3>(0, 6) -= kxx;
    k.block<3, 3>(6, 0) -= kxx;
  };
  // Beams at their relaxed state, plus a contact spring on every bonded pair: where a beam
  // breaks, the crack faces will touch.
  for (Index b = 0; b < num_beams(); ++b) {
    const Index i = beams_.pairs(b, 0), j = beams_.pairs(b, 1);
    if (!examined(i) && !examined(j)) continue;
    const Vec3 d = (state_.reference.row(j) - state_.reference.row(i)).transpose();
    Matrix12d k =
        beams_.broken[b] ? Matrix12d::Zero() : beam_reference_tangent(beams_.stiffness[b], d);
    if (params_.contact) add_contact(i, j, d, k);
    if (!k.isZero(0.0)) add_pair(i, j, k);
  }
  // Unbonded pairs within the contact range now.
  for (Index q = 0; q < near.size(); ++q) {
    if (near.beam[q] >= 0) continue;
    const Index i = near.first[q], j = near.second[q];
    if (!examined(i) && !examined(j)) continue;
    Matrix12d k = Matrix12d::Zero();
    add_contact(i, j, (state_.position.row(j) - state_.position.row(i)).transpose(), k);
    add_pair(i, j, k);
  }
  double lambda = 0.0;
  for (Index r = 0; r < rows; ++r) {
    const std::size_t sr = static_cast<std::size_t>(r);
    if (off[sr] == 0.0 && diagonal[sr].isZero(0.0)) continue;
    const double top = Eigen::SelfAdjointEigenSolver<Mat6>(diagonal[sr], Eigen::EigenvaluesOnly)
                           .eigenvalues()
                           .maxCoeff();
    lambda = std::max(lambda, top + off[sr]);
  }
  return lambda > 0.0 ? 2.0 / std::sqrt(lambda) : std::numeric_limits<double>::infinity();
}

Vec3 DemModel::linear_momentum() const {
  Vec3 m = Vec3::Zero();
  for (Index p = 0; p < num_particles(); ++p)
    m += state_.mass[p] * state_.velocity.row(p).transpose();
  return m;
}

Vec3 DemModel::angular_momentum(const Vec3& origin) const {
  Vec3 l = Vec3::Zero();
  for (Index p = 0; p < num_particles(); ++p) {
    const Vec3 x = state_.position.row(p).transpose() - origin;
    l += state_.mass[p] * x.cross(state_.velocity.row(p).transpose()) +
         state_.inertia[p] * state_.angular_velocity.row(p).transpose();
  }
  return l;
}

BeamResponse DemModel::beam_response(Index b) const {
  if (b < 0 || b >= num_beams()) throw_input("beam_response: beam ", b, " out of range");
  if (beams_.broken[b]) {
    BeamResponse zero{};
    zero.force_i = zero.torque_i = zero.torque_j = zero.moment_i = zero.moment_j = Vec3::Zero();
    zero.elongation = zero.axial_force = zero.twist_moment = zero.energy = 0.0;
    return zero;
  }
  const Index i = beams_.pairs(b, 0), j = beams_.pairs(b, 1);
  return fdem::beam_response(beams_.stiffness[b], beams_.ends[b],
                             state_.position.row(i).transpose(), state_.orientation[i],
                             state_.position.row(j).transpose(), state_.orientation[j]);
}

} // namespace fdem
