# The FE part of the solver: linear-elastic H8/T4 explicit dynamics (sec. 2.1, 2.2.1).
fdem_add_library(fdem_fem
  SOURCES material.cpp element_kernels.cpp node_selector.cpp boundary_conditions.cpp
          fem_model.cpp frequency_bound.cpp central_difference.cpp deactivation.cpp gauss_fields.cpp element_quality.cpp
          fem_history.cpp fem_checkpoint.cpp face_projection.cpp element_locator.cpp surface_load.cpp
  DEPS fdem_mesh fdem_geometry fdem_util fdem_solver_common Boost::headers Eigen3::Eigen
       OpenMP::OpenMP_CXX)
