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

foreach(sub protocol servo bus physics daemon io observe control)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

if(NOT LSS_UNIT_ONLY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/CMakeLists.txt)
  add_subdirectory(e2e)
endif()
