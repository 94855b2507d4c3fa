# The calibrator (docs/calibration.md): library fdem_calibrate (the static tension test, the NLopt fit,
# the failure-strain fit, the dynamic verification, the cache front end) and the thin
# program `calibrate`.
fdem_add_library(fdem_calibrate
  SOURCES network_stiffness.cpp tension_test.cpp reference_block.cpp micro_fit.cpp
          range_scan_cache.cpp failure_fit.cpp verification.cpp calibrate.cpp
  DEPS fdem_cooker fdem_dem fdem_config fdem_io fdem_mesh fdem_beam fdem_geometry fdem_util
       NLopt::nlopt OpenMP::OpenMP_CXX)
fdem_add_program(calibrate SOURCES main.cpp DEPS fdem_calibrate)
