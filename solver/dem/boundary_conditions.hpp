#pragma once
// Boundary conditions on sets of DEs: particle sets chosen geometrically (box, plane) or by
// the packing's on_boundary flags, kinematic conditions (fixed, imposed displacement or
// velocity per component, as functions of time), and applied loads. Selection uses the
// positions it is given (normally the reference positions of the packing).

#include "shared/geometry/types.hpp"
#include "solver/common/time_function.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace fdem {

// ---- particle sets (ascending indices) ----
std::vector<Index> select_all(Index num_particles);
// Centres inside the closed box.
std::vector<Index> select_in_box(const MatX3d& position, const Box3& box);
// Centres within `tolerance` of the plane through `point` with normal `normal`.
std::vector<Index> select_near_plane(const MatX3d& position, const Vec3& point, const Vec3& normal,
                                     double tolerance);
// Centres on the side the normal points to: (x − point)·n̂ ≥ 0.
std::vector<Index> select_beyond_plane(const MatX3d& position, const Vec3& point,
                                       const Vec3& normal);
// Indices whose flag is non-zero (e.g. Packing::on_boundary).
std::vector<Index> select_flagged(const std::vector<std::uint8_t>& flags);
std::vector<Index> intersect(const std::vector<Index>& a, const std::vector<Index>& b);

// ---- kinematic conditions ----
enum class DofMode { free, displacement, velocity };

// Per translational component: free, displacement u_c(t) = function (from the reference
// position), or velocity v_c(t) = function. Rotations are free or held fixed (ω = 0).
struct KinematicBC {
  std::string name;
  std::vector<Index> particles;
  std::array<DofMode, 3> mode{DofMode::free, DofMode::free, DofMode::free};
  std::array<TimeFunction, 3> function{TimeFunction::constant(0.0), TimeFunction::constant(0.0),
                                       TimeFunction::constant(0.0)};
  bool fix_rotation = false;

  KinematicBC() = default;
  KinematicBC(std::string bc_name, std::vector<Index> set)
      : name(std::move(bc_name)), particles(std::move(set)) {}
  // Clamped: zero displacement and rotation.
  static KinematicBC fixed(std::string name, std::vector<Index> particles);
  KinematicBC& displacement(int component, TimeFunction u);
  KinematicBC& velocity(int component, TimeFunction v);
  KinematicBC& hold_rotation();
};

// A force and a torque applied to every particle of the set, both scaled by scale(t).
struct LoadBC {
  std::string name;
  std::vector<Index> particles;
  Vec3 force = Vec3::Zero();  // N, per particle
  Vec3 torque = Vec3::Zero(); // N m, per particle
  TimeFunction scale = TimeFunction::constant(1.0);
  // Empty, or one force per particle (N) in place of `force`: a surface load shared by
  // area, a body force m_p b.
  std::vector<Vec3> forces = {};

  const Vec3& force_on(std::size_t k) const { return forces.empty() ? force : forces[k]; }
};

} // namespace fdem
