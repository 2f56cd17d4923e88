# SPDX-License-Identifier: MIT
# hapticon::device: backends (simulated, CANopen, replay). No Qt.
file(GLOB_RECURSE device_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(device_sources)
  hapticon_library(hapticon_device ALIAS hapticon::device
    SOURCES ${device_sources}
    DEPS hapticon::core)
  # Private headers (src/<subsystem>/*_detail.hpp) are included as "<subsystem>/<name>.hpp".
  target_include_directories(hapticon_device PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
else()
  add_library(hapticon_device INTERFACE)
  add_library(hapticon::device ALIAS hapticon_device)
  target_include_directories(hapticon_device INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(hapticon_device INTERFACE hapticon::core)
endif()
