# SPDX-License-Identifier: MIT
# Executables: thin main()s and wiring only.

# The command-line front end lives in a library so tests can drive it in-process.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
list(REMOVE_ITEM cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp)
add_library(hapticon_cli_lib STATIC ${cli_sources})
add_library(hapticon::cli ALIAS hapticon_cli_lib)
target_include_directories(hapticon_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(hapticon_cli_lib PUBLIC hapticon::core hapticon::device hapticon::stream
                                              CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(hapticon_cli_lib PRIVATE hapticon::version)
if(HAPTICON_WITH_DDS)
  target_link_libraries(hapticon_cli_lib PUBLIC hapticon::dds)
endif()
hapticon_target_defaults(hapticon_cli_lib)

add_executable(hapticon-cli cli/main.cpp)
target_link_libraries(hapticon-cli PRIVATE hapticon::cli)
hapticon_target_defaults(hapticon-cli)
install(TARGETS hapticon-cli RUNTIME DESTINATION bin)

# The CANopen drive emulator (library code in device/).
add_executable(hapticon-devsim devsim/main.cpp)
target_link_libraries(hapticon-devsim PRIVATE hapticon::device hapticon::version CLI11::CLI11)
hapticon_target_defaults(hapticon-devsim)
install(TARGETS hapticon-devsim RUNTIME DESTINATION bin)

if(HAPTICON_BUILD_UI)
  add_executable(hapticon hapticon/main.cpp)
  target_link_libraries(hapticon PRIVATE hapticon::ui)
  hapticon_target_defaults(hapticon)
  install(TARGETS hapticon RUNTIME DESTINATION bin)
endif()

install(DIRECTORY ${HAPTICON_RESOURCE_DIR}/devices DESTINATION share/hapticon)
if(HAPTICON_WITH_DDS)
  # The loopback DDS configuration, for a ROS 2 node's CYCLONEDDS_URI (docs/dds.md).
  install(DIRECTORY ${HAPTICON_RESOURCE_DIR}/dds DESTINATION share/hapticon)
endif()
