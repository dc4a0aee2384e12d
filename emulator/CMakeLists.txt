# The emulator's layers, bottom to top (see ../shared/DESIGN.md "Layers").
add_subdirectory(physics)
add_subdirectory(servo)
add_subdirectory(bus)
add_subdirectory(io)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/control/CMakeLists.txt)
  add_subdirectory(control)
endif()
add_subdirectory(daemon)
