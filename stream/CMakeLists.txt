# SPDX-License-Identifier: MIT
# hapticon::stream: the device's state sent out over UDP (JSON, binary) on a thread of its own,
# and the receiving side (stream-echo, tests). Core and Linux sockets only. No Qt.
file(GLOB_RECURSE stream_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
hapticon_library(hapticon_stream ALIAS hapticon::stream
  SOURCES ${stream_sources}
  DEPS hapticon::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
target_include_directories(hapticon_stream PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)

# hapticon::dds: the same state on ROS 2 topics over Cyclone DDS, and the DDS command topic.
if(HAPTICON_WITH_DDS)
  add_subdirectory(dds)
endif()
