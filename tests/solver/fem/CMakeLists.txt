fdem_add_test(test_fem
  SOURCES test_element_kernels.cpp test_bar_oracle.cpp test_energy_momentum.cpp
          test_deactivation.cpp test_threads.cpp test_critical_step.cpp test_fem_input.cpp
          test_boundary_conditions.cpp test_shape_functions.cpp test_surface_load.cpp
  DEPS fdem_fem)
