# The daemon benchmark is bench/daemon/run.sh (Python + pyserial against lss-emu);
# this is its baseline: an ideal paced echo on a pty (see paced_echo.cpp).
add_executable(lss_bench_paced_echo paced_echo.cpp)
target_link_libraries(lss_bench_paced_echo PRIVATE util)

# lss-emu's own logic against a bare mj_step, in virtual time in one process (see bus_cost.cpp).
add_executable(lss_bench_bus_cost bus_cost.cpp)
target_link_libraries(lss_bench_bus_cost PRIVATE lss_daemon)

# Regression guard (label "perf", ~8 s): the daemon's CPU per simulated second against a bare
# mj_step of its own --write-mjcf model, failing above the limit in perf_guard.json (CI reads ~1.10-1.15);
# then the idle bus in virtual time (lss_bench_bus_cost) against the 1.10 target plus its margin.
add_test(NAME perf_daemon_cost
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/perf_guard.py --build ${PROJECT_BINARY_DIR})
set_tests_properties(perf_daemon_cost PROPERTIES LABELS perf TIMEOUT 60 RUN_SERIAL TRUE
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
