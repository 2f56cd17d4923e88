# SPDX-License-Identifier: MIT
# Small helpers so every folder's CMakeLists stays a few lines (after Qt Creator's add_qtc_*).

# Standard settings for every Hapticon target: warnings, sanitizers.
function(hapticon_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align)
  if(HAPTICON_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(HAPTICON_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# hapticon_library(NAME ALIAS SOURCES... [DEPS ...] [PRIVATE_DEPS ...])
function(hapticon_library name)
  cmake_parse_arguments(ARG "" "ALIAS" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  add_library(${ARG_ALIAS} ALIAS ${name})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  hapticon_target_defaults(${name})
endfunction()

# hapticon_test(NAME SOURCES... DEPS ...): one GoogleTest executable registered with CTest.
function(hapticon_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;ENV" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    HAPTICON_TEST_RESOURCE_DIR="${HAPTICON_RESOURCE_DIR}"
    HAPTICON_TEST_BINARY_DIR="${CMAKE_BINARY_DIR}")
  hapticon_target_defaults(${name})
  include(GoogleTest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "${ARG_ENV}")
endfunction()
