# A command that must fail cleanly: exit with EXIT_CODE (not a crash, not another failure) and
# print MESSAGE (a regular expression). WILL_FAIL would pass on a crash too.
#   add_test(NAME ... COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=2 "-DMESSAGE=unknown argument"
#            -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- COMMAND ARGS...)
set(command)
set(found_separator FALSE)
foreach(i RANGE ${CMAKE_ARGC})
  if(found_separator AND i LESS CMAKE_ARGC)
    list(APPEND command "${CMAKE_ARGV${i}}")
  elseif("${CMAKE_ARGV${i}}" STREQUAL "--")
    set(found_separator TRUE)
  endif()
endforeach()
if(NOT command)
  message(FATAL_ERROR "expect_failure: no command after --")
endif()
# Both required: without them any exit, or any output, would pass.
if("${EXIT_CODE}" STREQUAL "" OR "${MESSAGE}" STREQUAL "")
  message(FATAL_ERROR "expect_failure: give -DEXIT_CODE and a non-empty -DMESSAGE")
endif()
execute_process(COMMAND ${command} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err
                TIMEOUT 60)
if(NOT "${code}" STREQUAL "${EXIT_CODE}")
  message(FATAL_ERROR "expect_failure: '${command}' exited '${code}', not ${EXIT_CODE}:\n${out}${err}")
endif()
if(NOT "${out}${err}" MATCHES "${MESSAGE}")
  message(FATAL_ERROR "expect_failure: '${command}' did not print '${MESSAGE}':\n${out}${err}")
endif()
