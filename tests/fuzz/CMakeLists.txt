# Robustness of every reader against malformed input.
#
# - test_malformed_inputs (normal builds): each file of regressions/<reader>/
#   (inputs the fuzzers once broke a reader with) and a set of hand-made broken
#   inputs go to each reader, which must return a valid object or throw
#   InputError; test_malformed_cli runs the programs on some of them (exit 2,
#   one line naming the file).
# - With FDEM_FUZZ=ON (preset `fuzz`, clang): one libFuzzer target per reader,
#   run by scripts/fuzz.sh from the seeds in corpus/<target>/.

if(FDEM_BUILD_TESTS)
  fdem_add_test(test_malformed_inputs
    SOURCES test_malformed_inputs.cpp
    DEPS fdem_solver_run fdem_mesh fdem_io fdem_config)
  target_compile_definitions(test_malformed_inputs
    PRIVATE FDEM_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

  fdem_add_test(test_malformed_cli SOURCES test_malformed_cli.cpp DEPS fdem_io)
  target_compile_definitions(test_malformed_cli PRIVATE
    FDEM_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    FDEM_COOKER_BIN="$<TARGET_FILE:cooker>"
    FDEM_SOLVER_BIN="$<TARGET_FILE:solver>"
    FDEM_CALIBRATE_BIN="$<TARGET_FILE:calibrate>")
  add_dependencies(test_malformed_cli cooker solver calibrate)
  # Faults produced for real against the programs (docs/reliability.md).
  fdem_add_test(test_faults SOURCES test_faults.cpp)
  target_compile_definitions(test_faults PRIVATE
    FDEM_COOKER_BIN="$<TARGET_FILE:cooker>"
    FDEM_SOLVER_BIN="$<TARGET_FILE:solver>")
  add_dependencies(test_faults cooker solver)
endif()

if(FDEM_FUZZ)
  # fdem_add_fuzzer(name SOURCES ... DEPS ... [DEFINITIONS ...])
  function(fdem_add_fuzzer name)
    cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;DEFINITIONS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_DEPS})
    target_compile_definitions(${name} PRIVATE ${ARG_DEFINITIONS})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    fdem_target_warnings(${name})
  endfunction()

  foreach(format stl obj off)
    fdem_add_fuzzer(fuzz_shell_${format} SOURCES fuzz_shell.cpp DEPS fdem_mesh
                    DEFINITIONS FDEM_FUZZ_SHELL_EXTENSION=".${format}")
  endforeach()
  fdem_add_fuzzer(fuzz_gmsh SOURCES fuzz_gmsh.cpp DEPS fdem_mesh)
  fdem_add_fuzzer(fuzz_case_file
    SOURCES fuzz_case_file.cpp ${PROJECT_SOURCE_DIR}/solver/run/case_file.cpp
    DEPS fdem_config fdem_geometry)
  fdem_add_fuzzer(fuzz_packing SOURCES fuzz_packing.cpp DEPS fdem_io fdem_mesh)
  fdem_add_fuzzer(fuzz_calibration_cache SOURCES fuzz_calibration_cache.cpp DEPS fdem_io)
  fdem_add_fuzzer(fuzz_checkpoint SOURCES fuzz_checkpoint.cpp DEPS fdem_solver_run)
  add_custom_target(fuzzers DEPENDS fuzz_shell_stl fuzz_shell_obj fuzz_shell_off fuzz_gmsh
                                    fuzz_case_file fuzz_packing fuzz_calibration_cache
                                    fuzz_checkpoint)
endif()
