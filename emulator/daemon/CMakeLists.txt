# emulator/daemon: logging, wiring, signals; the lss-emu executable (its options
# and bus construction are one layer down, in emulator/setup).

# EEPROM images persisted on a writer thread (unit-tested on its own).
add_library(lss_write_behind_store STATIC write_behind_store.cpp)
target_include_directories(lss_write_behind_store PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_write_behind_store PUBLIC Threads::Threads)

# The daemon: buses, endpoints, event logs and the control API (lss::control::attach, app.hpp).
add_library(lss_daemon STATIC daemon.cpp driver.cpp event_log.cpp logging.cpp)
target_include_directories(lss_daemon PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_daemon PUBLIC lss_options lss_bus_setup lss_bus lss_physics lss_eeprom_store lss_io
                      lss_write_behind_store lss_observe lss_record lss_control spdlog::spdlog nlohmann_json::nlohmann_json)

add_executable(lss-emu main.cpp)
target_link_libraries(lss-emu PRIVATE lss_version lss_daemon lss_replay lss_control lss_protocol)
set_target_properties(lss-emu PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
