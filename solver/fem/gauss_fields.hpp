#pragma once
// Per element and Gauss point: strain, stress, max principal strain (what the
// substitution criterion of eq. 48/50 reads) and strain energy density, from
// the current displacements. Inactive elements report zeros.
//
// DATA LAYOUT: point p of element e is row e · points_per_element + p;
// strain and stress are (rows, 6) in the Voigt order of element_kernels.hpp
// (xx, yy, zz, yz, xz, xy, tensor shear components).

#include "solver/fem/fem_model.hpp"

#include <Eigen/Core>

namespace fdem {

struct GaussFields {
  int points_per_element = 0; // 8 for H8, 1 for T4
  Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> strain;
  Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> stress;
  Eigen::VectorXd max_principal_strain;
  Eigen::VectorXd energy_density; // ½ σ:ε [J/m³]
};

GaussFields gauss_fields(const FemModel& model, const FemState& state);

// max over the element's Gauss points of the max principal strain, (e); the
// quantity results.h5 stores as fe/max_principal_strain (docs/results_format.md).
Eigen::VectorXd element_max_principal_strain(const FemModel& model, const FemState& state);

} // namespace fdem
