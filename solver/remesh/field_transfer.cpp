#include "solver/remesh/field_transfer.hpp"

#include "shared/util/error.hpp"

#include <algorithm>
#include <vector>

namespace fdem {

TransferredFields transfer_from_fe(const FemModel& model, const FemState& state,
                                   std::span<const Index> elements, const MatX3d& points) {
  const VolumeMesh& mesh = model.mesh;
  if (state.u.rows() != mesh.num_nodes() || state.v.rows() != mesh.num_nodes())
    throw_input("transfer_from_fe: state fields have ", state.u.rows(), " (u) and ", state.v.rows(),
                " (v) rows (allowed: the mesh's ", mesh.num_nodes(), " nodes)");
  const Index n = points.rows();
  if (n > 0 && elements.empty())
    throw_input("transfer_from_fe: ", n,
                " points but no candidate element (allowed: at least one element)");
  const ElementLocator locator(mesh, elements);

  TransferredFields out;
  out.displacement.resize(n, 3);
  out.velocity.resize(n, 3);
  out.orientation.resize(n);
  out.angular_velocity.resize(n, 3);
  out.element.resize(n);
  std::vector<double> outside_distance(n, -1.0);
#pragma omp parallel for schedule(dynamic, 64)
  for (Index p = 0; p < n; ++p) {
    const ElementPoint ep = locator.locate(points.row(p).transpose());
    out.element[p] = ep.element;
    if (!ep.inside) outside_distance[p] = ep.distance;
    out.displacement.row(p) = interpolate(mesh, state.u, ep.element, ep.xi).transpose();
    out.velocity.row(p) = interpolate(mesh, state.v, ep.element, ep.xi).transpose();
    // θ = ½ ∇×u, the axial vector of skew(∇u) (not eq. 31's ∇×u).
    const Vec3 theta = axial_vector(field_gradient(mesh, state.u, ep.element, ep.xi));
    out.orientation[p] = quat_from_rotation_vector(theta);
    out.angular_velocity.row(p) =
        axial_vector(field_gradient(mesh, state.v, ep.element, ep.xi)).transpose();
  }
  for (const double d : outside_distance)
    if (d >= 0.0) {
      ++out.outside;
      out.max_outside_distance = std::max(out.max_outside_distance, d);
    }
  return out;
}

} // namespace fdem
