cmake_minimum_required(VERSION 3.25)
project(fdem VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)

option(FDEM_WERROR "Treat warnings in project code as errors" ON)
option(FDEM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(FDEM_BUILD_BENCH "Build the Google Benchmark binaries" ON)
option(FDEM_CCACHE "Compile through ccache when it is installed" ON)
option(FDEM_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; scripts/fuzz.sh)" OFF)

# libFuzzer needs clang; everything is instrumented for coverage and built with
# ASan + UBSan so that a bad input shows up as a crash, not as silent damage.
if(FDEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FDEM_FUZZ=ON needs clang (libFuzzer), but the C++ compiler is "
                        "${CMAKE_CXX_COMPILER_ID}; configure with the preset `fuzz` or "
                        "-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Several build trees (presets, sanitizers) of one checkout recompile the same
# sources; ccache with base_dir set to the checkout shares their objects.
if(FDEM_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(FDEM_CCACHE_PROGRAM ccache)
  if(FDEM_CCACHE_PROGRAM)
    set(CMAKE_C_COMPILER_LAUNCHER ${FDEM_CCACHE_PROGRAM})
    set(CMAKE_CXX_COMPILER_LAUNCHER ${FDEM_CCACHE_PROGRAM})
  endif()
endif()

# Every dependency comes from a Debian package (scripts/install-deps.sh); the
# README says what each one is for.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(CGAL REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(yaml-cpp REQUIRED)
find_package(gmsh REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
if(FDEM_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(FDEM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

include(FdemWarnings)
include(FdemTargets)
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/test-tmp)

add_subdirectory(shared)
add_subdirectory(cooker)
add_subdirectory(calibrate)
add_subdirectory(solver)
if(FDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(FDEM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(FDEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# `cmake --build --preset release --target format` rewrites sources in place;
# `format-check` fails on any difference (CI runs it).
find_program(CLANG_FORMAT NAMES clang-format clang-format-14)
if(CLANG_FORMAT)
  file(GLOB_RECURSE FDEM_FORMAT_SOURCES CONFIGURE_DEPENDS
       ${CMAKE_SOURCE_DIR}/shared/*.[ch]pp ${CMAKE_SOURCE_DIR}/cooker/*.[ch]pp
       ${CMAKE_SOURCE_DIR}/calibrate/*.[ch]pp ${CMAKE_SOURCE_DIR}/solver/*.[ch]pp
       ${CMAKE_SOURCE_DIR}/tests/*.[ch]pp ${CMAKE_SOURCE_DIR}/bench/*.[ch]pp)
  add_custom_target(format COMMAND ${CLANG_FORMAT} -i ${FDEM_FORMAT_SOURCES}
                    COMMENT "clang-format (in place)")
  add_custom_target(format-check COMMAND ${CLANG_FORMAT} --dry-run -Werror ${FDEM_FORMAT_SOURCES}
                    COMMENT "clang-format (check)")
endif()
