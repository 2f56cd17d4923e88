# SPDX-License-Identifier: MIT
# hapticon::dds: the device's state on DDS topics with ROS 2's names and types (rt/hapticon/...),
# and wrench commands from a DDS topic, over Eclipse Cyclone DDS. Built with HAPTICON_WITH_DDS.
# The types come from idl/hapticon_ros2.idl through Cyclone's IDL compiler (idlc), as C. No Qt.
enable_language(C)
idlc_generate(TARGET hapticon_dds_idl
  FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/hapticon_ros2.idl
  DEFAULT_EXTENSIBILITY final)
# The generated C (type descriptors) in a library of its own: it is not Hapticon's code, so it
# gets none of the project's C++ warning flags. hapticon_dds_types also serves the tests, which
# read the topics with Cyclone's C API directly.
add_library(hapticon_dds_types STATIC)
target_link_libraries(hapticon_dds_types PRIVATE hapticon_dds_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(hapticon_dds_types PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
set_target_properties(hapticon_dds_types PROPERTIES POSITION_INDEPENDENT_CODE ON)

file(GLOB dds_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
hapticon_library(hapticon_dds ALIAS hapticon::dds
  SOURCES ${dds_sources}
  DEPS hapticon::stream
  PRIVATE_DEPS hapticon_dds_types)
target_include_directories(hapticon_dds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(hapticon_dds PUBLIC HAPTICON_WITH_DDS=1)
