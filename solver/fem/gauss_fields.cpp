#include "solver/fem/gauss_fields.hpp"

#include <algorithm>
#include <cmath>

namespace fdem {

namespace {

// Strain and stress of element e at its points into the rows from `row`.
void element_fields(const FemModel& model, const FemState& state, Index e, double strain[8][6],
                    double stress[8][6]) {
  const int npe = model.nodes_per_element;
  const double lambda = model.material.lambda();
  const double mu = model.material.mu();
  double u[8][3];
  for (int a = 0; a < npe; ++a)
    for (int i = 0; i < 3; ++i) u[a][i] = state.u(model.mesh.elements(e, a), i);
  if (model.mesh.type == ElementType::H8) {
    h8_gauss_strain_stress(model.h8[static_cast<std::size_t>(e)], u, lambda, mu, strain, stress);
  } else {
    double u4[4][3];
    for (int a = 0; a < 4; ++a)
      for (int i = 0; i < 3; ++i) u4[a][i] = u[a][i];
    t4_strain_stress(model.t4[static_cast<std::size_t>(e)], u4, lambda, mu, strain[0], stress[0]);
  }
}

} // namespace

GaussFields gauss_fields(const FemModel& model, const FemState& state) {
  const int ng = model.mesh.type == ElementType::H8 ? h8_gauss_points : t4_gauss_points;
  const Index ne = model.num_elements();
  GaussFields out;
  out.points_per_element = ng;
  out.strain.setZero(ne * ng, 6);
  out.stress.setZero(ne * ng, 6);
  out.max_principal_strain.setZero(ne * ng);
  out.energy_density.setZero(ne * ng);
#pragma omp parallel for schedule(static)
  for (Index e = 0; e < ne; ++e) {
    if (!state.element_active[static_cast<std::size_t>(e)]) continue;
    double strain[8][6], stress[8][6];
    element_fields(model, state, e, strain, stress);
    for (int g = 0; g < ng; ++g) {
      const Index r = e * ng + g;
      for (int c = 0; c < 6; ++c) {
        out.strain(r, c) = strain[g][c];
        out.stress(r, c) = stress[g][c];
      }
      out.max_principal_strain[r] = max_principal(strain[g]);
      out.energy_density[r] = energy_density(strain[g], stress[g]);
    }
  }
  return out;
}

Eigen::VectorXd element_max_principal_strain(const FemModel& model, const FemState& state) {
  const int ng = model.mesh.type == ElementType::H8 ? h8_gauss_points : t4_gauss_points;
  const Index ne = model.num_elements();
  Eigen::VectorXd out = Eigen::VectorXd::Zero(ne);
#pragma omp parallel for schedule(static)
  for (Index e = 0; e < ne; ++e) {
    if (!state.element_active[static_cast<std::size_t>(e)]) continue;
    double strain[8][6], stress[8][6];
    element_fields(model, state, e, strain, stress);
    double m = -INFINITY;
    for (int g = 0; g < ng; ++g) m = std::max(m, max_principal(strain[g]));
    out[e] = m;
  }
  return out;
}

} // namespace fdem
