# Warnings apply to our targets only; dependency headers come in as SYSTEM
# (imported targets), so -Werror never trips on CGAL, Eigen or HDF5 code.
function(fdem_target_warnings target)
  # -Wshadow=local is GCC's spelling (clang builds: the `fuzz` preset).
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic
                                           $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local>
                                           -Wno-unknown-pragmas)
  # GCC 12 at -O3 reports std::string concatenation as overlapping memcpy
  # (GCC bug 105329, a false positive inside libstdc++), so -Wrestrict cannot be
  # an error there.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  # With -fsanitize, GCC's -Wmaybe-uninitialized reports std::optional<std::variant>
  # members of the config declarations as uninitialized (the sanitizer instrumentation
  # defeats its flow analysis; GCC documents the warning as prone to false positives).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_FLAGS MATCHES "-fsanitize")
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
  if(FDEM_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
