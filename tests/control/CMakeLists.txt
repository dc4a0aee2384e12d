# Unit tests of the control plane (JSON mapping and validation, routes,
# scenario files, the HTTP server on loopback, the ctl client), and, once the
# bus exists, the same over a real Bus with the KinematicPlant.
set(control_test_sources json_test.cpp api_test.cpp scenario_test.cpp server_test.cpp auth_test.cpp)
if(TARGET lss_bus)
  list(APPEND control_test_sources bus_target_test.cpp)
endif()
lss_add_unit_test(control_tests SOURCES ${control_test_sources} LIBS lss_control)
