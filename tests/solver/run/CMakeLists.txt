fdem_add_test(test_solver_run SOURCES test_coupled_bar_case.cpp test_remesh_events.cpp test_checkpoint.cpp
              DEPS fdem_solver_run fdem_io)
target_compile_definitions(test_solver_run PRIVATE FDEM_SOLVER_BIN="$<TARGET_FILE:solver>")
add_dependencies(test_solver_run solver)
# The case file's declarations alone (no run): fast.
fdem_add_test(test_case_file SOURCES test_case_file.cpp DEPS fdem_solver_run)
