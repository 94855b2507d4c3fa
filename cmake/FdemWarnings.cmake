# Warnings apply to our targets only; dependency headers come in as SYSTEM
# (imported targets), so -Werror never trips on CGAL, Eigen or HDF5 code.
function(fdem_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local
                                           -Wno-unknown-pragmas)
  if(FDEM_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
