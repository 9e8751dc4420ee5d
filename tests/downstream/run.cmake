# SPDX-License-Identifier: MIT
# Installs the built ipend into a scratch prefix, then configures, builds and runs the downstream
# project against it with find_package(ipend CONFIG). Inputs: BUILD_DIR, SOURCE_DIR, WORK_DIR.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
# The README's install step puts the command-line tool in <prefix>/bin (when it was built).
if(EXISTS ${BUILD_DIR}/src/ipend)
  execute_process(COMMAND ${WORK_DIR}/prefix/bin/ipend --version RESULT_VARIABLE rc OUTPUT_VARIABLE out)
  if(rc OR NOT out MATCHES "^ipend [0-9]+\\.[0-9]+\\.[0-9]+")
    message(FATAL_ERROR "installed <prefix>/bin/ipend --version failed (${rc}): ${out}")
  endif()
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "downstream configure failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "downstream build failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/downstream RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "downstream program failed: ${rc}")
endif()
