"""The walker (walker.py) on the hexapod (models/hexapod.toml) in lss-emu: every period's
broadcast-slot state read is complete at 60 Hz; the robot stands at its height and walks
forward, as GET /v1/world shows the torso; no servo goes to safe mode in a 30 s walk; the
femurs draw more current standing than with the torso held in the air. Each test gets its own
daemon from the lss_emu fixture/factory. Run from the repository (about a minute):
``PYTHONPATH=python /usr/bin/python3 -m pytest -p lss_emu.pytest_plugin examples/hexapod``."""

import json
import math
import os
import subprocess
import sys
import threading
import time

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.normpath(os.path.join(HERE, "..", ".."))
CONFIG = os.path.join(TOP, "models", "hexapod.toml")
MJCF = os.path.join(TOP, "models", "hexapod.xml")
WALKER = os.path.join(HERE, "walker.py")
STANDING_HEIGHT_M = 0.10  # models/README.md, "The hexapod": the torso centre standing
SAFE_MODE_STATUS = 10


def start_hexapod(factory, mjcf=MJCF):
    # The command-line --mjcf wins over the config's own (hexapod.xml beside it): a test may give another model.
    emu = factory(config=CONFIG, mjcf=mjcf, boot_delay=0.3)
    emu.wait_booted()
    return emu


class WalkerRun:
    """walker.py as a child process; `wait_for(line)` blocks until it printed that line."""

    def __init__(self, emu, tmp_path, *args):
        self.summary_path = str(tmp_path / ("summary-%d.json" % id(self)))
        self.proc = subprocess.Popen([sys.executable, WALKER, emu.pty, "--summary", self.summary_path, *args],
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines = []
        self._cond = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            with self._cond:
                self.lines.append(line.rstrip("\n"))
                self._cond.notify_all()
        with self._cond:
            self.lines.append(None)
            self._cond.notify_all()

    def wait_for(self, text, timeout=60):
        with self._cond:
            ok = self._cond.wait_for(lambda: text in self.lines or None in self.lines, timeout)
            assert ok and text in self.lines, "walker never printed %r; it printed %r" % (text, self.lines)

    def finish(self, timeout=60):
        assert self.proc.wait(timeout) == 0, "walker failed: %s" % "\n".join(l for l in self.lines if l)
        with open(self.summary_path) as f:
            return json.load(f)


def torso_pose(emu):
    """(x, y, z, yaw) of the torso from GET /v1/world."""
    world = emu.request("GET", "/v1/world")
    body = next(b for b in world["bodies"] if b["name"] == "torso")
    w, x, y, z = body["quat"]
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return body["pos"][0], body["pos"][1], body["pos"][2], yaw


def test_stands_and_walks_forward_reading_every_period(lss_emu_factory, tmp_path):
    emu = start_hexapod(lss_emu_factory)
    run = WalkerRun(emu, tmp_path, "--walk-s", "30")
    run.wait_for("phase walk")
    x0, y0, z0, yaw0 = torso_pose(emu)
    assert abs(z0 - STANDING_HEIGHT_M) <= 0.2 * STANDING_HEIGHT_M, "standing torso at %.3f m" % z0
    time.sleep(10.0)
    x1, y1, z1, _ = torso_pose(emu)
    forward = (x1 - x0) * math.cos(yaw0) + (y1 - y0) * math.sin(yaw0)
    print("standing at %.3f m, walking at %.3f m, %.3f m forward in 10 s" % (z0, z1, forward))
    assert forward >= 0.10, "walked %.3f m forward in 10 s" % forward
    assert abs(z1 - STANDING_HEIGHT_M) <= 0.2 * STANDING_HEIGHT_M, "walking torso at %.3f m" % z1
    run.wait_for("phase stop")
    statuses = {s["id"]: s["status"] for s in emu.servos()}
    assert SAFE_MODE_STATUS not in statuses.values(), "safe mode after the 30 s walk: %s" % statuses
    summary = run.finish()
    # 60 Hz: 1 s to sit, 2 s to rise, 1 s of hold, 30 s of walk, 0.5 s of stop.
    assert summary["periods"] >= 34 * 60, summary
    assert summary["incomplete_periods"] == 0, summary


def held_in_the_air(tmp_path):
    """The hexapod with its torso welded 0.5 m above the floor: the feet touch nothing."""
    with open(MJCF) as f:
        xml = f.read()
    assert '<freejoint name="torso"/>' in xml and '<body name="torso" pos="0 0 0.125">' in xml
    xml = xml.replace('<freejoint name="torso"/>', "").replace(
        '<body name="torso" pos="0 0 0.125">', '<body name="torso" pos="0 0 0.5">')
    path = tmp_path / "hexapod-held.xml"
    path.write_text(xml)
    return str(path)


def test_standing_femurs_carry_the_body(lss_emu_factory, tmp_path):
    standing = start_hexapod(lss_emu_factory)
    on_floor = WalkerRun(standing, tmp_path, "--walk-s", "0").finish()
    held = start_hexapod(lss_emu_factory, mjcf=held_in_the_air(tmp_path))
    in_air = WalkerRun(held, tmp_path, "--walk-s", "0").finish()
    print("femur QC standing %.1f mA, in the air %.1f mA" % (on_floor["stand_femur_ma"], in_air["stand_femur_ma"]))
    assert on_floor["incomplete_periods"] == 0 and in_air["incomplete_periods"] == 0
    # QC is the supply current: 70 mA idle plus duty x motor current, so a holding torque shows
    # as a few mA (on the floor ~0.1 N m: ~12 mA above idle; in the air ~0.05 N m: ~4 mA).
    assert on_floor["stand_femur_ma"] > in_air["stand_femur_ma"] + 4, (on_floor, in_air)
