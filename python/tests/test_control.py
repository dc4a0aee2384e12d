"""lss_emu's control client against a real daemon: every endpoint, fault handles,
error answers as ControlError, the wait helpers; and the lss_emu fixture with its
marker (this file runs with the plugin loaded)."""

import pytest

from lss_emu import ControlClient, ControlError, Fault

pytestmark = pytest.mark.lss_emu(servos="1-2", boot_delay=0.2, physics="kinematic")


def test_servos_and_one_servo(lss_emu):
    assert [s["id"] for s in lss_emu.servos()] == [1, 2]
    assert lss_emu.servo(2)["model"] == "LSS-ST1"
    assert lss_emu.health()["status"] == "ok"
    with pytest.raises(ControlError) as e:
        lss_emu.servo(9)
    assert e.value.status == 404


def test_power_and_wait_booted(lss_emu):
    lss_emu.wait_booted()
    assert lss_emu.power(1, "off")["powered"] is False
    assert lss_emu.query("#1QID", timeout=0.1) is None
    lss_emu.power(1, "on")
    assert lss_emu.servo(1)["power_state"] == "booting"
    lss_emu.wait_booted(timeout=3)
    assert lss_emu.query("#1QID") == "*1QID1"
    lss_emu.power(1, "cycle")
    assert lss_emu.servo(1)["power_state"] == "booting"


def test_mode_is_stored_for_the_next_power_cycle(lss_emu):
    lss_emu.wait_booted()
    lss_emu.mode(2, "rc_position")
    lss_emu.power(2, "cycle")
    lss_emu.wait_booted(timeout=3)
    assert lss_emu.servo(2)["mode"] == "rc_position"  # read back in the words it is written in
    with pytest.raises(ControlError, match="mode"):
        lss_emu.mode(2, "sideways")


def test_environment(lss_emu):
    assert lss_emu.environment()["supply_mv"] == 11100
    assert lss_emu.environment(supply_mv=7400) == {"supply_mv": 7400, "ambient_dc": 250}
    assert lss_emu.environment(ambient_dc=400)["ambient_dc"] == 400
    assert lss_emu.bus()["environment"]["supply_mv"] == 7400


def test_faults_with_handles(lss_emu):
    lss_emu.wait_booted()
    drop = lss_emu.add_fault("drop_reply", servo=1)
    assert isinstance(drop, Fault) and drop.id.startswith("f")
    heat = lss_emu.add_fault("heat", servo=2, watts=5, duration_ms=60000)
    assert heat["watts"] == 5 and heat["servo"] == 2
    assert [f.id for f in lss_emu.faults()] == [drop.id, heat.id]
    assert lss_emu.fault(heat.id)["kind"] == "heat"
    assert lss_emu.query("#1QID", timeout=0.1) is None
    drop.remove()
    assert lss_emu.query("#1QID") == "*1QID1"
    assert lss_emu.bus()["counters"]["replies_dropped"] >= 1
    lss_emu.add_fault("noise", bytes_per_s=10)
    assert lss_emu.clear_faults() == 2
    assert lss_emu.faults() == []
    with pytest.raises(ControlError, match="delay_ms") as e:
        lss_emu.add_fault("delay_reply", servo=1)
    assert e.value.status == 400


def test_wait_status(lss_emu):
    lss_emu.wait_booted()
    lss_emu.send("#1L")
    assert lss_emu.wait_status(1, 1, timeout=2)["status"] == 1
    with pytest.raises(TimeoutError, match="servo 1: status 1"):
        lss_emu.wait_status(1, 10, timeout=0.2)


def test_several_buses(lss_emu_factory, tmp_path):
    config = tmp_path / "two.toml"
    config.write_text('[[bus]]\nname = "arm"\nservos = "1"\n\n[[bus]]\nname = "legs"\npty = "%s"\nservos = "7"\n'
                      % (tmp_path / "ttyLEGS"))
    emu = lss_emu_factory(config=str(config), boot_delay=0.2, physics="kinematic")
    assert [b["name"] for b in emu.buses()] == ["arm", "legs"]
    legs = emu.on_bus("legs")
    assert isinstance(legs, ControlClient)
    assert [s["id"] for s in legs.servos()] == [7]
    assert legs.bus()["name"] == "legs" and emu.bus()["name"] == "arm"
    legs.power(7, "off")
    assert legs.servo(7)["powered"] is False and emu.servo(1)["powered"] is True


@pytest.mark.lss_emu(servos="4")
def test_the_closest_marker_wins(lss_emu):
    assert [s["id"] for s in lss_emu.servos()] == [4]
    assert "--physics" in lss_emu.command()  # the module's mark still applies where not overridden
