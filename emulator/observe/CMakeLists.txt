# emulator/observe: what the bus's observer taps feed — the sniffer (JSON or
# text lines, live subscribers), the state trace (CSV), the metrics text and
# the record of --record, each written on a thread of its own. lss_observe and
# lss_record depend on the bus (lss_record also on the options, emulator/setup);
# lss_replay (`lss-emu replay`) rebuilds buses through emulator/setup's bus setup.
add_library(lss_observe STATIC
  line_writer.cpp
  metrics.cpp
  sniff_cli.cpp
  sniff_record.cpp
  sniffer.cpp
  trace.cpp
)
target_include_directories(lss_observe PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_observe PUBLIC lss_bus Threads::Threads PRIVATE nlohmann_json::nlohmann_json)

add_library(lss_record STATIC record_format.cpp record_reader.cpp record_options.cpp recorder.cpp)
target_include_directories(lss_record PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_record PUBLIC lss_bus lss_options nlohmann_json::nlohmann_json Threads::Threads)

add_library(lss_replay STATIC record_replay.cpp record_replay_cli.cpp)
target_include_directories(lss_replay PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_replay PUBLIC lss_record lss_observe lss_bus_setup CLI11::CLI11)
