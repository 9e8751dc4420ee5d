# SPDX-License-Identifier: MIT
find_package(doctest REQUIRED)
include(doctest)

# MuJoCo (optional) is the independent peer of tests/test_mjcf.cpp; Debian's CMake config for it
# is broken (missing qhull include folder), so find the header and library directly. Without it,
# or without the CLI, those tests are reported as skipped (SKIP_RETURN_CODE), never as passed;
# IPEND_REQUIRE_ALL_TESTS (the test command) makes either a configure error.
find_path(IPEND_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(IPEND_MUJOCO_LIBRARY mujoco)
if(IPEND_REQUIRE_ALL_TESTS)
  if(NOT (IPEND_MUJOCO_INCLUDE_DIR AND IPEND_MUJOCO_LIBRARY))
    message(FATAL_ERROR "IPEND_REQUIRE_ALL_TESTS: MuJoCo not found (header ${IPEND_MUJOCO_INCLUDE_DIR}, "
                        "library ${IPEND_MUJOCO_LIBRARY}); install libmujoco-dev")
  endif()
  if(NOT TARGET ipend)
    message(FATAL_ERROR "IPEND_REQUIRE_ALL_TESTS: the CLI tests need IPEND_BUILD_CLI=ON")
  endif()
endif()
set(IPEND_SKIP_RETURN_CODE 77)  # tests/main.cpp: skip_test()

# One executable, one source file per algorithm or feature; every TEST_CASE is a CTest test (in
# the sanitizer build every test file, below).
file(GLOB IPEND_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
set(IPEND_TEST_EXECUTABLE_SOURCES ${IPEND_TEST_SOURCES})
# The sanitizer build (Debug, -O0) compiles the two slowest test files at -O1: the swing-up tests
# solve trajectory optimizations and replay each plan four times, the identification tests run
# Gauss–Newton and output-error fits over thousands of samples (-O0 and instrumented: minutes).
# Clang refuses the -O0 precompiled header for an -O1 file: they parse their own. They form an
# object library, whose objects the link line puts first: the linker keeps the first copy of each
# inline function, and with the -O0 unity groups' copies of Eigen's kernels linked first their -O1
# code ran at -O0 speed (instrumented, test_trajectory.cpp 22 s against 2.6 s).
set(IPEND_TESTS_AT_O1 ${CMAKE_CURRENT_SOURCE_DIR}/test_trajectory.cpp ${CMAKE_CURRENT_SOURCE_DIR}/test_identify.cpp)
set(IPEND_TESTS_AT_O1_LIBRARY)
if(CMAKE_BUILD_TYPE STREQUAL "Debug")
  list(REMOVE_ITEM IPEND_TEST_EXECUTABLE_SOURCES ${IPEND_TESTS_AT_O1})
  add_library(ipend_tests_at_o1 OBJECT ${IPEND_TESTS_AT_O1})
  target_compile_options(ipend_tests_at_o1 PRIVATE -O1)
  target_link_libraries(ipend_tests_at_o1 PRIVATE ipend::ipend Boost::headers nlohmann_json::nlohmann_json
                                                  doctest::doctest ipend_control_instances ipend_project_options)
  target_compile_definitions(ipend_tests_at_o1 PRIVATE IPEND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(TARGET ipend)
    target_compile_definitions(ipend_tests_at_o1 PRIVATE IPEND_CLI="$<TARGET_FILE:ipend>")
  endif()
  set(IPEND_TESTS_AT_O1_LIBRARY ipend_tests_at_o1)
endif()
add_executable(ipend_tests main.cpp ${IPEND_TEST_EXECUTABLE_SOURCES})
target_link_libraries(ipend_tests PRIVATE ${IPEND_TESTS_AT_O1_LIBRARY} ipend::ipend Boost::headers nlohmann_json::nlohmann_json
                                          doctest::doctest ipend_control_instances ipend_project_options)
target_compile_definitions(ipend_tests PRIVATE IPEND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET ipend)
  target_compile_definitions(ipend_tests PRIVATE IPEND_CLI="$<TARGET_FILE:ipend>")
  # The tests run the CLI: its binary is a dependency of their link step, not a target
  # dependency (add_dependencies held every test source's compilation until the CLI was linked,
  # so the longest test objects started last: ~15 s of one idle core per build).
  set_property(TARGET ipend_tests APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:ipend>)
endif()
# Eigen (with autodiff), doctest and nlohmann/json are parsed once for all test sources.
target_precompile_headers(ipend_tests PRIVATE <Eigen/Dense> <unsupported/Eigen/AutoDiff> <doctest/doctest.h>
                                              <nlohmann/json.hpp>)
# main.cpp defines DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN before doctest.h: it must not see the PCH.
set_source_files_properties(main.cpp TARGET_DIRECTORY ipend_tests PROPERTIES SKIP_PRECOMPILE_HEADERS ON
                                                                  SKIP_UNITY_BUILD_INCLUSION ON)
# Unity build: the test files instantiate the same algorithms for the same scalar types, and one
# TU compiles each instantiation once (five of them measured: 123 s of CPU apart, 71 s as one).
# Helpers in a test file's anonymous namespace therefore need names of their own across files;
# the CLI tests, whose helpers share names, wrap each file in a namespace named for it and form
# their own group. Two library groups and one CLI group: fewer groups compile each instantiation
# fewer times. Measured at -O2 on 2 cores from the precompiled header to the last group: 308 s
# wall with four library and two CLI groups, 240 s with these three.
set_target_properties(ipend_tests PROPERTIES UNITY_BUILD ${IPEND_UNITY_TESTS} UNITY_BUILD_MODE GROUP)
set(index 0)
foreach(source ${IPEND_TEST_SOURCES})
  get_filename_component(name ${source} NAME)
  if(name MATCHES "^test_cli")
    set(group cli)
  else()
    math(EXPR group "${index} % 2")
    set(group library_${group})
  endif()
  set_source_files_properties(${source} TARGET_DIRECTORY ipend_tests PROPERTIES UNITY_GROUP ${group})
  math(EXPR index "${index} + 1")
endforeach()
if(IPEND_SANITIZE)
  # Under the sanitizers one CTest per test file (doctest's --source-file filter) instead of one
  # per test case: an instrumented process takes ~0.25 s to start, ~70 s of CPU over 300 cases.
  # The files that spawn the CLI or solve swing-ups are the long ones: CTest starts them first.
  # test_guards.cpp holds only the guards' skipped fixtures, which the guard tests below run.
  foreach(source ${IPEND_TEST_SOURCES})
    get_filename_component(name ${source} NAME)
    if(name STREQUAL "test_guards.cpp")
      continue()
    endif()
    # test_identify.cpp's noisy-encoder fit alone is 21 s of that file's 27 s of instrumented
    # time: two CTests, so that the two cores share it (each case still runs once).
    if(name STREQUAL "test_identify.cpp")
      foreach(part "noisy encoders|-tc=identify: noisy*" "the others|-tce=identify: noisy*")
        string(REPLACE "|" ";" part "${part}")
        list(GET part 0 label)
        list(GET part 1 filter)
        add_test(NAME "doctest ${name} ${label}" COMMAND ipend_tests --source-file=*/${name} "${filter}")
        set_tests_properties("doctest ${name} ${label}" PROPERTIES SKIP_RETURN_CODE ${IPEND_SKIP_RETURN_CODE}
                                                                    COST 100)
      endforeach()
      continue()
    endif()
    add_test(NAME "doctest ${name}" COMMAND ipend_tests --source-file=*/${name})
    set_tests_properties("doctest ${name}" PROPERTIES SKIP_RETURN_CODE ${IPEND_SKIP_RETURN_CODE})
    if(name MATCHES "^test_cli|^test_trajectory|^test_identify|^test_derivatives|^test_aba")
      set_tests_properties("doctest ${name}" PROPERTIES COST 100)
    endif()
  endforeach()
else()
  doctest_discover_tests(ipend_tests PROPERTIES SKIP_RETURN_CODE ${IPEND_SKIP_RETURN_CODE})
  # The test cases are checks of the library's results, which the optimization level does not
  # change: -O1 compiles them in ~10 % less time than -O2 (the CLI and the Python module, which
  # the tests also run, stay at the build type's level).
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(ipend_tests PRIVATE -O1)
  endif()
endif()

# tests/main.cpp's guards, each shown to act: a filter that matches nothing fails; a test case
# name with a CTest list separator fails the run (fixture in test_guards.cpp, run only here);
# skip_test() exits with the skip code.
set(IPEND_EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
add_test(NAME "doctest guard: a filter that matches no test case fails"
         COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:ipend_tests> -DARGS=-tc=no-such-case -DCODE=1
                 "-DOUTPUT=no test case matched the filters" -P ${IPEND_EXPECT})
add_test(NAME "doctest guard: a test case name with a semicolon fails the run"
         COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:ipend_tests>
                 "-DARGS=--no-skip|-tc=doctest guard: a name with a CTest list separator*" -DCODE=1
                 "-DOUTPUT=test case name contains one of" -P ${IPEND_EXPECT})
add_test(NAME "doctest guard: skip_test exits with the CTest skip code"
         COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:ipend_tests>
                 "-DARGS=--no-skip|-tc=doctest guard: skip_test exits with the skip code"
                 -DCODE=${IPEND_SKIP_RETURN_CODE} "-DOUTPUT=skipped: the guard's own fixture" -P ${IPEND_EXPECT})

# Allocation checks need EIGEN_RUNTIME_NO_MALLOC before Eigen is included: a separate executable.
# Whether a call allocates is Eigen's counter, not memory safety: the sanitizer build leaves it
# out (its instrumented compile alone took 50 s of the test command).
if(NOT IPEND_SANITIZE)
  add_executable(ipend_no_malloc_tests main.cpp no_malloc.cpp)
  target_link_libraries(ipend_no_malloc_tests PRIVATE ipend::ipend Boost::headers doctest::doctest
                                                      ipend_project_options)
  # Whether a call allocates does not depend on the optimization level (Eigen chooses heap or stack
  # by sizes known at compile time), and this file instantiates every entry point for six model
  # variants: -O1 in the optimized build cuts its compile time by more than half.
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(ipend_no_malloc_tests PRIVATE -O1)
  endif()
  doctest_discover_tests(ipend_no_malloc_tests TEST_PREFIX "no_malloc: "
                         PROPERTIES SKIP_RETURN_CODE ${IPEND_SKIP_RETURN_CODE})
endif()

# The installed package works for a consumer: find_package(ipend CONFIG) in a separate project.
# It checks the install tree and the package config, not our code: the optimized build runs it.
if(IPEND_INSTALL AND NOT IPEND_SANITIZE)
  add_test(NAME downstream_find_package
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/downstream
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/downstream -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/run.cmake)
  set_tests_properties(downstream_find_package PROPERTIES COST 500)
endif()
# The README's usage example is examples/quickstart.cpp (test_readme.cpp checks they agree and
# runs it: its printed M against the closed form). Without the examples (the test command leaves
# the other, slower-to-build ones out) the tests build it themselves.
if(NOT TARGET quickstart)
  add_executable(quickstart ${PROJECT_SOURCE_DIR}/examples/quickstart.cpp)
  target_link_libraries(quickstart PRIVATE ipend::ipend ipend_project_options)
endif()
target_compile_definitions(ipend_tests PRIVATE IPEND_QUICKSTART="$<TARGET_FILE:quickstart>")
set_property(TARGET ipend_tests APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:quickstart>)

if(IPEND_MUJOCO_INCLUDE_DIR AND IPEND_MUJOCO_LIBRARY)
  target_include_directories(ipend_tests SYSTEM PRIVATE ${IPEND_MUJOCO_INCLUDE_DIR})
  target_link_libraries(ipend_tests PRIVATE ${IPEND_MUJOCO_LIBRARY})
  target_compile_definitions(ipend_tests PRIVATE IPEND_HAVE_MUJOCO=1)
endif()

# `ipend equations` through the external tools: the LaTeX compiles with pdflatex (texlive), the
# Octave function runs in Octave and agrees with `ipend eval` (both from cmake/install-deps.sh).
# In a build of your own without them these tests (and test_equations.cpp's Octave case) report
# "skipped" (exit 77), never a silent pass; the test command requires them, and this test fails
# without them (a test, not a configure check: the test command installs them while its first
# build compiles, tests/run.sh).
if(IPEND_REQUIRE_ALL_TESTS)
  add_test(NAME required_tools_installed COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/required_tools.sh)
endif()
if(TARGET ipend)
  # Hostile output names (newlines, quotes, $(...), a leading '-', .partial/.tmp, an input named
  # like a scratch file) through every subcommand that writes: no side effect, no stray file.
  # Under the sanitizers a sample of the names: every command, 5 of the 14 names (the test
  # command's time budget; the optimized build runs them all).
  if(IPEND_SANITIZE)
    set(IPEND_HOSTILE_NAMES sample)
  endif()
  add_test(NAME cli_hostile_output_names
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile_names.sh $<TARGET_FILE:ipend> ${PROJECT_SOURCE_DIR}
                   ${IPEND_HOSTILE_NAMES})
  # Octave and pdflatex execute the exported files: they check what the export means, which does
  # not depend on the build, so only the optimized build runs them. The export's code runs under
  # the sanitizers in test_equations.cpp (every format).
  if(NOT IPEND_SANITIZE)
    # docs/IDENTIFY.md's worked example, end to end; it fails when a field lands more than 3
    # standard errors from the truth.
    add_test(NAME identify_worked_example
             COMMAND bash ${PROJECT_SOURCE_DIR}/examples/identify/run.sh $<TARGET_FILE:ipend>
                     ${CMAKE_CURRENT_BINARY_DIR}/identify_example)
    # docs/ESTIMATION.md's example: the swing-up plan replayed from x and theta encoders through
    # the EKF, a sample late; it fails unless both runs end upright and at rest.
    add_test(NAME output_feedback_example
             COMMAND bash ${PROJECT_SOURCE_DIR}/examples/output_feedback/run.sh $<TARGET_FILE:ipend>
                     ${CMAKE_CURRENT_BINARY_DIR}/output_feedback_example)
    set_tests_properties(output_feedback_example PROPERTIES
                         ENVIRONMENT IPEND_CHECK_DOC=${PROJECT_SOURCE_DIR}/docs/ESTIMATION.md)
    # docs/SWEEPS.md's examples (a region of attraction, two Monte Carlo runs of a swing-up plan):
    # the CLI makes the plan, the Python package sweeps; the docs must quote each summary line.
    if(TARGET ipend_python)
      add_test(NAME sweeps_example
               COMMAND bash ${PROJECT_SOURCE_DIR}/examples/sweeps/run.sh $<TARGET_FILE:ipend>
                       ${PROJECT_BINARY_DIR}/python ${CMAKE_CURRENT_BINARY_DIR}/sweeps_example)
      set_tests_properties(sweeps_example PROPERTIES
                           ENVIRONMENT "IPEND_CHECK_DOC=${PROJECT_SOURCE_DIR}/docs/SWEEPS.md;IPEND_PYTHON=${Python3_EXECUTABLE};PYTHONDONTWRITEBYTECODE=1")
    endif()
    foreach(tool latex octave)
      add_test(NAME equations_${tool}
               COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/equations_tools.sh $<TARGET_FILE:ipend>
                       ${PROJECT_SOURCE_DIR} ${tool})
      set_tests_properties(equations_${tool} PROPERTIES SKIP_RETURN_CODE 77 COST 500)
    endforeach()
    set_tests_properties(identify_worked_example PROPERTIES COST 200)
  endif()
  # The longest single tests start first (a fresh build has no CTest timing record): the last
  # one started otherwise ran alone at the end, 10 to 20 s of one idle core per build.
  set_tests_properties(cli_hostile_output_names PROPERTIES COST 1000)
endif()

# libFuzzer targets over the model-file and number-list parsers, each also a short test; only in
# a Clang build with -DIPEND_FUZZ=ON (option and targets in tests/fuzz/, docs/FUZZING.md).
add_subdirectory(fuzz)

# The repository stands on its own: Markdown links resolve inside it and every "MODEL.md §N"
# citation names a section of docs/MODEL.md (tests/check_docs.py).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME docs_links_and_citations
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_docs.py ${PROJECT_SOURCE_DIR})
  # The layer rule of docs/ARCHITECTURE.md: no header includes one of a higher layer, every
  # header sits in a layer folder, the CLI calls no detail:: function (tests/check_layers.py).
  add_test(NAME architecture_layers
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py ${PROJECT_SOURCE_DIR})
  # The outputs the docs show are what the built CLI prints (marked blocks; --update rewrites them).
  # A check of the docs, not of the code: the optimized build runs it (under the sanitizers the
  # stepper table's 300 000-step runs take 35 s; their output was compared equal once, by hand).
  if(TARGET ipend AND NOT IPEND_SANITIZE)
    add_test(NAME docs_outputs_match_the_cli
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_outputs.py
                     --cli $<TARGET_FILE:ipend> --root ${PROJECT_SOURCE_DIR})
  endif()
elseif(IPEND_REQUIRE_ALL_TESTS)
  message(FATAL_ERROR "IPEND_REQUIRE_ALL_TESTS: tests/check_docs.py needs python3")
endif()
