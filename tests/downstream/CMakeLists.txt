# SPDX-License-Identifier: MIT
# A consumer of an installed ipend: find_package, link ipend::ipend, nothing else.
cmake_minimum_required(VERSION 3.25)
project(ipend_downstream LANGUAGES CXX)
find_package(ipend 0.1 CONFIG REQUIRED)
add_executable(downstream main.cpp)
target_link_libraries(downstream PRIVATE ipend::ipend)
