fdem_add_test(test_results_writer SOURCES test_results_writer.cpp DEPS fdem_solver_output)

# Opening results in ParaView (docs/results_format.md): where ParaView's pvpython is
# installed (scripts/install-deps.sh --paraview; CI installs it), a reduced adaptive run
# and a packing are opened with its XDMF readers: the parts' names in every frame, point
# and cell counts against results.h5, the broken beams against summary.json. Reading
# needs no display.
find_program(FDEM_PVPYTHON pvpython)
if(FDEM_PVPYTHON)
  add_test(NAME ParaView.RunAndPackingOpenInEveryXdmfReader
           COMMAND ${CMAKE_COMMAND}
                   -DSOLVER=$<TARGET_FILE:solver>
                   -DCOOKER=$<TARGET_FILE:cooker>
                   -DCASE=${PROJECT_SOURCE_DIR}/data/cases/small/02_notched_plate.yaml
                   -DSHELL=${PROJECT_SOURCE_DIR}/data/shells/cube.stl
                   -DOUT=${PROJECT_BINARY_DIR}/test-tmp/paraview_check
                   -DPVPYTHON=${FDEM_PVPYTHON}
                   -DCHECK=${PROJECT_SOURCE_DIR}/scripts/paraview_check.py
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/paraview_check.cmake)
  set_tests_properties(ParaView.RunAndPackingOpenInEveryXdmfReader PROPERTIES LABELS paraview
                       TIMEOUT 600)
else()
  message(STATUS "pvpython not found: the ParaView reader test is left out "
                 "(scripts/install-deps.sh --paraview installs it)")
endif()
