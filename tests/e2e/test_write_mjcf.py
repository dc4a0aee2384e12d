"""--write-mjcf FILE writes the MJCF the first bus would generate and exits 0; the file
has one lss_<id> hinge per servo and loads in MuJoCo: a daemon given it as --mjcf runs
the same servos. A bus with its own model, or an unwritable file: exit 2, one line."""

import os
import tempfile
import unittest
import xml.etree.ElementTree as ET

from lss_harness import Daemon, query, run_cli, wait_answering

IDS = [0, 1, 2, 7, 250]


class WriteMjcf(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="lss-e2e-mjcf-")
        self.base = ["--state-dir", os.path.join(self.tmp.name, "state"), "--pty", os.path.join(self.tmp.name, "tty")]
        self.path = os.path.join(self.tmp.name, "bus.xml")

    def tearDown(self):
        self.tmp.cleanup()

    def test_written_model_has_one_joint_per_servo_and_loads(self):
        config = os.path.join(self.tmp.name, "c.toml")
        with open(config, "w") as f:
            f.write("[[servo]]\nid = 7\nload = { mass_kg = 0.2, arm_m = 0.05 }\n")
        status, out, err = run_cli(*(self.base + ["--config", config, "--servos", "0-2,7,250",
                                                  "--write-mjcf", self.path]))
        self.assertEqual((status, out), (0, ""), err)
        joints = [j.get("name") for j in ET.parse(self.path).getroot().iter("joint")]
        self.assertEqual(sorted(joints), sorted("lss_%d" % i for i in IDS))
        # MuJoCo loads it and binds every servo to its joint: the daemon runs on it and they answer.
        with Daemon("--mjcf", self.path, "--servos", "0-2,7,250", workdir=self.tmp.name) as d:
            port = d.open_pty()
            wait_answering(port, 250)
            for i in IDS:
                self.assertIsNotNone(query(port, "#%dQD" % i), "servo %d on the written model" % i)
            port.close()

    def assert_exit2(self, args, *fragments):
        status, out, err = run_cli(*(self.base + args))
        lines = [l for l in err.splitlines() if l.strip()]
        self.assertEqual((status, out, len(lines)), (2, "", 1), err)
        for f in fragments:
            self.assertIn(f, lines[0])

    def test_errors(self):
        self.assert_exit2(["--write-mjcf", os.path.join(self.tmp.name, "no", "dir.xml")], "--write-mjcf", "dir.xml",
                          "cannot write")
        self.assert_exit2(["--write-mjcf", self.path, "--mjcf", "/some/robot.xml"], "--write-mjcf", "robot.xml",
                          "its own model")
        self.assertFalse(os.path.exists(self.path))


if __name__ == "__main__":
    unittest.main()
