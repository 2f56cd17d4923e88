# SPDX-License-Identifier: MIT
# hapticon::core: no Qt, ever. Eigen, the standard library and nlohmann_json only.
file(GLOB_RECURSE core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
hapticon_library(hapticon_core ALIAS hapticon::core
  SOURCES ${core_sources}
  DEPS Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# Private headers shared between subsystems (src/<subsystem>/*_detail.hpp) are included as
# "<subsystem>/<name>.hpp".
target_include_directories(hapticon_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(hapticon_core PUBLIC
  HAPTICON_DEFAULT_RESOURCE_DIR="${HAPTICON_RESOURCE_DIR}")
if(HAPTICON_EIGEN_NO_MALLOC_CHECK)
  # Every user of core sees the same Eigen configuration; the engine forbids Eigen allocation
  # around each cycle (engine_cycle.cpp), and eigen_assert aborts on one (assertions on: Debug).
  target_compile_definitions(hapticon_core PUBLIC EIGEN_RUNTIME_NO_MALLOC
                                                  HAPTICON_EIGEN_NO_MALLOC_CHECK)
endif()
