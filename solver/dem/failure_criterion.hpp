#pragma once
// Beam failure laws (strategies): one documented signature,
//   bool breaks(const BeamLoad& load) const,
// evaluated on every intact beam at every force evaluation, on the current configuration.
// A beam that breaks carries nothing afterwards; the elastic energy it held at that instant
// is counted as dissipated (DemModel).
//
//   "none"          never breaks
//   "axial_strain"  (l − l0)/l0 > ε_max                     (paper eq. 47 and 49; default)
//   "beam_stress"   N/S + max(|M_i|, |M_j|) r_b / I > σ_max  (max tensile normal stress in
//                   the section: axial force plus the larger end bending moment — for an
//                   Euler–Bernoulli beam under end loads the moment is linear along the beam,
//                   so its maximum is at an end; torsion does not add normal stress)

#include <string>
#include <string_view>
#include <vector>

namespace fdem {

// What a failure law sees of one beam.
struct BeamLoad {
  double axial_strain = 0.0; // (l − l0)/l0, tension > 0
  double axial_force = 0.0;  // N (tension > 0)
  double moment_i = 0.0;     // |bending moment| at end i (N m)
  double moment_j = 0.0;     // |bending moment| at end j (N m)
  double torsion = 0.0;      // |twisting moment| (N m)
  double area = 0.0;         // S (m²)
  double inertia = 0.0;      // I (m⁴)
  double radius = 0.0;       // r_b (m)
};

// σ_max = N/S + max(|M_i|, |M_j|) r_b / I.
double max_tensile_stress(const BeamLoad& load);

class FailureCriterion {
public:
  enum class Kind { none, axial_strain, beam_stress };

  FailureCriterion() = default; // none
  static FailureCriterion none() { return {}; }
  // ε_max > 0 (dimensionless).
  static FailureCriterion axial_strain(double max_strain);
  // σ_max > 0 (Pa).
  static FailureCriterion beam_stress(double max_tensile_stress);
  // By name (see above); throws InputError for an unknown name or a bad threshold.
  static FailureCriterion from_name(std::string_view name, double threshold);
  static std::vector<std::string> names();

  bool breaks(const BeamLoad& load) const {
    switch (kind_) {
    case Kind::axial_strain:
      return load.axial_strain > threshold_;
    case Kind::beam_stress:
      return max_tensile_stress(load) > threshold_;
    case Kind::none:
      break;
    }
    return false;
  }

  Kind kind() const { return kind_; }
  double threshold() const { return threshold_; }
  std::string name() const;
  std::string describe() const;

private:
  FailureCriterion(Kind kind, double threshold) : kind_(kind), threshold_(threshold) {}
  Kind kind_ = Kind::none;
  double threshold_ = 0.0;
};

} // namespace fdem
