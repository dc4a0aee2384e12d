"""lss_emu.Emulator: start, READY fields, LSS over the pty, clean stop, and
every wrong use raising an exception that carries the daemon's own error line."""

import os
import shutil
import signal
import stat
import subprocess
import sys

import pytest
import serial

import lss_emu
from lss_emu import (BinaryNotFound, ControlClient, ControlError, Emulator, EmulatorError, StartError,
                     UnknownOption, find_binary)
from lss_emu.emulator import option_args

FAST = dict(boot_delay=0.2, physics="kinematic")


def test_starts_on_fresh_paths_and_ports_and_stops_cleanly():
    with Emulator(servos="1-2", **FAST) as emu:
        assert os.path.islink(emu.pty) and emu.pty.startswith(emu.workdir)
        assert emu.tcp_url.startswith("socket://127.0.0.1:") and not emu.tcp_url.endswith(":0")
        assert emu.control_url.startswith("http://127.0.0.1:")
        assert emu.ready["pty"] == emu.pty
        emu.wait_booted()
        assert emu.query("#2QID") == "*2QID2"
        assert emu.query("#7QID", timeout=0.1) is None  # no such servo: silence
        tcp = serial.serial_for_url(emu.tcp_url, timeout=1)
        tcp.write(b"#1QID\r")
        assert tcp.read_until(b"\r") == b"*1QID1\r"
        tcp.close()
        workdir = emu.workdir
    assert emu.returncode == 0
    assert not os.path.exists(workdir)  # removed after a clean stop


def test_two_at_once_do_not_share_anything():
    with Emulator(servos="1", **FAST) as a, Emulator(servos="1", **FAST) as b:
        assert a.pty != b.pty and a.control_url != b.control_url and a.tcp_url != b.tcp_url
        a.wait_booted()
        b.wait_booted()
        a.send("#1CLED3")
        assert a.query("#1QLED1") == "*1QLED3"
        assert b.query("#1QLED1") == "*1QLED0"  # separate state dirs


def test_options_become_daemon_arguments():
    assert option_args({"boot_delay": 0.3, "allow_remote": True, "seed": None, "servos": [1, 2]}) == [
        "--boot-delay", "0.3", "--allow-remote", "--servos", "1,2"]
    emu = Emulator(servos="3", model="LSS-HS1", timing="fast", extra_args=["--log-level", "debug"], binary="/x",
                   workdir="/w")
    cmd = emu.command()
    assert cmd[0] == "/x"
    assert cmd[cmd.index("--servos") + 1] == "3" and cmd[cmd.index("--model") + 1] == "LSS-HS1"
    assert cmd[cmd.index("--pty") + 1] == "/w/ttyLSS" and cmd[-2:] == ["--log-level", "debug"]


def test_an_unknown_keyword_is_a_type_error_with_the_daemon_line():
    with pytest.raises(TypeError) as e:
        Emulator(servos="1", baudd=115200).start()
    assert isinstance(e.value, UnknownOption)
    assert "'baudd'" in str(e.value)
    assert "lss-emu: error:" in str(e.value) and "--baudd" in str(e.value)


def test_a_bad_value_raises_with_the_daemon_line():
    emu = Emulator(servos="1", baud=1234)
    with pytest.raises(StartError) as e:
        emu.start()
    assert "lss-emu: error: --baud = 1234: unsupported baud" in str(e.value)
    assert not isinstance(e.value, TypeError)
    assert emu.stop() == 2  # nothing left to stop: no second error
    assert not os.path.exists(emu.workdir), "a failed start leaves its temporary workdir behind"


def test_a_failed_start_keeps_its_workdir_when_asked():
    emu = Emulator(servos="1", baud=1234, keep_workdir=True)
    with pytest.raises(StartError, match="log kept at"):
        emu.start()
    try:
        assert "--baud = 1234" in open(os.path.join(emu.workdir, "lss-emu.log")).read()
    finally:
        shutil.rmtree(emu.workdir)


