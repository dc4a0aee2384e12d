# Cost of the sniffer and the trace on a 251-servo bus at 921600 (virtual time, CPU seconds).
add_executable(lss_bench_sniff_cost sniff_cost.cpp)
target_link_libraries(lss_bench_sniff_cost PRIVATE lss_observe lss_eeprom_store)
