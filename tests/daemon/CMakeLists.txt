# tests/daemon: options, TOML config and validation (no I/O beyond temp files).
lss_add_unit_test(daemon_options_test SOURCES options_test.cpp LIBS lss_options)
# io adapters on real fds (pty, TCP), polled without sleeping.
lss_add_unit_test(daemon_io_test SOURCES io_test.cpp LIBS lss_io)
# The driver's lateness histogram (header only).
lss_add_unit_test(daemon_lateness_test SOURCES lateness_test.cpp LIBS)
# EEPROM images persisted on a writer thread (a gated fake store and a real file store).
lss_add_unit_test(daemon_write_behind_store_test SOURCES write_behind_store_test.cpp
  LIBS lss_write_behind_store lss_eeprom_store)
# The bus driver's synchronous hand-over (fast timing finishes a burst at once).
lss_add_unit_test(daemon_driver_test SOURCES driver_test.cpp LIBS lss_daemon lss_kinematic_plant lss_eeprom_store)
# The guard in front of toml++ (emulator/toml_text.*).
lss_add_unit_test(daemon_toml_text_test SOURCES toml_text_test.cpp LIBS lss_toml)
