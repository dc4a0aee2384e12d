# Unit tests of the bus layer: EEPROM file store, wire model, faults, and the
# golden transcripts of tests/transcripts/ (one parameterised test).
lss_add_unit_test(eeprom_store_test SOURCES eeprom_store_test.cpp LIBS lss_eeprom_store)

if(TARGET lss_bus)
  lss_add_unit_test(bus_test SOURCES bus_test.cpp LIBS lss_bus lss_eeprom_store)
endif()
