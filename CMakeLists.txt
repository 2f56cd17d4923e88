# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.25)
project(Hapticon VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Operator console for 7-DoF delta-based haptic devices")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(HAPTICON_WERROR "Treat compiler warnings as errors" OFF)
option(HAPTICON_BUILD_UI "Build the Qt console (needs Qt 6)" ON)
option(HAPTICON_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HAPTICON_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" ON)
option(HAPTICON_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HAPTICON_EIGEN_NO_MALLOC_CHECK
       "Eigen aborts on any heap allocation inside an engine cycle (needs assertions: Debug)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(HapticonHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

# The DDS transport (stream/dds, hapticon::dds): the state on ROS 2 topics over Eclipse Cyclone
# DDS. On by default when Cyclone DDS is found; forcing it on without the package is an error.
find_package(CycloneDDS QUIET CONFIG)
if(CycloneDDS_FOUND)
  set(hapticon_dds_default ON)
else()
  set(hapticon_dds_default OFF)
endif()
option(HAPTICON_WITH_DDS "Build the DDS transport (ROS 2 topics; needs Cyclone DDS)"
       ${hapticon_dds_default})
if(HAPTICON_WITH_DDS AND NOT CycloneDDS_FOUND)
  message(FATAL_ERROR "HAPTICON_WITH_DDS is ON but Cyclone DDS was not found: install "
                      "cyclonedds-dev and cyclonedds-tools (scripts/install-deps.sh), or "
                      "configure with -DHAPTICON_WITH_DDS=OFF")
endif()
if(HAPTICON_WITH_DDS)
  message(STATUS "DDS transport: ON (Cyclone DDS ${CycloneDDS_VERSION})")
elseif(CycloneDDS_FOUND)
  message(STATUS "DDS transport: OFF (HAPTICON_WITH_DDS=OFF)")
else()
  message(STATUS "DDS transport: OFF (Cyclone DDS not found: install cyclonedds-dev and "
                 "cyclonedds-tools, scripts/install-deps.sh, to build it)")
endif()

# Where the reference device description lives, for tools run from the build tree.
set(HAPTICON_RESOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/resources)

# hapticon::version: generated/hapticon/version.hpp (kVersion, kGitCommit, kVersionLine). It is
# written at configure time and re-checked on every build, so a new commit or a change to a
# tracked file shows in --version without reconfiguring.
set(hapticon_version_header ${CMAKE_CURRENT_BINARY_DIR}/generated/hapticon/version.hpp)
set(hapticon_version_command ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
    -DOUTPUT=${hapticon_version_header} -DVERSION=${PROJECT_VERSION}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/HapticonVersion.cmake)
execute_process(COMMAND ${hapticon_version_command} COMMAND_ERROR_IS_FATAL ANY)
add_custom_target(hapticon_version_header COMMAND ${hapticon_version_command}
                  BYPRODUCTS ${hapticon_version_header} VERBATIM)
add_library(hapticon_version INTERFACE)
add_library(hapticon::version ALIAS hapticon_version)
target_include_directories(hapticon_version INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_dependencies(hapticon_version hapticon_version_header)

add_subdirectory(core)
add_subdirectory(device)
add_subdirectory(stream)
if(HAPTICON_BUILD_UI)
  find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets Charts Concurrent)
  find_package(Qt6 6.4 QUIET COMPONENTS DataVisualization)
  add_subdirectory(ui)
endif()
find_package(CLI11 2.1 REQUIRED)
add_subdirectory(app)
# A stand-alone client of the streams (no Hapticon library): the round-trip test runs it.
add_subdirectory(examples/sphere_client)
# The stand-alone remote robot (no Hapticon library): a CLI test runs it.
add_subdirectory(examples/remote_robot_client)

if(HAPTICON_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(HAPTICON_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
add_subdirectory(packaging)
