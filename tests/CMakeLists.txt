# SPDX-License-Identifier: MIT
# One GoogleTest executable per layer; files are picked up by folder.
file(GLOB core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
hapticon_test(hapticon_core_tests SOURCES ${core_tests} DEPS hapticon::core)
target_include_directories(hapticon_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
# The device-description tests edit JSON documents directly.
target_link_libraries(hapticon_core_tests PRIVATE nlohmann_json::nlohmann_json)

file(GLOB device_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/device/*.cpp)
if(device_tests)
  hapticon_test(hapticon_device_tests SOURCES ${device_tests} DEPS hapticon::device)
  target_include_directories(hapticon_device_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
endif()

file(GLOB stream_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/stream/*.cpp)
hapticon_test(hapticon_stream_tests SOURCES ${stream_tests}
              DEPS hapticon::stream hapticon::device nlohmann_json::nlohmann_json)
target_include_directories(hapticon_stream_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)

# The DDS transport (HAPTICON_WITH_DDS): topics, commands and configuration over Cyclone DDS on
# the loopback configuration. The engine tests' scripted device renders the commands.
if(HAPTICON_WITH_DDS)
  file(GLOB dds_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dds/*.cpp)
  hapticon_test(hapticon_dds_tests SOURCES ${dds_tests}
                DEPS hapticon::dds hapticon_dds_types hapticon::device)
  target_include_directories(hapticon_dds_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support
                             ${CMAKE_CURRENT_SOURCE_DIR}/stream ${CMAKE_CURRENT_SOURCE_DIR}/core)
endif()

file(GLOB app_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
if(app_tests)
  hapticon_test(hapticon_cli_tests
                SOURCES ${app_tests} ${CMAKE_CURRENT_SOURCE_DIR}/support/cli_run.cpp
                DEPS hapticon::cli)
  add_dependencies(hapticon_cli_tests hapticon-cli sphere_client remote_robot_client)  # tests run them
  target_compile_definitions(hapticon_cli_tests PRIVATE
                             HAPTICON_SPHERE_CLIENT="$<TARGET_FILE:sphere_client>")
  target_compile_definitions(hapticon_cli_tests PRIVATE
                             HAPTICON_TEST_PROJECT_VERSION="${PROJECT_VERSION}")
  target_include_directories(hapticon_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
endif()

if(HAPTICON_BUILD_UI)
  file(GLOB ui_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ui/*.cpp)
  if(ui_tests)
    find_package(Qt6 REQUIRED COMPONENTS Test)
    hapticon_test(hapticon_ui_tests SOURCES ${ui_tests} DEPS hapticon::ui Qt6::Test
                  ENV "QT_QPA_PLATFORM=offscreen")
    target_include_directories(hapticon_ui_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    # The DDS group's test talks to the console over DDS: it alone sees the DDS headers.
    if(HAPTICON_WITH_DDS)
      target_link_libraries(hapticon_ui_tests PRIVATE $<LINK_ONLY:hapticon::dds>)
      set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/ui/test_dds_box.cpp
        PROPERTIES COMPILE_DEFINITIONS HAPTICON_WITH_DDS=1
        INCLUDE_DIRECTORIES "$<TARGET_PROPERTY:hapticon_dds,INTERFACE_INCLUDE_DIRECTORIES>")
    endif()
    # The Workspace tab's 3D view needs OpenGL: the same test under a virtual X server (Mesa
    # software rendering), where it must find OpenGL and show the point cloud.
    find_program(HAPTICON_XVFB_RUN xvfb-run)
    if(HAPTICON_XVFB_RUN)
      add_test(NAME hapticon_ui_workspace_3d_xvfb
               COMMAND ${HAPTICON_XVFB_RUN} -a $<TARGET_FILE:hapticon_ui_tests>
                       --gtest_filter=WorkspacePanel3d.*)
      set_tests_properties(hapticon_ui_workspace_3d_xvfb PROPERTIES
        ENVIRONMENT "QT_QPA_PLATFORM=xcb;HAPTICON_EXPECT_OPENGL=1" TIMEOUT 120)
    endif()
  endif()
endif()
