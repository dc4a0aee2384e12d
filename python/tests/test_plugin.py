"""The pytest plugin seen from outside (pytester): fixtures and marker in a test
file of its own, a failing test's report showing the daemon's log, a daemon that
dies during a test turning into a teardown error."""

import pytest

pytest_plugins = ["pytester"]
pytestmark = pytest.mark.usefixtures("inner_pytest_finds_lss_emu")

INNER = '''
import os, signal, pytest

@pytest.mark.lss_emu(servos="3", boot_delay=0.2, physics="kinematic")
def test_marker(lss_emu, lss_emu_factory):
    other = lss_emu_factory(servos="5", boot_delay=0.2, physics="kinematic")
    lss_emu.wait_booted()
    other.wait_booted()
    assert lss_emu.query("#3QID") == "*3QID3"
    assert other.query("#5QID") == "*5QID5"

@pytest.mark.lss_emu(servos="3", boot_delay=0.2, physics="kinematic")
def test_fails(lss_emu):
    assert lss_emu.query("#9QID", timeout=0.05) == "*9QID9"

@pytest.mark.lss_emu(servos="3", boot_delay=0.2, physics="kinematic")
def test_dies(lss_emu):
    os.kill(lss_emu.proc.pid, signal.SIGKILL)
    lss_emu.proc.wait()
'''


def test_fixtures_marker_logs_and_exit_status(pytester):
    pytester.makepyfile(test_inner=INNER)
    result = pytester.runpytest_subprocess("-p", "lss_emu.pytest_plugin", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=2, failed=1, errors=1)
    out = result.stdout.str()
    assert "lss-emu log (" in out and "bus bus0: 1 x LSS-ST1 (IDs 3)" in out  # the failing test shows the log
    assert "ERROR at teardown of test_dies" in out and "exited with status -9" in out


def test_the_marker_is_registered(pytester):
    result = pytester.runpytest_subprocess("-p", "lss_emu.pytest_plugin", "--markers")
    result.stdout.fnmatch_lines(["@pytest.mark.lss_emu(servos=None, **options)*"])
