# SPDX-License-Identifier: MIT
# The sphere client: plain C++ and POSIX sockets, no Hapticon library. Built with the project
# (examples/CMakeLists.txt) and on its own:
#   cmake -S examples/sphere_client -B build/sphere && cmake --build build/sphere
cmake_minimum_required(VERSION 3.22)
if(NOT PROJECT_NAME)
  project(sphere_client LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
endif()
add_executable(sphere_client sphere_client.cpp)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(sphere_client PRIVATE -Wall -Wextra -Wpedantic -Werror)
endif()
