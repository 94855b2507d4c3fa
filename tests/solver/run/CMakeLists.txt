fdem_add_test(test_solver_run SOURCES test_coupled_bar_case.cpp test_remesh_events.cpp test_checkpoint.cpp
              test_loads_case.cpp
              DEPS fdem_solver_run fdem_io)
target_compile_definitions(test_solver_run PRIVATE FDEM_SOLVER_BIN="$<TARGET_FILE:solver>")
add_dependencies(test_solver_run solver)
# The run's memory estimate against the solver program's measured peak (docs/memory.md).
fdem_add_test(test_memory_estimate SOURCES test_memory_estimate.cpp DEPS fdem_solver_run)
target_compile_definitions(test_memory_estimate PRIVATE FDEM_SOLVER_BIN="$<TARGET_FILE:solver>")
add_dependencies(test_memory_estimate solver)
# The case file's declarations alone (no run): fast.
fdem_add_test(test_case_file SOURCES test_case_file.cpp DEPS fdem_solver_run)

# Results regression: the reduced notched plate (data/cases/small/02_notched_plate.yaml:
# nine substitution events cut from the packing template and extended against the earlier
# DEs, beams across the junctions, broken beams) is run with one thread into test-tmp/ and
# compared with the output stored in reference/small_02_notched_plate/ (made by the release
# build of commit 62aae80; scripts/store_reference.py stores a run there) by
# scripts/compare_results.py: every dataset and attribute of results.h5, every value of
# summary.json, wall times excluded.
#
# Tolerance by build. The release preset's flags reproduce the reference bitwise (run to
# run, and with --threads 2). The debug and asan builds give other bits, deterministic
# within each build: solver/fem/element_kernels.cpp also compiles its force kernels for
# x86-64-v3 (target_clones, chosen at load time on a CPU with AVX2/FMA, as the one the
# reference was made on), and in that clone GCC fuses a*b + c into FMA instructions (its
# default -ffp-contract=fast holds for C++ in ISO mode too) as far as the optimiser
# gets: 168 in the release build's h8 kernel, 6 at the asan build's -O2, none at -O0. A
# release build with -ffp-contract=off gives bitwise the debug build's results. The FE
# stable step at t = 0 (summary.json dt_fe) already differs by one ulp, and the
# differences grow through the run, to a worst |a - b| of 3.75e-8 (debug) and 2.84e-8
# (asan) times the largest |value| of its dataset, both in /frames/10/de/rotation at the
# last frame (--scaled-rtol; an element-wise --rtol does not work here: values at
# round-off level around zero, such as the y displacements across the symmetry plane,
# change sign). Each tolerance below is that measured worst rounded up to two digits.
# Other flags are not measured: bitwise. (On a CPU without AVX2/FMA the default clone
# runs, without FMAs, and the release build would not match this reference bitwise.)
set(FDEM_PYTHON3 /usr/bin/python3 CACHE FILEPATH
    "Python with h5py and numpy (Debian python3-h5py, python3-numpy) for scripts/*.py")
set(reference_case small_02_notched_plate)
string(TOUPPER "${CMAKE_BUILD_TYPE}" build_type)
set(build_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${build_type}}")
if(build_flags MATCHES "-fsanitize=address")
  set(reference_tolerance --scaled-rtol=2.9e-8)
elseif(build_type STREQUAL "DEBUG")
  set(reference_tolerance --scaled-rtol=3.8e-8)
else()
  set(reference_tolerance "") # bitwise
endif()
add_test(NAME solver_reference_${reference_case}
         COMMAND ${CMAKE_COMMAND}
                 -DSOLVER=$<TARGET_FILE:solver>
                 -DCASE=${PROJECT_SOURCE_DIR}/data/cases/small/02_notched_plate.yaml
                 -DOUT=${PROJECT_BINARY_DIR}/test-tmp/solver_reference/${reference_case}
                 -DREFERENCE=${CMAKE_CURRENT_SOURCE_DIR}/reference/${reference_case}
                 -DPYTHON=${FDEM_PYTHON3}
                 -DCOMPARE=${PROJECT_SOURCE_DIR}/scripts/compare_results.py
                 -DTOLERANCE=${reference_tolerance}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/compare_reference.cmake)
