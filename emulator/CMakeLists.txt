# The emulator's layers, bottom to top (see ../shared/DESIGN.md "Layers"). Every
# library is defined in its own folder; nothing here is optional.
add_subdirectory(physics)
add_subdirectory(servo)
add_subdirectory(bus)
add_subdirectory(io)
add_subdirectory(observe)
add_subdirectory(control)
add_subdirectory(daemon)
