# SPDX-License-Identifier: MIT
# The remote robot client: plain C++ and POSIX sockets, no Hapticon library. Built with the
# project and on its own:
#   cmake -S examples/remote_robot_client -B build/remote_robot && cmake --build build/remote_robot
cmake_minimum_required(VERSION 3.22)
if(NOT PROJECT_NAME)
  project(remote_robot_client LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
endif()
add_executable(remote_robot_client remote_robot_client.cpp)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(remote_robot_client PRIVATE -Wall -Wextra -Wpedantic -Werror)
endif()
