# SPDX-License-Identifier: MIT
# Every examples/*.cpp is one example program of the same name.
# Only the programs that use the control layer link its precompiled instantiations
# (ipend_control_instances, ~100 s of CPU to compile): the main job's programs (fig5_models …
# fig8_directions, animation_script) use none of it, and without the IPEND_EXTERN_CONTROL
# declarations a new program that does still builds, instantiating what it uses itself.
set(IPEND_CONTROL_EXAMPLES control_balance control_region swingup)
file(GLOB IPEND_EXAMPLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source IN LISTS IPEND_EXAMPLE_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ipend::ipend Boost::headers nlohmann_json::nlohmann_json
                                        ipend_project_options)
  if(name IN_LIST IPEND_CONTROL_EXAMPLES)
    target_link_libraries(${name} PRIVATE ipend_control_instances)
  endif()
  target_compile_definitions(${name} PRIVATE IPEND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
