# End-to-end tests of the control API, scenario files and fault injection
# (tests/e2e/test_control_*.py, test_faults_*.py). Included by
# tests/e2e/CMakeLists.txt, whose LSS_E2E_ENV gives $LSS_EMU and the PYTHONPATH
# of lss_harness.py. Each file is a unittest script run with /usr/bin/python3
# against the built daemon. They run beside other tests (ctest -j): their waits
# poll for the condition with generous limits, their silences ("no reply within
# 0.3 s") cannot be broken by a late daemon, and their windows (late replies,
# boot silence, scenario times) are wide enough for a loaded 2-core machine.
include_guard(GLOBAL)
file(GLOB LSS_CONTROL_E2E_TESTS CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_LIST_DIR}/test_control_*.py
  ${CMAKE_CURRENT_LIST_DIR}/test_faults_*.py)
foreach(script ${LSS_CONTROL_E2E_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME e2e_${name} COMMAND ${LSS_E2E_PYTHON} ${script})
  set_tests_properties(e2e_${name} PROPERTIES
    LABELS e2e
    TIMEOUT 400
    ENVIRONMENT "${LSS_E2E_ENV}")
endforeach()
