# emulator/physics: the MuJoCo world of one bus (lss_physics). The servo model
# table models/servo-models.toml is embedded into the library at build time.
set(LSS_SERVO_MODELS_TOML ${LSS_INCLUDE_ROOT}/models/servo-models.toml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${LSS_SERVO_MODELS_TOML})
file(READ ${LSS_SERVO_MODELS_TOML} LSS_SERVO_MODELS_TEXT)
if(LSS_SERVO_MODELS_TEXT MATCHES "\\)lss_toml\"")
  message(FATAL_ERROR "models/servo-models.toml must not contain the raw-string delimiter )lss_toml\"")
endif()
configure_file(servo_models_data.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/servo_models_data.cpp @ONLY)

add_library(lss_physics
  servo_model.cpp
  mujoco_model.cpp
  physics.cpp
  threaded_plant.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/servo_models_data.cpp)
target_include_directories(lss_physics PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_physics PUBLIC mujoco::mujoco Threads::Threads PRIVATE PkgConfig::TOMLPP)
