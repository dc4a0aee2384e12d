# tests/observe: the record file (format, damage) and deterministic replay (virtual time).
lss_add_unit_test(observe_record_test SOURCES record_test.cpp LIBS lss_record)
lss_add_unit_test(observe_replay_test SOURCES replay_test.cpp LIBS lss_replay)
