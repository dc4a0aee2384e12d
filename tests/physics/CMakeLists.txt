# Physics tests (virtual time, no sleeping): the data table, the motor/supply/thermal
# fidelity of MujocoPlant against the reference table, the control law, MJCF binding.
# The control law (emulator/servo/controller.cpp) comes from lss_servo.
set(LSS_PHYSICS_TEST_DEFS LSS_MODELS_DIR="${LSS_INCLUDE_ROOT}/models")

lss_add_unit_test(physics_model_table_test SOURCES model_table_test.cpp LIBS lss_servo_models)
target_compile_definitions(physics_model_table_test PRIVATE ${LSS_PHYSICS_TEST_DEFS})

lss_add_unit_test(physics_plant_test
  SOURCES plant_test.cpp mjcf_test.cpp written_model_test.cpp controller_test.cpp alloc_test.cpp
  LIBS lss_physics lss_servo)
target_compile_definitions(physics_plant_test PRIVATE ${LSS_PHYSICS_TEST_DEFS})

# The firmware on the plant.
lss_add_unit_test(physics_servo_test SOURCES servo_physics_test.cpp LIBS lss_servo lss_physics)
target_compile_definitions(physics_servo_test PRIVATE ${LSS_PHYSICS_TEST_DEFS})

lss_add_unit_test(physics_threaded_plant_test SOURCES threaded_plant_test.cpp world_test.cpp LIBS lss_physics)
