# Benchmarks (Google Benchmark), one folder per area; scripts/bench.sh runs them.
foreach(sub protocol physics daemon observe)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
