# SPDX-License-Identifier: MIT
# The Python package `ipend` (docs/PYTHON.md): the pybind11 extension ipend/_ipend.*.so next to
# the package's Python files, so that <build>/python is importable (PYTHONPATH=<build>/python).

# Not under the sanitizers: an ASan-instrumented extension loads only into an interpreter started
# with the ASan runtime preloaded (docs/PYTHON.md); the library code it calls is tested there.
if(IPEND_SANITIZE)
  message(STATUS "ipend: the Python package is not built with IPEND_SANITIZE (see docs/PYTHON.md)")
  return()
endif()

# The interpreter: -DPython3_EXECUTABLE wins; otherwise the first of `python3` on PATH and
# /usr/bin/python3 that imports numpy (a pyenv python3 on PATH often has no numpy, Debian's has).
if(NOT Python3_EXECUTABLE)
  find_program(IPEND_PATH_PYTHON3 NAMES python3 NO_CACHE)
  foreach(candidate ${IPEND_PATH_PYTHON3} /usr/bin/python3)
    if(EXISTS "${candidate}")
      execute_process(COMMAND "${candidate}" -c "import numpy" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
      if(rc EQUAL 0)
        set(Python3_EXECUTABLE "${candidate}" CACHE FILEPATH "Python interpreter (with numpy) for the ipend package")
        break()
      endif()
    endif()
  endforeach()
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
if(Python3_FOUND AND Python3_NumPy_FOUND)  # else pybind11 would search (and fail) on its own
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT (Python3_FOUND AND Python3_NumPy_FOUND AND pybind11_FOUND))
  string(CONCAT why "Python3 ${Python3_EXECUTABLE} (development files: ${Python3_Development.Module_FOUND}, "
                    "numpy: ${Python3_NumPy_FOUND}), pybind11: ${pybind11_FOUND}")
  if(IPEND_REQUIRE_ALL_TESTS OR IPEND_PYTHON_REQUIRED)
    message(FATAL_ERROR "IPEND_BUILD_PYTHON: missing ${why}; install python3-dev python3-numpy pybind11-dev "
                        "(cmake/install-deps.sh) or pass -DPython3_EXECUTABLE=<a python3 with numpy>")
  endif()
  message(STATUS "ipend: the Python package is not built: ${why}")
  return()
endif()

if(NOT TARGET ipend_control_instances)
  find_package(Boost 1.74 REQUIRED)
  find_package(nlohmann_json 3.10 REQUIRED)
  add_library(ipend_control_instances OBJECT ${PROJECT_SOURCE_DIR}/src/trajectory_instances.cpp
                                             ${PROJECT_SOURCE_DIR}/src/control_instances.cpp
                                             ${PROJECT_SOURCE_DIR}/src/linearize_instances.cpp
                                             ${PROJECT_SOURCE_DIR}/src/identify_instances.cpp)
  target_link_libraries(ipend_control_instances PUBLIC ipend::ipend PRIVATE ipend_project_options)
  target_compile_definitions(ipend_control_instances INTERFACE IPEND_EXTERN_CONTROL IPEND_EXTERN_IDENTIFY)
endif()
# Its objects go into a shared module as well as into executables.
set_target_properties(ipend_control_instances PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Two translation units, compiled in parallel (NO_EXTRAS: no LTO, whose link step costs more
# than it gains here): the model's bindings (JSON, simulation, control, identification:
# identify.hpp) and the batched kernels and environment cores (fixed-size models).
pybind11_add_module(ipend_python MODULE NO_EXTRAS module.cpp batch.cpp sweep.cpp)
set_target_properties(ipend_python PROPERTIES OUTPUT_NAME _ipend LIBRARY_OUTPUT_DIRECTORY
                                              ${CMAKE_CURRENT_BINARY_DIR}/ipend)
target_link_libraries(ipend_python PRIVATE ipend::ipend Boost::headers nlohmann_json::nlohmann_json
                                           Python3::NumPy ipend_control_instances ipend_project_options)
find_package(Threads REQUIRED)
target_link_libraries(ipend_python PRIVATE Threads::Threads)

# The package's Python files, copied next to the extension (re-copied when they change).
file(GLOB IPEND_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ipend/*.py)
foreach(src ${IPEND_PY_SOURCES})
  get_filename_component(name ${src} NAME)
  configure_file(${src} ${CMAKE_CURRENT_BINARY_DIR}/ipend/${name} COPYONLY)
endforeach()
# The example model files as package data (ipend.models; setup.py ships them too).
file(GLOB IPEND_MODEL_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/models/*.json)
foreach(src ${IPEND_MODEL_FILES})
  get_filename_component(name ${src} NAME)
  configure_file(${src} ${CMAKE_CURRENT_BINARY_DIR}/ipend/model_files/${name} COPYONLY)
endforeach()

# pytest (tests/python) with PYTHONPATH=<build>/python (and no __pycache__ in the sources); the
# C++ reference values come from ipend_py_reference, which calls the library directly.
if(IPEND_BUILD_TESTS)
  enable_testing()  # this directory is added before the top level's enable_testing()
  add_executable(ipend_py_reference ${PROJECT_SOURCE_DIR}/tests/python/reference.cpp)
  target_link_libraries(ipend_py_reference PRIVATE ipend::ipend Boost::headers nlohmann_json::nlohmann_json
                                                   ipend_control_instances ipend_project_options)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT rc EQUAL 0)
    if(IPEND_REQUIRE_ALL_TESTS)
      message(FATAL_ERROR "IPEND_REQUIRE_ALL_TESTS: ${Python3_EXECUTABLE} has no pytest (python3-pytest)")
    endif()
    message(STATUS "ipend: no pytest for ${Python3_EXECUTABLE}: the Python tests are not registered")
  else()
    # Dask (python3-distributed) runs the sweeps' LocalCluster and scheduler tests; without it
    # they are skipped, which the test command does not accept.
    execute_process(COMMAND ${Python3_EXECUTABLE} -c "import distributed" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
    if(NOT rc EQUAL 0 AND IPEND_REQUIRE_ALL_TESTS)
      message(FATAL_ERROR "IPEND_REQUIRE_ALL_TESTS: ${Python3_EXECUTABLE} has no Dask (python3-distributed)")
    endif()
    file(GLOB IPEND_PY_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
    foreach(t ${IPEND_PY_TESTS})
      get_filename_component(name ${t} NAME_WE)
      add_test(NAME python_${name}
               COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
               WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
      set_tests_properties(python_${name} PROPERTIES
        ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};IPEND_PY_REFERENCE=$<TARGET_FILE:ipend_py_reference>;IPEND_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
    endforeach()
    # The sweeps' tests start a scheduler, workers and a LocalCluster (~14 s): CTest starts them early.
    if(TEST python_test_sweep)
      set_tests_properties(python_test_sweep PROPERTIES COST 300)
    endif()
  endif()
endif()
