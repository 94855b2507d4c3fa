#include "solver/fem/element_quality.hpp"

#include "solver/fem/element_kernels.hpp"

#include <cmath>
#include <limits>

namespace fdem {

namespace {

double ratio_of(const FemModel& model, const FemState& state, Index e) {
  const int npe = model.nodes_per_element;
  double x[8][3], xd[8][3];
  for (int a = 0; a < npe; ++a) {
    const Index node = model.mesh.elements(e, a);
    for (int i = 0; i < 3; ++i) {
      x[a][i] = model.mesh.nodes(node, i);
      xd[a][i] = x[a][i] + state.u(node, i);
    }
  }
  if (model.mesh.type == ElementType::H8) {
    H8Geometry g;
    const double ref = h8_geometry(x, g);
    return h8_geometry(xd, g) / ref;
  }
  T4Geometry g;
  double x4[4][3], xd4[4][3];
  for (int a = 0; a < 4; ++a)
    for (int i = 0; i < 3; ++i) {
      x4[a][i] = x[a][i];
      xd4[a][i] = xd[a][i];
    }
  const double ref = t4_geometry(x4, g);
  return t4_geometry(xd4, g) / ref;
}

} // namespace

WorstElement worst_element(const FemModel& model, const FemState& state) {
  WorstElement w;
  w.jacobian_ratio = std::numeric_limits<double>::infinity();
  for (Index e = 0; e < model.num_elements(); ++e) {
    if (!state.element_active[static_cast<std::size_t>(e)]) continue;
    const double r = ratio_of(model, state, e);
    if (w.element < 0 || std::isnan(r) || r < w.jacobian_ratio) {
      w.element = e;
      w.jacobian_ratio = r;
      if (std::isnan(r)) break;
    }
  }
  if (w.element < 0) w.jacobian_ratio = 0.0;
  return w;
}

} // namespace fdem
