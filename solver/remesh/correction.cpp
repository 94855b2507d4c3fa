#include "solver/remesh/correction.hpp"

#include "shared/util/log.hpp"

#include <map>
#include <numeric>

namespace fdem {

namespace {

std::size_t at(Index i) {
  return static_cast<std::size_t>(i);
}

// The coupled movable DEs with their targets: displacement and velocity of the FE field at
// the row's point, moved back to the centre by the DE's rotation about its arm.
void add_coupled_targets(CompatibilityInput& in, const CouplingInterface& rows, const FemState& fs,
                         const DeSet& a, const MatX3d& theta, const MatX3d& w, bool lever_arm) {
  std::vector<std::pair<Vec3, Vec3>> targets;
  std::vector<Vec3> arms;
  for (const CouplingPoint& cp : rows.points) {
    if (!in.movable[at(cp.particle)]) continue;
    const Vec3 d =
        lever_arm ? Vec3(cp.point - a.reference.row(cp.particle).transpose()) : Vec3::Zero();
    Vec3 uf = Vec3::Zero(), vf = Vec3::Zero();
    for (int k = 0; k < cp.num_nodes; ++k) {
      uf += cp.shape[k] * fs.u.row(cp.nodes[k]).transpose();
      vf += cp.shape[k] * fs.v.row(cp.nodes[k]).transpose();
    }
    in.coupled.push_back(cp.particle);
    // Corrections are of small misalignments: a coupled DE whose face point the FE puts
    // more than 0.3 of its radius away is solved for like the free ones
    // (docs/remeshing.md, "Reach of the correction").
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
}

// Pinned DEs bonded to nothing but other pinned ones can turn together about the line
// through their points at no cost (a mechanism, and the solve runs away): when the first
// solve fails those keep their rotations, and when that fails too every coupled DE does.
CompatibilityResult solve_with_fallbacks(CompatibilityInput& in, const BeamSet& beams, MatX3d& u,
                                         MatX3d& theta, MatX3d& v, MatX3d& w) {
  CompatibilityResult r = correct_compatibility(in, u, theta, v, w);
  if (r.solved) return r;
  const std::size_t n = in.movable.size();
  std::vector<std::uint8_t> is_coupled(n, 0), has_free(n, 0);
  for (const Index p : in.coupled) is_coupled[at(p)] = 1;
  const auto free_de = [&](Index p) { return in.movable[at(p)] && !is_coupled[at(p)]; };
  for (Index b = 0; b < beams.size(); ++b) {
    if (beams.broken[at(b)]) continue;
    const Index i = beams.pairs(b, 0), j = beams.pairs(b, 1);
    if (free_de(j)) has_free[at(i)] = 1;
    if (free_de(i)) has_free[at(j)] = 1;
  }
  for (const Index p : in.coupled) in.pinned.push_back(has_free[at(p)]);
  r = correct_compatibility(in, u, theta, v, w);
  if (r.solved) return r;
  log::warn("compatibility correction with the coupled DEs pinned failed (", r.failure,
            "); holding their rotations");
  in.pin_arm.resize(0, 3);
  in.pinned.clear();
  in.hold_coupled_rotations = true;
  return correct_compatibility(in, u, theta, v, w);
}

} // namespace

std::vector<std::uint8_t> movable_des(Index n, Index first_new, std::span<const Index> junction,
                                      const BeamSet& beams, const CouplingInterface& rows,
                                      std::span<const CouplingRow> old_rows,
                                      std::span<const double> radius,
                                      const CorrectionSettings& settings) {
  std::vector<std::uint8_t> movable(at(n), 0);
  for (Index p = first_new; p < n; ++p) movable[at(p)] = 1;
  if (!settings.relax) return movable;
  // The old DEs at the junction: each lost the coupling force that held it (or has a new
  // row) and gained junction beams; held where it was it met the new part unbalanced.
  for (const Index b : junction)
    for (int e = 0; e < 2; ++e) movable[at(beams.pairs(b, e))] = 1;
  std::map<Index, Vec3> before(old_rows.begin(), old_rows.end());
  for (const CouplingPoint& cp : rows.points) {
    if (cp.particle >= first_new) continue;
    const auto it = before.find(cp.particle);
    if (it == before.end() || (it->second - cp.point).norm() > 1e-12 * radius[at(cp.particle)])
      movable[at(cp.particle)] = 1;
    before.erase(cp.particle);
  }
  for (const auto& [p, point] : before) movable[at(p)] = 1;
  // ... and those up to relax_depth beams behind them.
  for (Index h = 0; h < settings.relax_depth; ++h) {
    std::vector<std::uint8_t> grown = movable;
    for (Index b = 0; b < beams.size(); ++b) {
      if (beams.broken[at(b)]) continue;
      const Index i = beams.pairs(b, 0), j = beams.pairs(b, 1);
      if (movable[at(i)]) grown[at(j)] = 1;
      if (movable[at(j)]) grown[at(i)] = 1;
    }
    movable = std::move(grown);
  }
  return movable;
}

std::vector<std::uint8_t> held_dofs(const DemModel& de, std::span<const std::uint8_t> movable) {
  std::vector<std::uint8_t> held(6 * movable.size(), 0);
  for (const KinematicBC& bc : de.boundary_conditions())
    for (const Index p : bc.particles) {
      if (!movable[at(p)]) continue;
      for (int k = 0; k < 3; ++k)
        if (bc.mode[static_cast<std::size_t>(k)] != DofMode::free) held[at(6 * p + k)] = 1;
      if (bc.fix_rotation)
        for (int k = 3; k < 6; ++k) held[at(6 * p + k)] = 1;
    }
  return held;
}

void drop_unanchored(std::vector<std::uint8_t>& movable, std::span<const std::uint8_t> held,
                     const BeamSet& beams, const CouplingInterface& rows) {
  const Index n = static_cast<Index>(movable.size());
  std::vector<Index> root(at(n));
  std::iota(root.begin(), root.end(), Index{0});
  const auto find = [&](Index x) {
    while (root[at(x)] != x) x = root[at(x)] = root[at(root[at(x)])];
    return x;
  };
  std::vector<std::uint8_t> held_by(at(n), 0);
  for (const CouplingPoint& cp : rows.points) held_by[at(cp.particle)] = 1;
  for (Index p = 0; p < n; ++p)
    for (int k = 0; k < 6; ++k)
      if (held[at(6 * p + k)]) held_by[at(p)] = 1;
  for (Index b = 0; b < beams.size(); ++b) {
    if (beams.broken[at(b)]) continue;
    const Index i = beams.pairs(b, 0), j = beams.pairs(b, 1);
    const bool mi = movable[at(i)], mj = movable[at(j)];
    if (mi && mj)
      root[at(find(i))] = find(j);
    else if (mi)
      held_by[at(i)] = 1;
    else if (mj)
      held_by[at(j)] = 1;
  }
  std::vector<std::uint8_t> anchored(at(n), 0);
  for (Index p = 0; p < n; ++p)
    if (movable[at(p)] && held_by[at(p)]) anchored[at(find(p))] = 1;
  for (Index p = 0; p < n; ++p)
    if (movable[at(p)] && !anchored[at(find(p))]) movable[at(p)] = 0;
}

Eigen::VectorXd beam_residual(const DemModel& de, const BeamSet& beams,
                              std::span<const std::uint8_t> movable) {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(6 * static_cast<Index>(movable.size()));
  for (Index b = 0; b < beams.size(); ++b) {
    const Index i = beams.pairs(b, 0), j = beams.pairs(b, 1);
    if (beams.broken[at(b)] || !(movable[at(i)] || movable[at(j)])) continue;
    const BeamResponse r = de.beam_response(b);
    f.segment<3>(6 * i) += r.force_i;
    f.segment<3>(6 * j) -= r.force_i;
    f.segment<3>(6 * i + 3) += r.torque_i;
    f.segment<3>(6 * j + 3) += r.torque_j;
  }
  return f;
}

bool correct_new_des(CoupledModel& model, const DeSet& a, Index first_new,
                     std::span<const Index> junction_beams, std::span<const CouplingRow> old_rows,
                     const CorrectionSettings& settings) {
  const Index n = a.size();
  const DemModel& de = *model.de();
  const CouplingInterface& rows = model.coupling().interface();
  const std::vector<Quat> identity(at(n), Quat::Identity());
  MatX3d u = a.position - a.reference, theta(n, 3);
  for (Index p = 0; p < n; ++p)
    theta.row(p) = rotation_vector_from_quat(a.orientation[at(p)]).transpose();
  MatX3d v = a.velocity, w = a.angular_velocity;
  CompatibilityInput in;
  in.reference = &a.reference;
  in.orientation0 = &identity;
  in.movable = movable_des(n, first_new, junction_beams, de.beams(), rows, old_rows,
                           std::span<const double>(a.radius.data(), at(n)), settings);
  // Without the relaxation the junction beams keep their bonding state and take no part
  // (flagged broken in a copy).
  BeamSet unrelaxed;
  if (!settings.relax) {
    unrelaxed = de.beams();
    for (const Index b : junction_beams) unrelaxed.broken[at(b)] = 1;
  }
  const BeamSet& beams = settings.relax ? de.beams() : unrelaxed;
  in.beams = &beams;
  in.held = held_dofs(de, in.movable);
  drop_unanchored(in.movable, in.held, beams, rows);
  if (settings.relax) in.residual_force = beam_residual(de, beams, in.movable);
  in.hold_coupled_rotations = false;
  in.relax = settings.relax;
  add_coupled_targets(in, rows, model.fe_state(), a, theta, w, settings.lever_arm);
  if (in.coupled.empty()) return false; // no new DE is coupled: nothing to put on a face
  const CompatibilityResult r = solve_with_fallbacks(in, beams, u, theta, v, w);
  if (!r.solved) {
    log::warn("compatibility correction skipped: ", r.failure);
    return false;
  }
  std::vector<Quat> q(at(n));
  for (Index p = 0; p < n; ++p) q[at(p)] = quat_from_rotation_vector(theta.row(p).transpose());
  model.set_de_state(a.reference + u, q, v, w);
  if (r.left_free > 0)
    log::warn("compatibility correction: ", r.left_free,
              " coupled DEs would move by more than 0.3 of their radius onto their FE faces; "
              "solved for like the free ones instead");
  log::info("compatibility correction: ", in.coupled.size(), " coupled DEs moved by up to ",
            r.max_coupled_change, " m, the others by up to ", r.max_change, " m");
  return settings.relax;
}

} // namespace fdem
