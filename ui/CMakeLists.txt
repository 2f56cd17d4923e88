# SPDX-License-Identifier: MIT
# hapticon::ui: Qt widgets, panels, plots and view models. No physics here.
set(CMAKE_AUTOMOC ON)
set(CMAKE_AUTORCC ON)
file(GLOB_RECURSE ui_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/include/hapticon/ui/*.hpp)
hapticon_library(hapticon_ui ALIAS hapticon::ui
  SOURCES ${ui_sources} ${HAPTICON_RESOURCE_DIR}/hapticon.qrc
  DEPS hapticon::core hapticon::device hapticon::stream Qt6::Widgets Qt6::Charts
       Qt6::Concurrent)
if(TARGET Qt6::DataVisualization)
  target_link_libraries(hapticon_ui PUBLIC Qt6::DataVisualization)
  target_compile_definitions(hapticon_ui PUBLIC HAPTICON_HAVE_DATAVIS=1)
endif()
target_link_libraries(hapticon_ui PRIVATE hapticon::version)
# The Streams tab's DDS group with the DDS transport; without it the group says DDS is not built
# in. Only ui/src/streams/dds_controller.cpp uses DDS: it alone gets the HAPTICON_WITH_DDS
# definition and the DDS headers, so the rest of the library compiles the same both ways.
if(HAPTICON_WITH_DDS)
  target_link_libraries(hapticon_ui PUBLIC $<LINK_ONLY:hapticon::dds>)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/streams/dds_controller.cpp
    PROPERTIES COMPILE_DEFINITIONS HAPTICON_WITH_DDS=1
    INCLUDE_DIRECTORIES "$<TARGET_PROPERTY:hapticon_dds,INTERFACE_INCLUDE_DIRECTORIES>")
endif()
# Private headers of a folder (src/<folder>/*_detail.hpp) are included as "<folder>/x.hpp".
target_include_directories(hapticon_ui PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
