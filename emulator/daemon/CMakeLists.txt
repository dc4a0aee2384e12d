# emulator/daemon: options (CLI11 + TOML), logging, wiring, signals; the lss-emu executable.
add_library(lss_daemon_options STATIC options.cpp option_input.cpp)
target_include_directories(lss_daemon_options PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_daemon_options PUBLIC lss_io lss_protocol CLI11::CLI11 PkgConfig::TOMLPP Boost::headers)

# EEPROM images persisted on a writer thread (unit-tested on its own).
add_library(lss_write_behind_store STATIC write_behind_store.cpp)
target_include_directories(lss_write_behind_store PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_write_behind_store PUBLIC Threads::Threads)

if(TARGET lss_bus AND TARGET lss_physics AND TARGET lss_eeprom_store AND TARGET lss_io)
  add_library(lss_daemon STATIC daemon.cpp driver.cpp event_log.cpp logging.cpp)
  target_include_directories(lss_daemon PUBLIC ${LSS_INCLUDE_ROOT})
  target_link_libraries(lss_daemon PUBLIC lss_daemon_options lss_bus lss_physics lss_eeprom_store lss_io
                        lss_write_behind_store lss_observe spdlog::spdlog nlohmann_json::nlohmann_json)
  # The control API attaches through lss::control::attach (app.hpp) once emulator/control provides it.
  if(TARGET lss_control AND EXISTS ${LSS_INCLUDE_ROOT}/emulator/control/attach.cpp)
    target_link_libraries(lss_daemon PUBLIC lss_control)
    target_compile_definitions(lss_daemon PRIVATE LSS_HAVE_CONTROL=1)
  endif()

  add_executable(lss-emu main.cpp)
  target_link_libraries(lss-emu PRIVATE lss_daemon lss_protocol)
  if(TARGET lss_control)
    target_link_libraries(lss-emu PRIVATE lss_control)
    target_compile_definitions(lss-emu PRIVATE LSS_HAVE_CONTROL_CTL=1)
  endif()
  set_target_properties(lss-emu PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()
