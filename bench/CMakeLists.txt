# Benchmarks (Google Benchmark), one folder per area; scripts/bench.sh runs them.
add_subdirectory(protocol)
add_subdirectory(physics)
add_subdirectory(daemon)
