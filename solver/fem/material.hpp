#pragma once
// Linear-elastic isotropic material of the FE part (sec. 2.2.1), SI units.
// Lamé parameters λ = Eν/((1+ν)(1−2ν)), μ = E/(2(1+ν)); the dilatational
// (P-) wave speed c_d = √((λ+2μ)/ρ) sets the critical time step.

#include <string>

namespace fdem {

struct ElasticMaterial {
  double young = 0.0;   // E [Pa], > 0
  double poisson = 0.0; // ν [-], -1 < ν < 0.5
  double density = 0.0; // ρ [kg/m³], > 0

  double lambda() const;
  double mu() const;
  double dilatational_wave_speed() const;
};

// Builds and checks a material; `where` names it in error messages
// ("material of case.yaml"). Throws InputError outside the allowed ranges.
ElasticMaterial elastic_material(double young, double poisson, double density,
                                 const std::string& where = "material");

// Throws InputError (one line: what, where, what is allowed) if any parameter
// is out of range or not finite.
void check_material(const ElasticMaterial& m, const std::string& where);

} // namespace fdem
