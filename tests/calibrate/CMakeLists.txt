fdem_add_test(test_calibrate
  SOURCES test_tension_test.cpp test_stiffness.cpp test_micro_fit.cpp test_program.cpp
          test_recipe.cpp
  DEPS fdem_calibrate fdem_cooker fdem_dem fdem_io fdem_beam)
# The program tests run the binary (exit codes, stderr).
add_dependencies(test_calibrate calibrate)
target_compile_definitions(test_calibrate PRIVATE FDEM_CALIBRATE_EXE="$<TARGET_FILE:calibrate>")
