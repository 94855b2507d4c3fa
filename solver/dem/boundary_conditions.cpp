#include "solver/dem/boundary_conditions.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace fdem {

std::vector<Index> select_all(Index num_particles) {
  std::vector<Index> out(static_cast<std::size_t>(num_particles));
  for (Index p = 0; p < num_particles; ++p) out[static_cast<std::size_t>(p)] = p;
  return out;
}

std::vector<Index> select_in_box(const MatX3d& position, const Box3& box) {
  std::vector<Index> out;
  for (Index p = 0; p < position.rows(); ++p)
    if (box.contains(position.row(p).transpose())) out.push_back(p);
  return out;
}

namespace {
Vec3 unit_normal(const Vec3& normal) {
  const double len = normal.norm();
  if (!(len > 0.0) || !std::isfinite(len))
    throw_input("plane selection: the normal (", normal.transpose(), ") must be non-zero");
  return normal / len;
}
} // namespace

std::vector<Index> select_near_plane(const MatX3d& position, const Vec3& point, const Vec3& normal,
                                     double tolerance) {
  if (!(tolerance >= 0.0)) throw_input("plane selection: tolerance ", tolerance, " must be >= 0");
  const Vec3 n = unit_normal(normal);
  std::vector<Index> out;
  for (Index p = 0; p < position.rows(); ++p)
    if (std::abs((position.row(p).transpose() - point).dot(n)) <= tolerance) out.push_back(p);
  return out;
}

std::vector<Index> select_beyond_plane(const MatX3d& position, const Vec3& point,
                                       const Vec3& normal) {
  const Vec3 n = unit_normal(normal);
  std::vector<Index> out;
  for (Index p = 0; p < position.rows(); ++p)
    if ((position.row(p).transpose() - point).dot(n) >= 0.0) out.push_back(p);
  return out;
}

std::vector<Index> select_flagged(const std::vector<std::uint8_t>& flags) {
  std::vector<Index> out;
  for (std::size_t p = 0; p < flags.size(); ++p)
    if (flags[p] != 0) out.push_back(static_cast<Index>(p));
  return out;
}

std::vector<Index> intersect(const std::vector<Index>& a, const std::vector<Index>& b) {
  std::vector<Index> sa = a, sb = b, out;
  std::sort(sa.begin(), sa.end());
  std::sort(sb.begin(), sb.end());
  std::set_intersection(sa.begin(), sa.end(), sb.begin(), sb.end(), std::back_inserter(out));
  return out;
}

KinematicBC KinematicBC::fixed(std::string name, std::vector<Index> particles) {
  KinematicBC bc(std::move(name), std::move(particles));
  for (int c = 0; c < 3; ++c) bc.displacement(c, TimeFunction::constant(0.0));
  bc.hold_rotation();
  return bc;
}

KinematicBC& KinematicBC::displacement(int component, TimeFunction u) {
  if (component < 0 || component > 2)
    throw_input("boundary condition '", name, "': component ", component, " (allowed 0, 1, 2)");
  mode[static_cast<std::size_t>(component)] = DofMode::displacement;
  function[static_cast<std::size_t>(component)] = std::move(u);
  return *this;
}

KinematicBC& KinematicBC::velocity(int component, TimeFunction v) {
  if (component < 0 || component > 2)
    throw_input("boundary condition '", name, "': component ", component, " (allowed 0, 1, 2)");
  mode[static_cast<std::size_t>(component)] = DofMode::velocity;
  function[static_cast<std::size_t>(component)] = std::move(v);
  return *this;
}

KinematicBC& KinematicBC::hold_rotation() {
  fix_rotation = true;
  return *this;
}

} // namespace fdem
