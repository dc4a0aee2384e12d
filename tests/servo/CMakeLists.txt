# tests/servo: unit tests of the firmware (virtual time, no sleeping).
lss_add_unit_test(lss_servo_tests
  SOURCES servo_test.cpp parameter_table_test.cpp newer_firmware_test.cpp motion_profile_test.cpp protection_test.cpp
  LIBS lss_servo)
