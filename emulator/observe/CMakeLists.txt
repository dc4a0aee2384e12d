# emulator/observe: taps on the bus and their writers.
# lss_record: the record file format and the --record tap (the daemon links it);
# lss_replay: `lss-emu replay`, which rebuilds buses through the daemon's bus setup.
add_library(lss_record STATIC record_format.cpp record_reader.cpp record_options.cpp recorder.cpp)
target_include_directories(lss_record PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_record PUBLIC lss_bus lss_daemon_options nlohmann_json::nlohmann_json Threads::Threads)

add_library(lss_replay STATIC record_replay.cpp record_replay_cli.cpp)
target_include_directories(lss_replay PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_replay PUBLIC lss_record lss_daemon CLI11::CLI11)
