# Runs the solver on a reduced adaptive case and the cooker on a small shell into a
# scratch directory, then opens both with ParaView's XDMF readers
# (scripts/paraview_check.py). ctest calls it as
#   cmake -DSOLVER=<solver> -DCOOKER=<cooker> -DCASE=<case.yaml> -DSHELL=<shell.stl>
#         -DOUT=<scratch dir> -DPVPYTHON=<pvpython> -DCHECK=<paraview_check.py>
#         -P paraview_check.cmake
foreach(var SOLVER COOKER CASE SHELL OUT PVPYTHON CHECK)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "paraview_check.cmake: -D${var}=... is required")
  endif()
endforeach()

file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")
include("${CMAKE_CURRENT_LIST_DIR}/../../run_logged.cmake")
fdem_run_logged("${OUT}/solver.log" "${SOLVER}" run "${CASE}" -o "${OUT}/run" --threads 1)
fdem_run_logged("${OUT}/cooker.log" "${COOKER}" --shell "${SHELL}" --radius-mean 0.001
                --radius-spread 0.2 --seed 1 -o "${OUT}/pack.h5")
fdem_run_logged("${OUT}/paraview_check.log" "${PVPYTHON}" "${CHECK}" "${OUT}/run"
                "${OUT}/pack.xdmf")
file(READ "${OUT}/paraview_check.log" text)
string(REGEX MATCHALL "(ok|FAIL)  [^\n]*" lines "${text}")
string(REPLACE ";" "\n" lines "${lines}")
message(STATUS "${lines}")
