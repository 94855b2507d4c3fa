# The discrete element half of the solver: SoA particle state, cohesive beams (kernel in
# shared/dem), failure laws, contact, boundary conditions, integrator and energies.
fdem_add_library(fdem_dem
  SOURCES beam_set.cpp boundary_conditions.cpp contact_detection.cpp contact_law.cpp
          dem_checkpoint.cpp dem_model.cpp failure_criterion.cpp
  DEPS fdem_beam fdem_geometry fdem_util fdem_solver_common OpenMP::OpenMP_CXX)
