# The solver's results files (docs/results_format.md): results.h5, results.xdmf, summary.json.
fdem_add_library(fdem_solver_output
  SOURCES results_writer.cpp
  DEPS fdem_solver_common fdem_io fdem_mesh fdem_geometry fdem_util)
