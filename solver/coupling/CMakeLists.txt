# FE–DE coupling by Lagrange multipliers on interface velocities (sec. 4).
fdem_add_library(fdem_coupling
  SOURCES coupling_interface.cpp lagrange_coupling.cpp coupled_step.cpp
  DEPS fdem_fem fdem_dem fdem_mesh fdem_geometry fdem_util Boost::headers Eigen3::Eigen
       OpenMP::OpenMP_CXX)
