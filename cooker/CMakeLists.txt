# The packer: library fdem_cooker (the solver calls cook() in
# process) and the thin program `cooker`.
fdem_add_library(fdem_cooker
  SOURCES cook.cpp radius_distribution.cpp shell_geometry.cpp shell_inside.cpp cell_grid.cpp
          relaxation.cpp bonding.cpp quality_report.cpp primitive_shells.cpp resource_guard.cpp
  DEPS fdem_geometry fdem_util embree OpenMP::OpenMP_CXX)
# Optimised even in Debug builds (asserts stay on): at -O0 Eigen's small-vector
# code makes a 2,000-sphere test pack take a minute instead of a second.
target_compile_options(fdem_cooker PRIVATE $<$<CONFIG:Debug>:-O2>)
fdem_add_program(cooker SOURCES main.cpp DEPS fdem_cooker fdem_config fdem_io fdem_mesh fdem_util)
