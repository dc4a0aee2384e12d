# Physics benchmark: one emulator physics tick (control law + plant step for every
# servo) against a bare mj_step on an identical model, interleaved in one run
# (bench/physics/run.sh). The control law comes from lss_servo.
add_executable(lss_bench_physics bench_physics.cpp)
target_link_libraries(lss_bench_physics PRIVATE lss_physics lss_servo)
target_include_directories(lss_bench_physics PRIVATE ${LSS_INCLUDE_ROOT})
