# SPDX-License-Identifier: MIT
# Debian package: `cmake --build <dir> --target package` writes hapticon_<version>_<arch>.deb.
# The executables and the device descriptions are installed by app/CMakeLists.txt; this folder adds
# the desktop integration and the CPack settings.
set(hapticon_app_id io.hapticon.Hapticon)

install(FILES hapticon.desktop DESTINATION share/applications RENAME ${hapticon_app_id}.desktop)
install(FILES ${hapticon_app_id}.metainfo.xml DESTINATION share/metainfo)
install(FILES hapticon.svg DESTINATION share/icons/hicolor/scalable/apps
        RENAME ${hapticon_app_id}.svg)

# The desktop entry and the AppStream metadata are checked whenever their validators are installed.
if(HAPTICON_BUILD_TESTS)
  find_program(DESKTOP_FILE_VALIDATE desktop-file-validate)
  if(DESKTOP_FILE_VALIDATE)
    add_test(NAME packaging.desktop_entry
             COMMAND ${DESKTOP_FILE_VALIDATE} ${CMAKE_CURRENT_SOURCE_DIR}/hapticon.desktop)
  endif()
  find_program(APPSTREAMCLI appstreamcli)
  if(APPSTREAMCLI)
    add_test(NAME packaging.appstream_metadata
             COMMAND ${APPSTREAMCLI} validate --no-net
                     ${CMAKE_CURRENT_SOURCE_DIR}/${hapticon_app_id}.metainfo.xml)
  endif()
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME hapticon)
set(CPACK_PACKAGE_VENDOR "Hapticon")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION
    "Qt 6 console to connect, calibrate and tune a 7-DoF delta haptic device (CANopen or the \
built-in simulator), with a headless command-line tool for kinematics and dynamics.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "Hapticon maintainers <maintainers@hapticon.invalid>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# Library dependencies are computed by dpkg-shlibdeps; what is loaded at run time but not linked
# (the Qt platform plugins, a font) is named here and merged with them.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
if(HAPTICON_BUILD_UI)
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "qt6-qpa-plugins, fonts-dejavu-core")
endif()
include(CPack)
