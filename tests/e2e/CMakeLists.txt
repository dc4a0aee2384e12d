# tests/e2e: the real daemon through its pty and TCP endpoints, Python 3 +
# pyserial (/usr/bin/python3, Debian's python3-serial). Label "e2e". Every
# script imports the one harness, lss_harness.py, from this folder (PYTHONPATH).
set(LSS_E2E_PYTHON /usr/bin/python3)
set(LSS_E2E_ENV "LSS_EMU=$<TARGET_FILE:lss-emu>;PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
foreach(t ready boot move timing clients options lifecycle crash_safety replay chained_read observe write_mjcf)
  add_test(NAME e2e_${t} COMMAND ${LSS_E2E_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.py -v)
  set_tests_properties(e2e_${t} PROPERTIES LABELS e2e TIMEOUT 120 ENVIRONMENT "${LSS_E2E_ENV}")
endforeach()
# test_pty_churn.py: the churn of issue 14 and the reconnects of issue 24, overlapping under -j2.
foreach(entry "pty_churn:PtyChurn" "pty_reconnect:PtyReconnect")
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 cases)
  add_test(NAME e2e_${name} COMMAND ${LSS_E2E_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_pty_churn.py -v ${cases})
  set_tests_properties(e2e_${name} PROPERTIES LABELS e2e TIMEOUT 120 ENVIRONMENT "${LSS_E2E_ENV}")
endforeach()
# test_floods.py: one CTest entry per flood of the host line (each waits ~12 s of wire, so -j2 overlaps them).
foreach(entry "floods:Floods ControlPort" "flood_pty:HostLine.test_pty_flood_takes_its_wire_time_and_loses_nothing"
        "flood_tcp:HostLine.test_tcp_flood_takes_its_wire_time_and_loses_nothing"
        "flood_rfc2217:HostLine.test_rfc2217_flood_takes_its_wire_time_and_loses_nothing"
        "flood_fast:HostLine.test_ten_mebibytes_under_fast_timing_then_the_query_answered")
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 cases)
  separate_arguments(cases)
  add_test(NAME e2e_${name} COMMAND ${LSS_E2E_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_floods.py -v ${cases})
  set_tests_properties(e2e_${name} PROPERTIES LABELS e2e TIMEOUT 120 ENVIRONMENT "${LSS_E2E_ENV}")
endforeach()
# Timing tests measure wall-clock latencies: keep them off a machine busy with the other tests.
set_tests_properties(e2e_timing PROPERTIES RUN_SERIAL TRUE)

# Broadcast slots driven as Lynxmotion's ROS 2 bus plugin drives them (slots_loop.cpp, C++): 600
# periods at 60 Hz, 18 servos at 921600, about 11 s. The same program is the loop-rate benchmark
# (--bench N, docs/benchmarks.md).
add_executable(lss_slots_loop slots_loop.cpp)
add_test(NAME e2e_broadcast_slots COMMAND lss_slots_loop --lss-emu $<TARGET_FILE:lss-emu>)
# It keeps a 60 Hz loop against the daemon's real-time wire for 10 s: beside light tests, never
# beside another real-time loop or the browser (the lss_realtime lock, below).
set_tests_properties(e2e_broadcast_slots PROPERTIES LABELS e2e TIMEOUT 120 RESOURCE_LOCK lss_realtime)

# The control API's end-to-end tests (test_control_*.py, test_faults_*.py).
include(${CMAKE_CURRENT_SOURCE_DIR}/control.cmake)

# The Python package (python/: its own tests, pip install into a venv, the README's pytest example)
# and the host-test example (examples/host-test/), run by pytest with the package's plugin.
set(LSS_PYTEST /usr/bin/python3 -m pytest -q -p no:cacheprovider -p lss_emu.pytest_plugin)
set(LSS_PYTEST_ENV "LSS_EMU=$<TARGET_FILE:lss-emu>;PYTHONPATH=${PROJECT_SOURCE_DIR}/python;PYTHONDONTWRITEBYTECODE=1")
foreach(t emulator control plugin install readme)
  add_test(NAME python_${t} COMMAND ${LSS_PYTEST} ${PROJECT_SOURCE_DIR}/python/tests/test_${t}.py)
  set_tests_properties(python_${t} PROPERTIES LABELS e2e TIMEOUT 120 ENVIRONMENT "${LSS_PYTEST_ENV}")
endforeach()
add_test(NAME example_host_test COMMAND ${LSS_PYTEST} ${PROJECT_SOURCE_DIR}/examples/host-test)
set_tests_properties(example_host_test PROPERTIES LABELS e2e TIMEOUT 120 ENVIRONMENT "${LSS_PYTEST_ENV}")
# The hexapod walker (examples/hexapod/): a 30 s walk at 60 Hz in real time, about 45 s. Its reads
# and its walk keep the wall clock, with margins for a loaded machine (a read is incomplete only
# after 1 s; 10 cm in 10 s where it walks ~45): beside light tests, never beside the other
# real-time loop or the browser (the lss_realtime lock).
add_test(NAME example_hexapod COMMAND ${LSS_PYTEST} ${PROJECT_SOURCE_DIR}/examples/hexapod)
set_tests_properties(example_hexapod PROPERTIES LABELS e2e TIMEOUT 240 RESOURCE_LOCK lss_realtime
                     ENVIRONMENT "${LSS_PYTEST_ENV}")
# RFC 2217 through pyserial's own client (rfc2217://), written with the package's fixtures.
add_test(NAME e2e_rfc2217 COMMAND ${LSS_PYTEST} ${CMAKE_CURRENT_SOURCE_DIR}/test_rfc2217.py)
set_tests_properties(e2e_rfc2217 PROPERTIES LABELS e2e TIMEOUT 120 ENVIRONMENT "${LSS_PYTEST_ENV}")
# The dashboard in headless Chromium (Debian's chromium, chromium-driver, python3-selenium):
# label "browser" too, so `ctest -L browser` runs it alone. The browser takes about a core: it
# shares the machine with light tests only (the lss_realtime lock keeps the real-time loops away).
add_test(NAME e2e_dashboard COMMAND ${LSS_E2E_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_dashboard.py -v)
set_tests_properties(e2e_dashboard PROPERTIES LABELS "e2e;browser" RESOURCE_LOCK lss_realtime TIMEOUT 240
                     ENVIRONMENT "${LSS_E2E_ENV}")

# A fresh clone has no Testing/Temporary/CTestCostData.txt, so `ctest -j` would start the tests in
# the order they are declared and end on a long one alone. COST (about the seconds each takes on
# the 2-core CI machine) starts the longest first; after a run, ctest's own measurements take over.
foreach(entry "example_hexapod:45" "e2e_dashboard:21" "e2e_test_faults_physical:17"
        "e2e_flood_rfc2217:12" "e2e_flood_pty:12" "e2e_flood_tcp:12" "e2e_test_control_events:12"
        "e2e_broadcast_slots:11" "python_install:11" "e2e_test_faults_wire:9" "e2e_crash_safety:8")
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 seconds)
  set_tests_properties(${name} PROPERTIES COST ${seconds})
endforeach()
