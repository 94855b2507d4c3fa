# The coupled model: FE and DE parts, the region map, the coupling and the energy ledger,
# with the one topology change (replace) that remeshing events go through.
fdem_add_library(fdem_model
  SOURCES de_set.cpp coupled_model.cpp impactor.cpp
  DEPS fdem_coupling fdem_fem fdem_dem fdem_solver_common fdem_mesh fdem_util Eigen3::Eigen)
