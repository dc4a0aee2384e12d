"""--write-mjcf FILE writes the model the first bus simulates and exits 0: one lss_<id>
hinge per servo holding the plant's edits (armature, damping, friction loss) and the
marker that says so. The written file is the simulated model: a session recorded on
the default model, replayed on the written file instead, gives the same bytes, sniff
and trace, byte for byte (and the file without its marker, edited twice, does not).
With --mjcf a user's robot is written merged with the edits. A bad file: exit 2."""

import json
import os
import subprocess
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET
import zlib

from lss_harness import Daemon, binary, query, run_cli, wait_answering

IDS = [0, 1, 2, 7, 250]
MARKER = "lss-emu:plant-edits"
ROBOT = """<mujoco model="robot">
  <compiler angle="radian"/>
  <worldbody>
    <body name="a" pos="0 0 0.1">
      <joint name="lss_1" type="hinge" axis="0 1 0" armature="0.001" damping="0.02"/>
      <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.01" mass="0.05" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
"""


def reseal(record_text, mjcf_path, mjcf_text):
    """The record with its first bus's model replaced, every line's crc chain recomputed."""
    out, chain = [], ""
    for n, line in enumerate(record_text.decode().splitlines()):
        body = line[:line.rindex(',"crc":"')] + "}"
        if n == 0:
            header = json.loads(body)
            header["options"]["buses"][0]["mjcf"] = mjcf_path
            header["buses"][0]["mjcf_text"] = mjcf_text
            body = json.dumps(header, separators=(",", ":"))
        chain = "%08x" % zlib.crc32(body.encode(), zlib.crc32(chain.encode()))
        out.append(body[:-1] + ',"crc":"%s"}' % chain)
    return ("\n".join(out) + "\n").encode()


