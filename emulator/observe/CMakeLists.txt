# emulator/observe: what the bus's observer taps feed — the sniffer (JSON or
# text lines, live subscribers), the state trace (CSV) and the metrics text,
# each written through a bounded queue on a thread of its own. Depends on the
# bus only; nothing below it depends on this.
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
