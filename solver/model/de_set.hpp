#pragma once
// The DE part of a coupled model as plain data: the per-DE arrays and the beam table with
// broken flags and rest states. Every remeshing stage hands DEs on as a DeSet; the DE
// model (solver/dem) is built from one (CoupledModel::replace) and read back into one
// (CoupledModel::de_set), and checkpoints store one. The per-DE fields are listed once, in
// resize() and copy_de(), which every selection and combination goes through.
//
// DATA LAYOUT. N DEs, M beams; point sets (N, 3) row-major as everywhere (types.hpp).
// Beam b joins pairs(b, 0) < pairs(b, 1). A beam's rest state is its ends' reference
// positions and identity orientations unless `rest` holds an entry for it (ascending beam):
// a junction beam relaxed where the FE field put its old end (solver/remesh/junction.hpp).
#include "shared/geometry/types.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace fdem {

class StateArchive;

struct BeamRest {
  Index beam = 0;
  Vec3 x_i = Vec3::Zero(), x_j = Vec3::Zero();
  Quat q_i = Quat::Identity(), q_j = Quat::Identity();
};

struct DeSet {
  // per DE
  MatX3d reference, position, velocity, angular_velocity;
  Eigen::VectorXd radius;
  Eigen::VectorXd density; // ρ of each sphere: m = ρ 4/3 π r³
  std::vector<std::uint8_t> on_boundary;
  std::vector<Quat> orientation;
  std::vector<Index> region;      // DE region id
  std::vector<Index> template_id; // id in the packing template, −1: packed on its own
  // per beam
  MatX2i pairs;
  std::vector<std::uint8_t> broken;
  std::vector<BeamRest> rest; // ascending beam

  Index size() const { return radius.size(); }
  Index num_beams() const { return pairs.rows(); }

  // N DEs (contents of new rows unspecified); beams untouched.
  void resize(Index n);
  // Every per-DE field of DE q of `from` into row `to`.
  void copy_de(Index to, const DeSet& from, Index q);

  // The DEs p with keep[p] = 1, in order, and the beams with both ends kept, in order, with
  // their broken flags and rest states (renumbered). old_to_new (size N): the new index of
  // each DE, −1 for those dropped.
  DeSet select(std::span<const std::uint8_t> keep, std::vector<Index>& old_to_new) const;
  // Appends the DEs of `other` after these, and its beams (indices shifted, rest states
  // with them) after these beams.
  void append(const DeSet& other);
  // Appends beams (i < j) between DEs of this set; each beam with an entry in `rests`
  // (same length as `new_pairs` when given) takes that rest state.
  void append_beams(std::span<const std::array<Index, 2>> new_pairs,
                    std::span<const BeamRest> rests = {});

  // InputError (naming `what`) unless every array agrees on N and M, beams join
  // 0 ≤ i < j < N and rest entries name ascending beams.
  void check(const std::string& what) const;

  // Checkpoints: the fields the DE model does not keep itself (reference, radius,
  // on_boundary, pairs, region, template_id, rest), under `prefix`.
  void save_topology(StateArchive& archive, const std::string& prefix) const;
  // The inverse of save_topology; the other fields get placeholders of the right size
  // (positions at the reference, zero velocities, identity orientations, `density`, no beam
  // broken) that the DE model's own restore replaces. InputError when the arrays disagree.
  static DeSet restore_topology(const StateArchive& archive, const std::string& prefix,
                                double density);
};

} // namespace fdem