class WriteMjcf(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="lss-e2e-mjcf-")
        self.base = ["--state-dir", os.path.join(self.tmp.name, "state"), "--pty", os.path.join(self.tmp.name, "tty")]
        self.path = os.path.join(self.tmp.name, "bus.xml")

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, *args):
        status, out, err = run_cli(*(self.base + list(args) + ["--write-mjcf", self.path]))
        self.assertEqual((status, out), (0, ""), err)
        with open(self.path) as f:
            return f.read()

    def test_written_model_has_one_edited_joint_per_servo_and_loads(self):
        config = os.path.join(self.tmp.name, "c.toml")
        with open(config, "w") as f:
            f.write("[[servo]]\nid = 7\nload = { mass_kg = 0.2, arm_m = 0.05 }\n")
        root = ET.fromstring(self.write("--config", config, "--servos", "0-2,7,250"))
        joints = list(root.iter("joint"))
        self.assertEqual(sorted(j.get("name") for j in joints), sorted("lss_%d" % i for i in IDS))
        for j in joints:  # the plant's edits are in the file
            for attr in ("armature", "damping", "frictionloss"):
                self.assertGreater(float(j.get(attr)), 0.0, (j.get("name"), attr))
        marker = [t.get("data") for t in root.iter("text") if t.get("name") == MARKER]
        self.assertEqual(marker, [" ".join("lss_%d=LSS-ST1" % i for i in IDS)])
        # MuJoCo loads it and binds every servo to its joint: the daemon runs on it and they answer.
        with Daemon("--mjcf", self.path, "--servos", "0-2,7,250", workdir=self.tmp.name) as d:
            port = d.open_pty()
            wait_answering(port, 250)
            for i in IDS:
                self.assertIsNotNone(query(port, "#%dQD" % i), "servo %d on the written model" % i)
            port.close()

    def test_a_session_on_the_default_model_replays_identically_on_the_written_file(self):
        self.write("--servos", "1-3")
        with open(self.path) as f:
            written = f.read()
        record = os.path.join(self.tmp.name, "s.rec")
        with Daemon("--servos", "1-3", "--seed", "3", "--record", record, workdir=self.tmp.name,
                    boot_delay=0.2, tcp=False) as d:
            port = d.open_pty(timeout=0.05)
            wait_answering(port, 1)
            port.write(b"#1D900\r#2D-450\r#3D1800\r")
            time.sleep(0.6)
            for _ in range(4):
                port.write(b"#1QD\r#2QV\r#3QWD\r")
                time.sleep(0.1)
            port.write(b"#1L\r#2D0\r")
            time.sleep(0.3)
            port.close()
            self.assertEqual(d.stop(), 0, d.log())
        with open(record, "rb") as f:
            text = f.read()

        def replay(name, record_bytes):
            rec = os.path.join(self.tmp.name, name + ".rec")
            with open(rec, "wb") as f:
                f.write(record_bytes)
            sniff, trace = (os.path.join(self.tmp.name, name + ext) for ext in (".sniff", ".csv"))
            r = subprocess.run([binary(), "replay", rec, "--as-fast-as-possible", "--sniff", sniff,
                                "--trace", trace, "--trace-rate", "500"], capture_output=True, timeout=60)
            with open(sniff, "rb") as f, open(trace, "rb") as g:
                return r, f.read(), g.read()

        default = replay("default", text)
        self.assertEqual(default[0].returncode, 0, default[0].stdout + default[0].stderr)
        self.assertIn(b"replay: output identical", default[0].stdout)
        on_file = replay("written", reseal(text, self.path, written))
        self.assertEqual(on_file[0].returncode, 0, on_file[0].stdout + on_file[0].stderr)
        self.assertIn(b"replay: output identical", on_file[0].stdout)
        self.assertGreater(len(default[2].splitlines()), 100)
        self.assertEqual(on_file[1], default[1])  # sniff
        self.assertEqual(on_file[2], default[2])  # trace: every position, current and temperature
        # Teeth: without its marker the file gets the edits a second time, and the physics differs.
        unmarked = written[:written.index("  <custom>")] + written[written.index("</custom>\n") + 10:]
        twice = replay("twice", reseal(text, self.path, unmarked))
        self.assertNotEqual(twice[2], default[2])

    def test_a_user_model_is_written_merged_with_the_edits(self):
        robot = os.path.join(self.tmp.name, "robot.xml")
        with open(robot, "w") as f:
            f.write(ROBOT)
        root = ET.fromstring(self.write("--mjcf", robot, "--servos", "1", "--model", "LSS-HS1"))
        self.assertEqual(root.get("model"), "robot")
        (j,) = [j for j in root.iter("joint") if j.get("name") == "lss_1"]
        self.assertGreater(float(j.get("armature")), 0.001)  # its own + the motor's
        self.assertGreater(float(j.get("damping")), 0.02)
        self.assertGreater(float(j.get("frictionloss")), 0.0)
        marker = [t.get("data") for t in root.iter("text") if t.get("name") == MARKER]
        self.assertEqual(marker, ["lss_1=LSS-HS1"])
        # Written again from the written file: the same values, not edited twice.
        again = os.path.join(self.tmp.name, "again.xml")
        status, out, err = run_cli(*(self.base + ["--mjcf", self.path, "--servos", "1", "--model", "LSS-HS1",
                                                  "--write-mjcf", again]))
        self.assertEqual(status, 0, err)
        (k,) = [k for k in ET.parse(again).getroot().iter("joint") if k.get("name") == "lss_1"]
        self.assertEqual((k.get("armature"), k.get("damping")), (j.get("armature"), j.get("damping")))
        # A servo of another model on the marked joint is refused, naming both.
        self.assert_exit2(["--mjcf", self.path, "--servos", "1", "--model", "LSS-ST1"], "lss_1", "LSS-HS1",
                          "LSS-ST1")

    def assert_exit2(self, args, *fragments):
        status, out, err = run_cli(*(self.base + args))
        lines = [l for l in err.splitlines() if l.strip()]
        self.assertEqual((status, out, len(lines)), (2, "", 1), err)
        for f in fragments:
            self.assertIn(f, lines[0])

    def test_errors(self):
        self.assert_exit2(["--write-mjcf", os.path.join(self.tmp.name, "no", "dir.xml")], "--write-mjcf", "dir.xml",
                          "cannot write")
        self.assert_exit2(["--write-mjcf", self.path, "--mjcf", os.path.join(self.tmp.name, "missing.xml")],
                          "--write-mjcf", "missing.xml")
        self.assertFalse(os.path.exists(self.path))

    def test_a_config_files_model_is_found_beside_it_from_any_working_directory(self):
        # models/hexapod.toml says mjcf = "hexapod.xml": relative to the file, not to the cwd.
        top = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        for cwd, config in ((self.tmp.name, os.path.join(top, "models", "hexapod.toml")),
                            (os.path.join(top, "tests"), os.path.join("..", "models", "hexapod.toml"))):
            out = os.path.join(self.tmp.name, "hexapod-written.xml")
            p = subprocess.run([binary(), *self.base, "--config", config, "--write-mjcf", out], cwd=cwd,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=30)
            self.assertEqual(p.returncode, 0, "from %s: %s" % (cwd, p.stderr.decode(errors="replace")))
            joints = {j.get("name") for j in ET.parse(out).getroot().iter("joint") if j.get("name")}
            self.assertTrue({"J11", "J63"} <= joints, "the hexapod's joints, from %s: %s" % (cwd, sorted(joints)))
        # A model the file names and that is not beside it: one line naming the key as typed and where it looked.
        os.makedirs(os.path.join(self.tmp.name, "cfg"))
        with open(os.path.join(self.tmp.name, "cfg", "c.toml"), "w") as f:
            f.write('mjcf = "robot.xml"\n')
        p = subprocess.run([binary(), *self.base, "--config", os.path.join("cfg", "c.toml")], cwd=self.tmp.name,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=30)
        self.assertEqual(p.returncode, 2)
        self.assertEqual(p.stderr.decode().strip(),
                         'lss-emu: error: cfg/c.toml: mjcf = "robot.xml": no such file (looked at cfg/robot.xml: '
                         "a relative path in a config file is relative to the file's directory)")


if __name__ == "__main__":
    unittest.main()
