# The solver's results files: results.h5, results.xdmf, summary.json
# (docs/results_format.md), and what they show of a coupled model.
fdem_add_library(fdem_solver_output
  SOURCES results_writer.cpp model_output.cpp
  DEPS fdem_model fdem_fem fdem_dem fdem_solver_common fdem_io fdem_mesh fdem_geometry fdem_util)
