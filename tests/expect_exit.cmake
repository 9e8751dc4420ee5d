# SPDX-License-Identifier: MIT
# cmake -DPROGRAM=... -DARGS=a|b|c -DCODE=n -DOUTPUT=regex -P expect_exit.cmake: passes when the
# program exits with code CODE and its output (stdout and stderr) matches OUTPUT. For the tests of
# tests/main.cpp's guards, which must make a run fail (or be skipped) for the right reason.
string(REPLACE "|" ";" args "${ARGS}")
execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=IPEND_TEST_RECORD_DIR ${PROGRAM} ${args}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc STREQUAL CODE)
  message(FATAL_ERROR "expected exit code ${CODE}, got ${rc}; output:\n${out}")
endif()
if(NOT out MATCHES "${OUTPUT}")
  message(FATAL_ERROR "output does not match '${OUTPUT}':\n${out}")
endif()
message(STATUS "exit code ${rc} and output as expected")
