# SPDX-License-Identifier: MIT
find_package(CLI11 REQUIRED)
# One source file per subcommand (cmd_*.cpp); each registers itself with commands.hpp.
file(GLOB IPEND_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(ipend main.cpp ${IPEND_CLI_SOURCES})
target_compile_definitions(ipend PRIVATE IPEND_VERSION="${PROJECT_VERSION}")
target_link_libraries(ipend PRIVATE ipend::ipend Boost::headers nlohmann_json::nlohmann_json CLI11::CLI11
                                        ipend_control_instances ipend_project_options)
# Unity build: the subcommands instantiate the same model, JSON and simulation code; two batches
# compile each instantiation twice instead of nine times and keep both cores busy. Each file's
# anonymous namespace sits in a namespace named for the file, so the batches see no clashes.
set_target_properties(ipend PROPERTIES UNITY_BUILD ${IPEND_UNITY_TESTS} UNITY_BUILD_BATCH_SIZE 5)
