# emulator/servo: the firmware state machine and its control law (lss_servo),
# reading the servo model table (lss_servo_models, no MuJoCo); and the file
# EEPROM store (lss_eeprom_store) behind the EepromStore interface.
add_library(lss_servo STATIC
  servo.cpp
  servo_session.cpp
  servo_motion.cpp
  servo_status.cpp
  servo_queries.cpp
  parameter_binding.cpp
  motion_profile.cpp
  protection.cpp
  model_table.cpp
  controller.cpp
)
target_include_directories(lss_servo PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_servo PUBLIC lss_protocol lss_servo_models)

add_library(lss_eeprom_store STATIC eeprom_store.cpp)
target_include_directories(lss_eeprom_store PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_eeprom_store PUBLIC nlohmann_json::nlohmann_json)
