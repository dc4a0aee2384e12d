# Unit tests of the control plane (JSON mapping and validation, routes,
# scenario files, the HTTP server on loopback, the ctl client, token auth), and
# the same over a real Bus with the KinematicPlant.
lss_add_unit_test(control_tests
  SOURCES json_test.cpp api_test.cpp scenario_test.cpp server_test.cpp auth_test.cpp bus_target_test.cpp
          fault_table_test.cpp assets_test.cpp dashboard_api_test.cpp event_stream_test.cpp
          stream_connection_test.cpp
  LIBS lss_control lss_physics)
