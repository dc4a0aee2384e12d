# The daemon benchmark is bench/daemon/run.sh (Python + pyserial against lss-emu);
# this is its baseline: an ideal paced echo on a pty (see paced_echo.cpp).
add_executable(lss_bench_paced_echo paced_echo.cpp)
target_link_libraries(lss_bench_paced_echo PRIVATE util)
