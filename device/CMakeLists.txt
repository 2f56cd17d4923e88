# hapticon::device: backends (simulated, CANopen, replay). No Qt.
file(GLOB device_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
hapticon_library(hapticon_device ALIAS hapticon::device
  SOURCES ${device_sources}
  DEPS hapticon::core)
