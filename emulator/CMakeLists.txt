# The emulator's layers, bottom to top (see ../shared/DESIGN.md "Layers"). Every
# library is defined in its own folder; nothing here is optional.
# lss_toml (toml_text.*): the one entry to toml++, under every layer that reads
# TOML. Linked as Debian's shared library, except in the fuzz build: there it is
# compiled from its headers into our objects, so libFuzzer gets coverage from
# inside the TOML parser and ASan and UBSan check it (a shared library is neither).
add_library(lss_toml STATIC toml_text.cpp)
target_include_directories(lss_toml PUBLIC ${LSS_INCLUDE_ROOT})
if(LSS_FUZZ)
  target_include_directories(lss_toml PUBLIC ${TOMLPP_INCLUDE_DIRS})
  target_compile_definitions(lss_toml PUBLIC TOML_HEADER_ONLY=1 TOML_SHARED_LIB=0)
else()
  target_link_libraries(lss_toml PUBLIC PkgConfig::TOMLPP)
endif()
# lss_version: emulator/version.hpp, configured from project(VERSION) into the build tree.
configure_file(version.hpp.in ${CMAKE_BINARY_DIR}/generated/emulator/version.hpp @ONLY)
add_library(lss_version INTERFACE)
target_include_directories(lss_version INTERFACE ${CMAKE_BINARY_DIR}/generated)
add_subdirectory(physics)
add_subdirectory(servo)
add_subdirectory(bus)
add_subdirectory(io)
add_subdirectory(setup)
add_subdirectory(observe)
add_subdirectory(control)
add_subdirectory(daemon)
