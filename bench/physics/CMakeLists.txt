# Physics benchmark: one emulator physics tick (control law + plant step for every
# servo) against a bare mj_step on an identical model, interleaved in one run
# (bench/physics/run.sh). The control law's source is compiled in, as in the tests.
add_executable(lss_bench_physics bench_physics.cpp ${LSS_INCLUDE_ROOT}/emulator/servo/controller.cpp)
target_link_libraries(lss_bench_physics PRIVATE lss_physics)
target_include_directories(lss_bench_physics PRIVATE ${LSS_INCLUDE_ROOT})
