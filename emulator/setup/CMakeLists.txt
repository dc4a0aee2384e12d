# emulator/setup: what a run is made of, below the layers that run it — the
# options table (CLI11 + TOML, lss_options) and the construction of a bus from
# its options (lss_bus_setup), used from above by the daemon and by `lss-emu
# replay` (emulator/observe), so every arrow points down. Namespace lss::daemon
# (these are the daemon's options; the folder only sits lower).
add_library(lss_options STATIC options.cpp option_input.cpp)
target_include_directories(lss_options PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_options PUBLIC lss_io lss_protocol lss_servo_models CLI11::CLI11 lss_toml
                      Boost::headers)

add_library(lss_bus_setup STATIC bus_setup.cpp)
target_include_directories(lss_bus_setup PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_bus_setup PUBLIC lss_options lss_bus lss_kinematic_plant lss_physics)
