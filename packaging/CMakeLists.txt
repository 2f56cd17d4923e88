# SPDX-License-Identifier: MIT
# Debian package: `cmake --build <dir> --target package` writes hapticon_<version>_<arch>.deb.
# The executables and the device descriptions are installed by app/CMakeLists.txt; this folder adds
# the desktop integration and the CPack settings.
set(hapticon_app_id io.hapticon.Hapticon)

install(FILES hapticon.desktop DESTINATION share/applications RENAME ${hapticon_app_id}.desktop)
install(FILES ${hapticon_app_id}.metainfo.xml DESTINATION share/metainfo)
install(FILES hapticon.svg DESTINATION share/icons/hicolor/scalable/apps
        RENAME ${hapticon_app_id}.svg)

# Debian's documentation files: the machine-readable copyright file and the changelog (native
# package: changelog.gz, compressed with gzip -9n so that the package is reproducible).
set(hapticon_doc_dir share/doc/hapticon)
install(FILES debian/copyright DESTINATION ${hapticon_doc_dir})
file(STRINGS debian/changelog hapticon_changelog_head LIMIT_COUNT 1)
if(NOT hapticon_changelog_head MATCHES "^hapticon \\(${PROJECT_VERSION}\\) ")
  message(FATAL_ERROR "packaging/debian/changelog: the first entry is '${hapticon_changelog_head}'"
                      "; expected version ${PROJECT_VERSION} (the project's), add an entry")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS debian/changelog)
execute_process(COMMAND gzip -9nc INPUT_FILE ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog
                OUTPUT_FILE ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz COMMAND_ERROR_IS_FATAL ANY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz DESTINATION ${hapticon_doc_dir})

# Man pages, generated from each program's --help by help2man when it is installed (the programs
# answer --help without a display). The sub-command list of hapticon-cli is part of its --help.
find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(hapticon_man_programs hapticon-cli hapticon-devsim)
  set(hapticon-cli_man_name "headless Hapticon: kinematics, dynamics, simulation and estimation")
  set(hapticon-devsim_man_name "CANopen drive emulator of a Hapticon device")
  if(HAPTICON_BUILD_UI)
    list(APPEND hapticon_man_programs hapticon)
    set(hapticon_man_name "operator console for 7-DoF delta-based haptic devices")
  endif()
  set(hapticon_man_pages)
  foreach(program IN LISTS hapticon_man_programs)
    set(page ${CMAKE_CURRENT_BINARY_DIR}/man/${program}.1)
    add_custom_command(
      OUTPUT ${page}.gz
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/man
      COMMAND ${CMAKE_COMMAND} -E env QT_QPA_PLATFORM=offscreen
              ${HELP2MAN} --no-info --no-discard-stderr --section=1
              --version-string=${PROJECT_VERSION} "--name=${${program}_man_name}"
              --include=${CMAKE_CURRENT_SOURCE_DIR}/debian/see-also.h2m
              --output=${page} $<TARGET_FILE:${program}>
      COMMAND gzip -9nf ${page}
      DEPENDS ${program} ${CMAKE_CURRENT_SOURCE_DIR}/debian/see-also.h2m
      COMMENT "Generating the man page of ${program}" VERBATIM)
    list(APPEND hapticon_man_pages ${page}.gz)
  endforeach()
  add_custom_target(hapticon_man_pages ALL DEPENDS ${hapticon_man_pages})
  install(FILES ${hapticon_man_pages} DESTINATION share/man/man1)
else()
  message(STATUS "help2man not found: the package will have no man pages "
                 "(./scripts/install-deps.sh installs it)")
endif()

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
  # The package end to end: built with CPack from this build tree, unpacked with dpkg -x and run
  # from the staging root (packaging/test_deb_install.sh); lintian, when installed, must pass.
  find_program(DPKG dpkg)
  find_program(DPKG_SHLIBDEPS dpkg-shlibdeps)
  if(DPKG AND DPKG_SHLIBDEPS)
    find_program(LINTIAN lintian)
    add_test(NAME packaging.deb_install
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_deb_install.sh ${CMAKE_BINARY_DIR}
                     ${CMAKE_CPACK_COMMAND} ${PROJECT_VERSION}
                     $<IF:$<BOOL:${HAPTICON_BUILD_UI}>,ON,OFF> $<$<BOOL:${LINTIAN}>:${LINTIAN}>)
    set_tests_properties(packaging.deb_install PROPERTIES TIMEOUT 180)
  endif()
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME hapticon)
set(CPACK_PACKAGE_VENDOR "Hapticon")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
# The extended description, wrapped for dpkg and lintian (at most 80 columns a line).
set(CPACK_PACKAGE_DESCRIPTION
    "Qt 6 console to connect, calibrate and tune a 7-DoF delta haptic device
(CANopen or the built-in simulator), with a headless command-line tool for
kinematics, dynamics, simulation and estimation, and a CANopen drive emulator.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
# Debian's permissions whatever the umask: directories 0755, files 0644, programs 0755, and the
# control files as dpkg expects them.
set(CPACK_INSTALL_DEFAULT_DIRECTORY_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ
    GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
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
