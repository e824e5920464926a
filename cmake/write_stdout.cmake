# Runs a command and writes what it prints to a file, which appears whole or not at all
# (the manual page and the shell completions that `vkpick` writes of itself at build time):
#   cmake -P write_stdout.cmake FILE COMMAND [ARG...]
# A command that fails fails the build.
set(command "")
math(EXPR last "${CMAKE_ARGC} - 1")
foreach(i RANGE 4 ${last})
  list(APPEND command "${CMAKE_ARGV${i}}")
endforeach()
set(out "${CMAKE_ARGV3}")
execute_process(COMMAND ${command} OUTPUT_FILE "${out}.tmp" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  file(REMOVE "${out}.tmp")
  message(FATAL_ERROR "write_stdout.cmake: `${command}` failed (${rc})")
endif()
file(RENAME "${out}.tmp" "${out}")
