# The emulator's layers, bottom to top (see ../shared/DESIGN.md "Layers").
add_subdirectory(physics)
add_subdirectory(servo)
add_subdirectory(bus)
add_subdirectory(io)
add_subdirectory(daemon)
