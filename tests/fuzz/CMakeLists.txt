# SPDX-License-Identifier: MIT
# libFuzzer targets (docs/FUZZING.md): Clang only, always with AddressSanitizer and
# UndefinedBehaviorSanitizer. With IPEND_FUZZ=ON each target is also a CTest entry that runs a
# fixed number of inputs over its seed corpus (copied to a scratch folder, which libFuzzer extends)
# and over tests/fuzz/regressions/, so that the test command exercises them in seconds.
option(IPEND_FUZZ "Build the libFuzzer targets (Clang) and run each briefly as a test" OFF)
if(NOT IPEND_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "IPEND_FUZZ needs Clang (libFuzzer, Debian's libclang-rt-dev); "
                      "configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

# Runs per CTest entry: each takes at most 20 s (the CLI inputs' at most 15 s) at -O0 -g1 under
# ASan+UBSan on the loaded 2-core development machine (docs/FUZZING.md has the measured times).
set(IPEND_FUZZ_RUNS_MODEL_FILE 6000 CACHE STRING "inputs fuzz_model_file runs as a test")
set(IPEND_FUZZ_RUNS_NUMBER_LIST 100000 CACHE STRING "inputs fuzz_number_list runs as a test")
set(IPEND_FUZZ_RUNS_CLI_INPUTS 12000 CACHE STRING "inputs fuzz_cli_inputs runs as a test")

set(IPEND_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

add_executable(fuzz_model_file fuzz_model_file.cpp)
target_link_libraries(fuzz_model_file PRIVATE ipend::ipend nlohmann_json::nlohmann_json ipend_project_options)
target_compile_options(fuzz_model_file PRIVATE ${IPEND_FUZZ_FLAGS})
target_link_options(fuzz_model_file PRIVATE ${IPEND_FUZZ_FLAGS})

set(IPEND_FUZZ_RUN ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
add_test(NAME "fuzz: model file parser"
         COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:fuzz_model_file>
                 -DSEEDS=${PROJECT_SOURCE_DIR}/examples/models -DSEED_GLOB=*.json
                 -DREGRESSIONS=${CMAKE_CURRENT_SOURCE_DIR}/regressions/model_file
                 -DDICT=${CMAKE_CURRENT_SOURCE_DIR}/model_file.dict
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/corpus_model_file -DRUNS=${IPEND_FUZZ_RUNS_MODEL_FILE}
                 -P ${IPEND_FUZZ_RUN})

add_executable(fuzz_number_list fuzz_number_list.cpp)
target_include_directories(fuzz_number_list PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(fuzz_number_list PRIVATE ipend::ipend ipend_project_options)
target_compile_options(fuzz_number_list PRIVATE ${IPEND_FUZZ_FLAGS})
target_link_options(fuzz_number_list PRIVATE ${IPEND_FUZZ_FLAGS})
add_test(NAME "fuzz: number list parser"
         COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:fuzz_number_list>
                 -DSEEDS=${CMAKE_CURRENT_SOURCE_DIR}/seeds/number_list -DSEED_GLOB=*
                 -DREGRESSIONS=${CMAKE_CURRENT_SOURCE_DIR}/regressions/number_list
                 -DDICT=${CMAKE_CURRENT_SOURCE_DIR}/number_list.dict
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/corpus_number_list -DRUNS=${IPEND_FUZZ_RUNS_NUMBER_LIST}
                 -P ${IPEND_FUZZ_RUN})

# The CLI's option values (its real()/whole() transforms under CLI11, number lists, equilibrium
# names) and file contents (run CSVs, plans, the CSV dialect): header-only code of src/ and
# include/ipend/, none of the cmd_*.cpp files.
find_package(CLI11 REQUIRED)
add_executable(fuzz_cli_inputs fuzz_cli_inputs.cpp)
target_include_directories(fuzz_cli_inputs PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(fuzz_cli_inputs PRIVATE ipend::ipend nlohmann_json::nlohmann_json CLI11::CLI11
                                              ipend_project_options)
target_compile_options(fuzz_cli_inputs PRIVATE ${IPEND_FUZZ_FLAGS})
target_link_options(fuzz_cli_inputs PRIVATE ${IPEND_FUZZ_FLAGS})
add_test(NAME "fuzz: CLI option values and file contents"
         COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:fuzz_cli_inputs>
                 -DSEEDS=${CMAKE_CURRENT_SOURCE_DIR}/seeds/cli_inputs -DSEED_GLOB=*
                 -DREGRESSIONS=${CMAKE_CURRENT_SOURCE_DIR}/regressions/cli_inputs
                 -DDICT=${CMAKE_CURRENT_SOURCE_DIR}/cli_inputs.dict
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/corpus_cli_inputs -DRUNS=${IPEND_FUZZ_RUNS_CLI_INPUTS}
                 -P ${IPEND_FUZZ_RUN})
