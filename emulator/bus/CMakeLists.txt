# emulator/bus: the shared wire (lss_bus), the kinematic plant used by protocol
# transcripts, and the file EEPROM store (lss_eeprom_store; its sources live in
# emulator/servo/ beside the EepromStore interface it implements).

add_library(lss_eeprom_store STATIC ${CMAKE_CURRENT_SOURCE_DIR}/../servo/eeprom_store.cpp)
target_include_directories(lss_eeprom_store PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_eeprom_store PUBLIC nlohmann_json::nlohmann_json)

add_library(lss_kinematic_plant STATIC kinematic_plant.cpp)
target_include_directories(lss_kinematic_plant PUBLIC ${LSS_INCLUDE_ROOT})

if(TARGET lss_servo AND TARGET lss_protocol)
  add_library(lss_bus STATIC bus.cpp fault_effects.cpp faults.cpp host_line.cpp observers.cpp power.cpp scheduler.cpp wire.cpp)
  target_include_directories(lss_bus PUBLIC ${LSS_INCLUDE_ROOT})
  target_link_libraries(lss_bus PUBLIC lss_servo lss_protocol lss_kinematic_plant)
endif()
