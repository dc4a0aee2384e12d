# Unit tests of the bus layer: EEPROM file store, wire model, faults, and the
# golden transcripts of tests/transcripts/ (one parameterised test).
lss_add_unit_test(eeprom_store_test SOURCES eeprom_store_test.cpp LIBS lss_eeprom_store)

lss_add_unit_test(bus_test SOURCES bus_test.cpp LIBS lss_bus lss_eeprom_store)
lss_add_unit_test(threaded_bus_test SOURCES threaded_bus_test.cpp LIBS lss_bus lss_eeprom_store lss_physics)

add_library(lss_transcript STATIC transcript.cpp)
target_include_directories(lss_transcript PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_transcript PUBLIC lss_bus)

lss_add_unit_test(transcript_test SOURCES transcript_test.cpp LIBS lss_transcript)
target_compile_definitions(transcript_test PRIVATE
  LSS_TRANSCRIPT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../transcripts")
