# tests/servo: unit tests of the firmware (virtual time, no sleeping).
lss_add_unit_test(lss_servo_tests
  SOURCES test_servo.cpp test_parameters.cpp test_newer_firmware.cpp test_motion_profile.cpp test_protection.cpp
  LIBS lss_servo)
