# Protocol benchmark: frames parsed and looked up per second (bench/protocol/run.sh).
add_executable(lss_bench_protocol bench_protocol.cpp)
target_link_libraries(lss_bench_protocol PRIVATE lss_protocol benchmark::benchmark)
