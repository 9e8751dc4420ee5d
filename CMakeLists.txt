# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.25)
project(ipend VERSION 0.1.0 DESCRIPTION "Exact, fast equations of motion of a cart carrying n pendulum links"
        LANGUAGES CXX)

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(IPEND_TOP_LEVEL ON)
else()
  set(IPEND_TOP_LEVEL OFF)
endif()

option(IPEND_BUILD_TESTS "Build the ipend tests" ${IPEND_TOP_LEVEL})
option(IPEND_BUILD_CLI "Build the ipend command-line tool" ${IPEND_TOP_LEVEL})
option(IPEND_BUILD_EXAMPLES "Build the ipend example programs" ${IPEND_TOP_LEVEL})
option(IPEND_BUILD_BENCHMARKS "Build the ipend benchmarks (needs Google Benchmark)" OFF)
option(IPEND_SANITIZE "Build our own targets with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(IPEND_INSTALL "Generate the install target" ${IPEND_TOP_LEVEL})
option(IPEND_UNITY_TESTS "Compile the tests and the CLI in a few unity batches (faster full builds)" ON)
option(IPEND_BUILD_PYTHON "Build the Python package (pybind11 + numpy; skipped when they are missing)" ${IPEND_TOP_LEVEL})
option(IPEND_REQUIRE_ALL_TESTS
       "A test dependency that is missing (the CLI, MuJoCo) is a configure error, not a skipped test" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES AND IPEND_TOP_LEVEL)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# The library: header-only, Eigen only. ipend/integration/simulate.hpp also needs Boost.Odeint (headers).
# The target is ipend_headers (exported and aliased as ipend::ipend), so that `ipend` names the
# command-line tool: `cmake --build build --target ipend` builds build/src/ipend.
add_library(ipend_headers INTERFACE)
add_library(ipend::ipend ALIAS ipend_headers)
set_target_properties(ipend_headers PROPERTIES EXPORT_NAME ipend)
target_include_directories(ipend_headers INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ipend_headers INTERFACE Eigen3::Eigen)
target_compile_features(ipend_headers INTERFACE cxx_std_17)

# Flags for our own targets only; nothing here reaches consumers of ipend::ipend.
add_library(ipend_project_options INTERFACE)
target_compile_options(ipend_project_options INTERFACE -Wall -Wextra -Wpedantic -Werror)
# IPEND_UBSAN_SKIP names UndefinedBehaviorSanitizer checks to leave out (-fno-sanitize=LIST); by
# default none. The test command leaves out three whose faults its build catches otherwise
# (tests/run.sh says which and why): they cost a quarter of its instrumented build time.
set(IPEND_UBSAN_SKIP "" CACHE STRING "UBSan checks left out of an IPEND_SANITIZE build (comma list)")
if(IPEND_SANITIZE)
  set(IPEND_SANITIZE_FLAGS -fsanitize=address,undefined)
  if(IPEND_UBSAN_SKIP)
    list(APPEND IPEND_SANITIZE_FLAGS -fno-sanitize=${IPEND_UBSAN_SKIP})
  endif()
  target_compile_options(ipend_project_options INTERFACE ${IPEND_SANITIZE_FLAGS}
                                                         -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(ipend_project_options INTERFACE ${IPEND_SANITIZE_FLAGS})
endif()

if(IPEND_BUILD_CLI OR IPEND_BUILD_EXAMPLES OR IPEND_BUILD_TESTS OR IPEND_BUILD_BENCHMARKS)
  find_package(Boost 1.74 REQUIRED)
  find_package(nlohmann_json 3.10 REQUIRED)
endif()

# ipend/control/lqr.hpp's and linearize.hpp's double instantiations, compiled once (two files, built
# in parallel) and linked into our own programs, which declare them extern (a minute of compile
# time per including file otherwise).
if(IPEND_BUILD_CLI OR IPEND_BUILD_EXAMPLES OR IPEND_BUILD_TESTS OR IPEND_BUILD_BENCHMARKS)
  # identify_instances.cpp and trajectory_instances.cpp first: the linker keeps the first copy of
  # each inline function (Eigen's kernels are in every object), and in the Debug build those two
  # alone are -O1: listed after the -O0 control instances, the fits ran on their -O0 Eigen
  # products, 5 times slower under the sanitizers (test_identify.cpp: 126 s against 26 s).
  add_library(ipend_control_instances OBJECT src/identify_instances.cpp src/trajectory_instances.cpp
                                             src/control_instances.cpp src/linearize_instances.cpp)
  target_link_libraries(ipend_control_instances PUBLIC ipend::ipend PRIVATE ipend_project_options)
  target_compile_definitions(ipend_control_instances INTERFACE IPEND_EXTERN_CONTROL IPEND_EXTERN_IDENTIFY)
  # The identification tests run it over 60 000 samples: 5 min under the sanitizers at -O0.
  if(CMAKE_BUILD_TYPE STREQUAL "Debug")
    set_source_files_properties(src/identify_instances.cpp src/trajectory_instances.cpp
                                TARGET_DIRECTORY ipend_control_instances PROPERTIES COMPILE_OPTIONS -O1)
  endif()
endif()

# Before src/ and tests/: it chooses the Python interpreter (one that has numpy) for both.
if(IPEND_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(IPEND_BUILD_CLI)
  add_subdirectory(src)
endif()
if(IPEND_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(IPEND_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(IPEND_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

if(IPEND_INSTALL)
  include(CMakePackageConfigHelpers)
  install(DIRECTORY include/ipend DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS ipend_headers EXPORT ipendTargets)
  install(EXPORT ipendTargets NAMESPACE ipend:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ipend)
  configure_package_config_file(cmake/ipendConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/ipendConfig.cmake
                                INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ipend)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ipendConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ipendConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/ipendConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ipend)
  if(TARGET ipend)
    install(TARGETS ipend RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endif()
