# Tests: unit tests (GoogleTest, virtual time, label "unit") per layer, and
# end-to-end tests (Python + pyserial against the real daemon, label "e2e").
include(GoogleTest)

# lss_add_unit_test(NAME SOURCES... LIBS libs...)
function(lss_add_unit_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${LSS_INCLUDE_ROOT})
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(protocol)
add_subdirectory(servo)
add_subdirectory(bus)
add_subdirectory(physics)
add_subdirectory(daemon)
add_subdirectory(io)
add_subdirectory(observe)
add_subdirectory(control)

# LSS_UNIT_ONLY (the sanitizer leg of scripts/test.sh) is a build mode, not a
# feature: it says so at configure time instead of dropping the e2e tests quietly.
if(LSS_UNIT_ONLY)
  message(STATUS "lss-emu: LSS_UNIT_ONLY=ON: end-to-end tests (tests/e2e, python/, examples/) not registered")
else()
  add_subdirectory(e2e)
endif()
