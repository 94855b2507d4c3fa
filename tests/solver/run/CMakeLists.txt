fdem_add_test(test_solver_run SOURCES test_coupled_bar_case.cpp test_remesh_events.cpp test_checkpoint.cpp
              DEPS fdem_solver_run fdem_io)
target_compile_definitions(test_solver_run PRIVATE FDEM_SOLVER_BIN="$<TARGET_FILE:solver>")
add_dependencies(test_solver_run solver)

# Results regression: the reduced notched plate (data/cases/small/02_notched_plate.yaml:
# nine substitution events cut from the packing template and extended against the earlier
# DEs, beams across the junctions, broken beams) is run with one thread into test-tmp/ and
# compared with the output stored in reference/small_02_notched_plate/ (made by the solver
# of commit 62aae80; scripts/store_reference.py stores a run there) by
# scripts/compare_results.py: every dataset and attribute of results.h5, every value of
# summary.json, wall times excluded.
set(FDEM_PYTHON3 /usr/bin/python3 CACHE FILEPATH
    "Python with h5py and numpy (Debian python3-h5py, python3-numpy) for scripts/*.py")
set(reference_case small_02_notched_plate)
set(reference_rtol "") # empty: bitwise
add_test(NAME solver_reference_${reference_case}
         COMMAND ${CMAKE_COMMAND}
                 -DSOLVER=$<TARGET_FILE:solver>
                 -DCASE=${PROJECT_SOURCE_DIR}/data/cases/small/02_notched_plate.yaml
                 -DOUT=${PROJECT_BINARY_DIR}/test-tmp/solver_reference/${reference_case}
                 -DREFERENCE=${CMAKE_CURRENT_SOURCE_DIR}/reference/${reference_case}
                 -DPYTHON=${FDEM_PYTHON3}
                 -DCOMPARE=${PROJECT_SOURCE_DIR}/scripts/compare_results.py
                 -DRTOL=${reference_rtol}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/compare_reference.cmake)
