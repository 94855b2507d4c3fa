# fdem_add_library(name SOURCES a.cpp ... [DEPS target ...])
# One static library per concept folder; include paths are the repo root, so a
# header is always named by its place in the tree ("shared/mesh/shell.hpp").
function(fdem_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  fdem_target_warnings(${name})
endfunction()

# fdem_add_program(name SOURCES main.cpp [DEPS ...]): a thin main in bin/.
function(fdem_add_program name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  fdem_target_warnings(${name})
endfunction()

# fdem_add_test(name SOURCES t.cpp ... [DEPS ...] [LABELS ...])
# Tests run with the source tree's data/ reachable through FDEM_DATA_DIR and a
# scratch directory through FDEM_TEST_TMP.
function(fdem_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE FDEM_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                             FDEM_TEST_TMP="${PROJECT_BINARY_DIR}/test-tmp")
  fdem_target_warnings(${name})
  include(GoogleTest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()
