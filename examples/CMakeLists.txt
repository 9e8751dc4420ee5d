# SPDX-License-Identifier: MIT
# Every examples/*.cpp is one example program of the same name.
file(GLOB IPEND_EXAMPLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source IN LISTS IPEND_EXAMPLE_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ipend::ipend Boost::headers nlohmann_json::nlohmann_json
                                        ipend_control_instances ipend_project_options)
  target_compile_definitions(${name} PRIVATE IPEND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
