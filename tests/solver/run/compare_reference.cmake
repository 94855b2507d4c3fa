# Runs the solver on a case into a scratch directory, then compares its output with
# stored reference results (scripts/compare_results.py). ctest calls it as
#   cmake -DSOLVER=<solver> -DCASE=<case.yaml> -DOUT=<scratch dir> -DREFERENCE=<dir>
#         -DPYTHON=<python3> -DCOMPARE=<compare_results.py> [-DTOLERANCE=<option>=<x>]
#         -P compare_reference.cmake
# TOLERANCE: compare_results.py's tolerance option with its value, one argument (e.g.
# --scaled-rtol=1e-8); empty or unset: bitwise comparison.
foreach(var SOLVER CASE OUT REFERENCE PYTHON COMPARE)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "compare_reference.cmake: -D${var}=... is required")
  endif()
endforeach()

# A run that fails before it finishes leaves the previous results of its directory in
# place: start from an empty directory so that only this run's results are compared.
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")
include("${CMAKE_CURRENT_LIST_DIR}/../../run_logged.cmake")
fdem_run_logged("${OUT}/solver.log" "${SOLVER}" run "${CASE}" -o "${OUT}" --threads 1)

set(tolerance)
if(DEFINED TOLERANCE AND NOT TOLERANCE STREQUAL "")
  set(tolerance "${TOLERANCE}")
endif()
execute_process(COMMAND "${PYTHON}" "${COMPARE}" "${REFERENCE}" "${OUT}" ${tolerance}
                RESULT_VARIABLE rc)
if(NOT rc STREQUAL "0")
  message(FATAL_ERROR "compare_results.py ${REFERENCE} ${OUT} ${tolerance} exited with '${rc}' "
                      "(1: the results differ from the reference, 2: bad input)")
endif()
