# SPDX-License-Identifier: MIT
find_package(doctest REQUIRED)
include(doctest)

# One executable, one source file per algorithm or feature; every TEST_CASE is a CTest test.
file(GLOB IPEND_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(ipend_tests main.cpp ${IPEND_TEST_SOURCES})
target_link_libraries(ipend_tests PRIVATE ipend::ipend Boost::headers nlohmann_json::nlohmann_json
                                          doctest::doctest ipend_control_instances ipend_project_options)
target_compile_definitions(ipend_tests PRIVATE IPEND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET ipend_cli)
  target_compile_definitions(ipend_tests PRIVATE IPEND_CLI="$<TARGET_FILE:ipend_cli>")
  add_dependencies(ipend_tests ipend_cli)
endif()
# Eigen (with autodiff), doctest and nlohmann/json are parsed once for all test sources.
target_precompile_headers(ipend_tests PRIVATE <Eigen/Dense> <unsupported/Eigen/AutoDiff> <doctest/doctest.h>
                                              <nlohmann/json.hpp>)
# main.cpp defines DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN before doctest.h: it must not see the PCH.
set_source_files_properties(main.cpp TARGET_DIRECTORY ipend_tests PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
doctest_discover_tests(ipend_tests)

# Allocation checks need EIGEN_RUNTIME_NO_MALLOC before Eigen is included: a separate executable.
add_executable(ipend_no_malloc_tests main.cpp no_malloc.cpp)
target_link_libraries(ipend_no_malloc_tests PRIVATE ipend::ipend Boost::headers doctest::doctest
                                                    ipend_project_options)
doctest_discover_tests(ipend_no_malloc_tests TEST_PREFIX "no_malloc: ")

# The installed package works for a consumer: find_package(ipend CONFIG) in a separate project.
if(IPEND_INSTALL)
  add_test(NAME downstream_find_package
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/downstream
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/downstream -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/run.cmake)
endif()
# The README's usage example is examples/quickstart.cpp (test_readme.cpp checks they agree): it
# runs. Without the examples (the test command leaves the other, slower-to-build ones out) the
# tests build it themselves.
if(NOT TARGET quickstart)
  add_executable(quickstart ${PROJECT_SOURCE_DIR}/examples/quickstart.cpp)
  target_link_libraries(quickstart PRIVATE ipend::ipend ipend_project_options)
endif()
add_test(NAME example_quickstart COMMAND quickstart)

# MuJoCo (optional) is the independent peer of tests/test_mjcf.cpp; Debian's CMake config for it
# is broken (missing qhull include folder), so find the header and library directly.
find_path(IPEND_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(IPEND_MUJOCO_LIBRARY mujoco)
if(IPEND_MUJOCO_INCLUDE_DIR AND IPEND_MUJOCO_LIBRARY)
  target_include_directories(ipend_tests SYSTEM PRIVATE ${IPEND_MUJOCO_INCLUDE_DIR})
  target_link_libraries(ipend_tests PRIVATE ${IPEND_MUJOCO_LIBRARY})
  target_compile_definitions(ipend_tests PRIVATE IPEND_HAVE_MUJOCO=1)
endif()

# `ipend equations` through the external tools: the LaTeX compiles with pdflatex (texlive, from
# cmake/install-deps.sh), the Octave function runs in Octave and agrees with `ipend eval`. Octave is
# not installed by install-deps.sh (its ~130 packages cost minutes of CI): without it the test
# reports "skipped" (exit 77), never a silent pass.
if(TARGET ipend_cli)
  foreach(tool latex octave)
    add_test(NAME equations_${tool}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/equations_tools.sh $<TARGET_FILE:ipend_cli>
                     ${PROJECT_SOURCE_DIR} ${tool})
    set_tests_properties(equations_${tool} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()