def test_a_daemon_that_exits_at_start_raises_with_its_line(tmp_path):
    mjcf = tmp_path / "broken.xml"
    mjcf.write_text("<mujoco><worldbody><body>")
    with pytest.raises(StartError) as e:
        Emulator(servos="1", mjcf=str(mjcf)).start()
    assert "lss-emu: error: --mjcf = %s" % mjcf in str(e.value)


def test_a_missing_binary_says_where_it_looked(monkeypatch, tmp_path):
    monkeypatch.setenv("LSS_EMU", str(tmp_path / "nope"))
    with pytest.raises(BinaryNotFound, match="LSS_EMU=.*nope: no executable"):
        Emulator(servos="1").start()
    monkeypatch.delenv("LSS_EMU")
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    built = [p for p in (os.path.join(repo, d, "lss-emu") for d in ("build", "build-release")) if os.path.isfile(p)]
    if built:
        assert find_binary() == built[0]  # the repository's build dir, next to the package
    else:
        with pytest.raises(BinaryNotFound, match="PATH has no lss-emu"):
            find_binary()
    fake = tmp_path / "lss-emu"
    fake.write_text("#!/bin/sh\necho 'lss-emu: error: I am a fake' >&2\nexit 2\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    assert find_binary() == str(fake)  # PATH comes before the build dirs
    with pytest.raises(StartError, match="lss-emu: error: I am a fake"):
        Emulator(servos="1").start()


def test_an_installed_copy_outside_the_repository_says_what_it_searched(tmp_path):
    """The package away from any source tree, no LSS_EMU, nothing on PATH: one line naming
    LSS_EMU, PATH and the build directories, and the ways to fix it."""
    package = os.path.dirname(os.path.abspath(lss_emu.__file__))
    shutil.copytree(package, tmp_path / "site" / "lss_emu", ignore=shutil.ignore_patterns("__pycache__"))
    env = {"PYTHONPATH": str(tmp_path / "site"), "PATH": str(tmp_path), "PYTHONDONTWRITEBYTECODE": "1"}
    p = subprocess.run([sys.executable, "-c", "import lss_emu\ntry:\n lss_emu.find_binary()\n"
                        "except lss_emu.BinaryNotFound as e:\n print(e)"], env=env, cwd=tmp_path,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=30)
    lines = p.stdout.splitlines()
    assert len(lines) == 1, p.stdout
    for part in ("lss-emu not found", "LSS_EMU is not set", "PATH has no lss-emu", "build/ or build-release/",
                 "install the .deb", "cmake --build build --target lss-emu", "set LSS_EMU="):
        assert part in lines[0], lines[0]


def test_a_bad_exit_raises_and_keeps_the_log():
    emu = Emulator(servos="1", **FAST).start()
    os.kill(emu.proc.pid, signal.SIGKILL)
    with pytest.raises(EmulatorError, match="exited with status -9"):
        emu.stop()
    assert os.path.isfile(emu.log_path) and "bus0" in emu.log()


def test_a_failing_body_keeps_the_log_and_names_it():
    with pytest.raises(AssertionError) as e:
        with Emulator(servos="1", **FAST) as emu:
            assert False, "host code failed"
    assert emu.returncode == 0
    assert any(emu.log_path in note for note in e.value.__notes__)
    assert os.path.isfile(emu.log_path)


def test_a_daemon_with_a_token_file_is_driven_with_its_token(tmp_path):
    token_file = tmp_path / "token"
    token_file.write_text("py-token-0123456789\n")
    with Emulator(servos="1", control_token_file=str(token_file), **FAST) as emu:
        emu.wait_booted()
        assert [s["id"] for s in emu.servos()] == [1]
        assert emu.on_bus("bus0").servos()[0]["id"] == 1
        with pytest.raises(ControlError) as e:
            ControlClient(emu.control_url).servos()
        assert e.value.status == 401
        assert ControlClient(emu.control_url, token="py-token-0123456789").health()["status"] == "ok"
