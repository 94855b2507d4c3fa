# `solver run`: case file → the model factory → the time loop → results
# (docs/results_format.md).
fdem_add_library(fdem_solver_run
  SOURCES case_file.cpp checkpoint.cpp memory_estimate.cpp model_factory.cpp simulation.cpp
          run_case.cpp output_dir.cpp
  DEPS fdem_remesh fdem_model fdem_coupling fdem_solver_output fdem_fem fdem_dem fdem_config
       fdem_io fdem_mesh fdem_util)
