# lss-emu: an emulator of a bus of Lynxmotion Smart Servos.
cmake_minimum_required(VERSION 3.25)
project(lss-emu VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(LSS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LSS_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(LSS_UNIT_ONLY "Only build and register the unit tests (sanitizer leg)" OFF)
option(LSS_FUZZ "Build fuzz/ as libFuzzer targets under ASan+UBSan (clang; scripts/fuzz.sh)" OFF)
option(LSS_UNIT_TEST_PER_BINARY "Register each unit-test executable as one CTest test, not one per case" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
# g++ 12 at -O3 reports -Wrestrict inside libstdc++'s std::string concatenation
# (GCC bug 105329, a false positive fixed in g++ 13): keep Release builds clean.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
# LSS_FUZZ's tree (clang) also builds the unit tests: with LSS_UNIT_ONLY it is the sanitizer leg
# of scripts/test.sh as well as the fuzz leg, one compilation of the sources for both. The
# coverage instrumentation (fuzzer-no-link) costs the unit tests nothing they check: without
# libFuzzer linked, its callbacks are the sanitizer runtime's empty defaults.
if(LSS_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "LSS_FUZZ=ON needs clang (CC=clang CXX=clang++; scripts/fuzz.sh does that)")
endif()
if(LSS_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(LSS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Dependencies: Debian 12 packages only (scripts/setup.sh installs them).
find_package(Threads REQUIRED)
find_package(mujoco REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(GTest REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
# Build modes (scripts/test.sh, scripts/run.sh), never silent: benchmarks under
# sanitizers would measure the sanitizers, so that combination is refused.
if(LSS_SANITIZE AND LSS_BUILD_BENCH)
  message(FATAL_ERROR "LSS_SANITIZE=ON needs LSS_BUILD_BENCH=OFF (benchmarks under sanitizers measure nothing useful)")
endif()
if(LSS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
else()
  message(STATUS "lss-emu: LSS_BUILD_BENCH=OFF: benchmarks (bench/) not built")
endif()

enable_testing()

# Every include is rooted at the repository top: #include "protocol/parser.hpp".
set(LSS_INCLUDE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(protocol)
add_subdirectory(emulator)
add_subdirectory(tests)
add_subdirectory(fuzz)
if(LSS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
include(packaging/install.cmake)
