"""End to end: the RFC 2217 endpoint through pyserial's own client
(serial_for_url("rfc2217://...")). A query is answered; the baud the client sets
is what the servos hear, as a pty's termios baud: after #5CB921600 + RESET servo
5 is silent at 115200 and answers once the port is reopened at 921600, where
servo 1 (still at 115200) is silent. Loopback unless --allow-remote; TOML per bus."""

import time

import pytest
import serial

from lss_emu import StartError

BOOT_S = 0.3
pytestmark = [pytest.mark.lss_emu(servos="1,5", boot_delay=BOOT_S, rfc2217=True, tcp=False),
              pytest.mark.filterwarnings("ignore::DeprecationWarning")]  # pyserial 3.5's rfc2217 thread setup


def query(port, text, timeout=0.3):
    port.reset_input_buffer()
    port.write(text.encode() + b"\r")
    port.timeout = timeout
    reply = port.read_until(b"\r")
    return reply[:-1].decode() if reply.endswith(b"\r") else None


def test_query_baud_change_and_a_servo_at_another_baud(lss_emu):
    assert lss_emu.ready["rfc2217"] == lss_emu.rfc2217_url
    assert lss_emu.rfc2217_url.startswith("rfc2217://127.0.0.1:") and not lss_emu.rfc2217_url.endswith(":0")
    lss_emu.wait_booted()
    port = serial.serial_for_url(lss_emu.rfc2217_url, baudrate=115200, timeout=0.3)
    assert query(port, "#1QID") == "*1QID1"
    assert query(port, "#5QB") == "*5QB115200"
    port.write(b"#5CB921600\r#5RESET\r")
    time.sleep(BOOT_S + 0.3)
    assert query(port, "#5QID") is None      # servo 5 listens at 921600 now: garbage to it
    assert query(port, "#1QID") == "*1QID1"  # servo 1 still at 115200
    port.close()
    port = serial.serial_for_url(lss_emu.rfc2217_url, baudrate=921600, timeout=0.3)
    assert query(port, "#5QID") == "*5QID5"
    assert query(port, "#1QID") is None
    port.baudrate = 115200  # SET-BAUDRATE on an open port applies at once, as tcsetattr
    assert query(port, "#1QID") == "*1QID1"
    port.close()
    assert "set 921600 baud" in lss_emu.log()


def test_every_endpoint_sees_every_reply(lss_emu):
    lss_emu.wait_booted()
    a = serial.serial_for_url(lss_emu.rfc2217_url, baudrate=115200, timeout=0.3)
    b = serial.serial_for_url(lss_emu.rfc2217_url, baudrate=115200, timeout=0.3)
    a.write(b"#1QID\r")
    assert a.read_until(b"\r") == b"*1QID1\r"
    assert b.read_until(b"\r") == b"*1QID1\r"
    a.close()
    b.close()


def test_loopback_unless_allow_remote(lss_emu_factory):
    with pytest.raises(StartError, match="rfc2217.*0.0.0.0:0.*--allow-remote"):
        lss_emu_factory(servos="1", rfc2217="0.0.0.0:0")


def test_per_bus_in_toml(lss_emu_factory, tmp_path):
    config = tmp_path / "two.toml"
    config.write_text('[[bus]]\nname = "a"\nservos = "1"\n\n[[bus]]\nname = "b"\npty = "none"\nservos = "2"\n'
                      'rfc2217 = "127.0.0.1:0"\n')
    emu = lss_emu_factory(config=str(config), boot_delay=BOOT_S, tcp=False)
    assert "rfc2217" not in emu.ready  # the first bus has none
    url = emu.ready["buses"][1]["rfc2217"]
    emu.wait_booted()
    port = serial.serial_for_url(url, baudrate=115200, timeout=0.3)
    assert query(port, "#2QID") == "*2QID2"
    port.close()
