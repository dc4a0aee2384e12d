# Unit tests of emulator/observe: sniffer lines (formats and the lines a bus
# produces, in virtual time), the bounded line writer, the trace CSV; the record file
# (format, damage) and deterministic replay.
lss_add_unit_test(observe_format_test SOURCES format_test.cpp LIBS lss_observe)
lss_add_unit_test(observe_writer_test SOURCES writer_test.cpp LIBS lss_observe)
lss_add_unit_test(observe_sniffer_test SOURCES sniffer_test.cpp LIBS lss_observe lss_eeprom_store)
lss_add_unit_test(observe_trace_test SOURCES trace_test.cpp LIBS lss_observe lss_eeprom_store)
lss_add_unit_test(observe_metrics_test SOURCES metrics_test.cpp LIBS lss_observe lss_eeprom_store)
lss_add_unit_test(observe_record_test SOURCES record_test.cpp record_options_test.cpp LIBS lss_record)
lss_add_unit_test(observe_replay_test SOURCES replay_test.cpp LIBS lss_replay)
# The trace's backlog under a stalled output, on a counted heap (its own binary: it replaces operator new).
lss_add_unit_test(observe_trace_memory_test SOURCES trace_memory_test.cpp LIBS lss_observe lss_eeprom_store)
