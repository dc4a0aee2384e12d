# tests/e2e: the real daemon through its pty and TCP endpoints, Python 3 +
# pyserial (/usr/bin/python3, Debian's python3-serial). Label "e2e".
if(TARGET lss-emu)
  set(LSS_E2E_PYTHON /usr/bin/python3)
  foreach(t ready boot move timing clients options lifecycle chained_read)
    add_test(NAME e2e_${t} COMMAND ${LSS_E2E_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.py -v)
    set_tests_properties(e2e_${t} PROPERTIES LABELS e2e TIMEOUT 120
                         ENVIRONMENT "LSS_EMU=$<TARGET_FILE:lss-emu>;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
  # Timing tests measure wall-clock latencies: keep them off a machine busy with the other tests.
  set_tests_properties(e2e_timing PROPERTIES RUN_SERIAL TRUE)
endif()

# The control API's end-to-end tests (emulator/control's engineer owns control.cmake).
if(TARGET lss-emu AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/control.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/control.cmake)
endif()
