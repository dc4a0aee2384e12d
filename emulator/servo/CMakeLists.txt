# emulator/servo: the firmware state machine (lss_servo). Links the protocol
# layer and the physics layer's model data table; the control law (controller.cpp, physics engineer) joins through the
# hook below so both engineers can edit without touching each other's lines.
add_library(lss_servo STATIC
  servo.cpp
  servo_session.cpp
  servo_motion.cpp
  servo_status.cpp
  servo_queries.cpp
  parameters.cpp
  motion_profile.cpp
  protection.cpp
  model_table.cpp
)

# ---- hook: the control law's sources (owned by the physics engineer) ----
set(LSS_SERVO_CONTROLLER_SOURCES controller.cpp)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/controller.cpp)
  target_sources(lss_servo PRIVATE ${LSS_SERVO_CONTROLLER_SOURCES})
endif()
# ---- end of hook ----

target_include_directories(lss_servo PUBLIC ${LSS_INCLUDE_ROOT})
# lss_physics only for the model data table (models/servo-models.toml).
target_link_libraries(lss_servo PUBLIC lss_protocol lss_physics)
