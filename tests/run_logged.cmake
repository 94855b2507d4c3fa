# fdem_run_logged(<log> <command> [args...]): runs the command with its output in <log>;
# on a non-zero exit, FATAL_ERROR with the exit code and the last 4,000 characters of the
# log. Included by the scripts that CTest runs with cmake -P.
function(fdem_run_logged log)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_FILE "${log}" ERROR_FILE "${log}")
  if(NOT rc STREQUAL "0")
    file(READ "${log}" text)
    string(LENGTH "${text}" n)
    if(n GREATER 4000)
      math(EXPR from "${n} - 4000")
      string(SUBSTRING "${text}" ${from} -1 text)
    endif()
    list(GET ARGN 0 program)
    message(FATAL_ERROR "${program} exited with '${rc}'; end of ${log}:\n${text}")
  endif()
endfunction()
