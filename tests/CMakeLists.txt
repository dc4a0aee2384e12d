# Tests: unit tests (GoogleTest, virtual time, label "unit") per layer, and
# end-to-end tests (Python + pyserial against the real daemon, label "e2e").
include(GoogleTest)

# In the clang tree of the sanitizer and fuzz legs (LSS_FUZZ) the libraries keep the fuzz
# build's -O2, while the tests' own code, about half of what that tree compiles, is built at
# -O0: 40 % less to compile, and nothing the tests check depends on how fast it runs.
if(LSS_FUZZ)
  add_compile_options(-O0)
endif()

# lss_add_unit_test(NAME SOURCES... LIBS libs...)
# One CTest test per case (gtest_discover_tests), or with LSS_UNIT_TEST_PER_BINARY one per
# executable running all its cases: the sanitizer leg, where starting a process per case costs
# about 0.1 s of CPU under ASan (1 187 cases: 78 s of a 2-core run instead of about 10).
function(lss_add_unit_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${LSS_INCLUDE_ROOT})
  if(LSS_UNIT_TEST_PER_BINARY)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES LABELS unit)
  else()
    gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  endif()
endfunction()
if(LSS_UNIT_TEST_PER_BINARY)
  message(STATUS "lss-emu: LSS_UNIT_TEST_PER_BINARY=ON: one CTest test per unit-test executable")
endif()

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
