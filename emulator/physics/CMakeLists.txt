# emulator/physics: the servo model table (lss_servo_models: models/servo-models.toml,
# embedded at build time, and its loader; no MuJoCo, so the servo layer can read
# it) and the MuJoCo world of one bus (lss_physics).
set(LSS_SERVO_MODELS_TOML ${LSS_INCLUDE_ROOT}/models/servo-models.toml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${LSS_SERVO_MODELS_TOML})
file(READ ${LSS_SERVO_MODELS_TOML} LSS_SERVO_MODELS_TEXT)
if(LSS_SERVO_MODELS_TEXT MATCHES "\\)lss_toml\"")
  message(FATAL_ERROR "models/servo-models.toml must not contain the raw-string delimiter )lss_toml\"")
endif()
configure_file(servo_models_data.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/servo_models_data.cpp @ONLY)

add_library(lss_servo_models STATIC
  servo_model.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/servo_models_data.cpp)
target_include_directories(lss_servo_models PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_servo_models PRIVATE lss_toml)

add_library(lss_physics STATIC
  mujoco_model.cpp
  physics.cpp
  plant_edits.cpp
  threaded_plant.cpp
  world.cpp
  write_mjcf.cpp)
target_include_directories(lss_physics PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_physics PUBLIC lss_servo_models mujoco::mujoco Threads::Threads)
