# SPDX-License-Identifier: MIT
# The benchmark suite: `bench/run.sh` builds and runs it and regenerates docs/PERFORMANCE.md's
# table and docs/perf_*.png. MuJoCo (Debian's libmujoco-dev) is an optional peer.
find_package(benchmark REQUIRED)

add_executable(ipend_bench bench_main.cpp)
target_link_libraries(ipend_bench PRIVATE ipend::ipend Boost::headers benchmark::benchmark
                                          ipend_project_options)

# Debian's mujocoConfig.cmake names a qhull include folder that does not exist: find the library
# and header directly.
find_path(IPEND_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(IPEND_MUJOCO_LIBRARY mujoco)
if(IPEND_MUJOCO_INCLUDE_DIR AND IPEND_MUJOCO_LIBRARY)
  message(STATUS "ipend benchmarks: MuJoCo peer enabled (${IPEND_MUJOCO_LIBRARY})")
  target_include_directories(ipend_bench SYSTEM PRIVATE ${IPEND_MUJOCO_INCLUDE_DIR})
  target_link_libraries(ipend_bench PRIVATE ${IPEND_MUJOCO_LIBRARY})
  target_compile_definitions(ipend_bench PRIVATE IPEND_HAVE_MUJOCO=1)
else()
  message(STATUS "ipend benchmarks: MuJoCo not found, benchmarking ipend alone")
endif()

# Compile-time figure: one translation unit that includes <ipend/ipend.hpp> and calls
# forward dynamics (bench/run.sh times its build at -O2).
add_library(ipend_compile_time OBJECT compile_time.cpp)
target_link_libraries(ipend_compile_time PRIVATE ipend::ipend ipend_project_options)
set_target_properties(ipend_compile_time PROPERTIES EXCLUDE_FROM_ALL ON)

# The swing-up benchmark (docs/SWINGUP.md): the three examples, analytic vs autodiff Jacobians.
add_executable(ipend_bench_swingup bench_swingup.cpp)
target_link_libraries(ipend_bench_swingup PRIVATE ipend::ipend nlohmann_json::nlohmann_json benchmark::benchmark
                                                  ipend_control_instances ipend_project_options)
target_compile_definitions(ipend_bench_swingup PRIVATE IPEND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The identification benchmark (docs/IDENTIFY.md): a double and a triple from 3 runs x 20 s at 1 kHz.
add_executable(ipend_bench_identify bench_identify.cpp)
target_link_libraries(ipend_bench_identify PRIVATE ipend::ipend benchmark::benchmark ipend_project_options)
