fdem_add_test(test_beam_kernel SOURCES test_beam_kernel.cpp DEPS fdem_beam)
fdem_add_test(test_dem
  SOURCES test_dem_statics.cpp test_dem_dynamics.cpp test_dem_failure.cpp test_dem_contact.cpp
          test_dem_growth.cpp
          test_dem_input.cpp
  DEPS fdem_dem OpenMP::OpenMP_CXX)
