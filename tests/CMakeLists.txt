add_subdirectory(shared)
add_subdirectory(cooker)
add_subdirectory(solver)
add_subdirectory(calibrate)
add_subdirectory(fuzz)

# The solver's layering and function sizes (docs/architecture.md): each folder includes only
# the layers below it, and no solver function grows past 120 lines.
add_test(NAME solver_layering COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_layers.py
                                      ${PROJECT_SOURCE_DIR})
add_test(NAME solver_function_lengths
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/function_lengths.py --over 120
                 ${PROJECT_SOURCE_DIR}/solver)
set_tests_properties(solver_layering solver_function_lengths PROPERTIES LABELS lint)
