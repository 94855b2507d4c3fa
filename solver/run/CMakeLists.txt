# `solver run`: case file → the coupled FE/DE time loop → results (docs/results_format.md).
fdem_add_library(fdem_solver_run
  SOURCES case_file.cpp checkpoint.cpp simulation.cpp simulation_checkpoint.cpp run_case.cpp
  DEPS fdem_remesh fdem_coupling fdem_solver_output fdem_calibrate fdem_fem fdem_dem fdem_config
       fdem_io fdem_mesh fdem_util)
