# SPDX-License-Identifier: MIT
find_package(CLI11 REQUIRED)
# One source file per subcommand (cmd_*.cpp); each registers itself with commands.hpp.
file(GLOB IPEND_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(ipend main.cpp ${IPEND_CLI_SOURCES})
target_compile_definitions(ipend PRIVATE IPEND_VERSION="${PROJECT_VERSION}")
target_link_libraries(ipend PRIVATE ipend::ipend Boost::headers nlohmann_json::nlohmann_json CLI11::CLI11
                                        ipend_control_instances ipend_project_options)
