"""The host program (host.py) against lss-emu, with faults: a lost reply, a servo
that overheats, a supply that browns out. Each test gets its own daemon from the
lss_emu fixture (options from the marker); run with
``python3 -m pytest examples/host-test`` once the lss_emu package is installed."""

import os
import subprocess
import sys

import pytest

import host

pytestmark = pytest.mark.lss_emu(servos="1-2", boot_delay=0.3)


@pytest.fixture
def bus(lss_emu):
    lss_emu.wait_booted()
    with lss_emu.serial() as port:
        yield host.Bus(port)


def test_reads_positions_and_moves(bus):
    assert set(bus.positions([1, 2])) == {1, 2}
    assert abs(bus.move(1, 450) - 450) <= 20


def test_a_lost_reply_is_a_timeout_not_a_hang(lss_emu, bus):
    fault = lss_emu.add_fault("drop_reply", servo=1)
    positions = bus.positions([1, 2])
    assert positions[1] is None and positions[2] is not None
    with pytest.raises(host.NoReply):
        bus.move(1, 450)
    assert lss_emu.bus()["counters"]["replies_dropped"] == 2 * (1 + bus.retries)  # QD and Q, each retried
    fault.remove()
    assert bus.positions([1])[1] is not None


def test_an_overheating_servo_stops_the_move(lss_emu_factory, tmp_path):
    hot_room = tmp_path / "hot.toml"
    hot_room.write_text("ambient_dc = 780\n")  # 78 °C around the servos: safe mode (85 °C) comes in seconds
    emu = lss_emu_factory(servos="1-2", boot_delay=0.3, config=str(hot_room))
    emu.wait_booted()
    emu.add_fault("heat", servo=1, watts=100)
    emu.wait_status(1, host.SAFE_MODE_STATUS, timeout=30)
    with emu.serial() as port, pytest.raises(host.SafeMode) as e:
        host.Bus(port).move(1, 900)
    assert e.value.reason == 3 and "temperature" in str(e.value)


def test_a_brownout_stops_the_move(lss_emu, bus):
    low_mv = bus.query(1, "QVT") - 1000  # below the model's minimum supply
    lss_emu.environment(supply_mv=low_mv)
    lss_emu.wait_status(2, host.SAFE_MODE_STATUS, timeout=5)
    with pytest.raises(host.SafeMode) as e:
        bus.move(2, 900)
    assert e.value.reason == 2


def test_the_program_reports_safe_mode_in_its_exit_status(lss_emu):
    lss_emu.wait_booted()
    here = os.path.dirname(os.path.abspath(__file__))
    run = [sys.executable, os.path.join(here, "host.py"), lss_emu.pty, "--move", "1:300"]
    ok = subprocess.run(run, stdout=subprocess.PIPE, text=True, timeout=30)
    assert ok.returncode == 0 and "servo 1 moved to" in ok.stdout
    lss_emu.environment(supply_mv=4000)
    lss_emu.wait_status(1, host.SAFE_MODE_STATUS, timeout=5)
    failed = subprocess.run(run, stdout=subprocess.PIPE, text=True, timeout=30)
    assert failed.returncode == 3 and "servo 1 is in safe mode: input voltage out of range" in failed.stdout
