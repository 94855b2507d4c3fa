#include "solver/fem/material.hpp"

#include "shared/util/error.hpp"

#include <cmath>

namespace fdem {

double ElasticMaterial::lambda() const {
  return young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
}

double ElasticMaterial::mu() const {
  return young / (2.0 * (1.0 + poisson));
}

double ElasticMaterial::dilatational_wave_speed() const {
  return std::sqrt((lambda() + 2.0 * mu()) / density);
}

void check_material(const ElasticMaterial& m, const std::string& where) {
  if (!std::isfinite(m.young) || !(m.young > 0.0))
    throw_input(where, ": Young's modulus E = ", m.young, " Pa is not allowed; E must be > 0");
  if (!std::isfinite(m.poisson) || !(m.poisson > -1.0) || !(m.poisson < 0.5))
    throw_input(where, ": Poisson's ratio nu = ", m.poisson,
                " is not allowed; -1 < nu < 0.5 (nu = 0.5 is incompressible, which explicit "
                "dynamics cannot integrate)");
  if (!std::isfinite(m.density) || !(m.density > 0.0))
    throw_input(where, ": density rho = ", m.density, " kg/m^3 is not allowed; rho must be > 0");
}

ElasticMaterial elastic_material(double young, double poisson, double density,
                                 const std::string& where) {
  ElasticMaterial m{young, poisson, density};
  check_material(m, where);
  return m;
}

} // namespace fdem
