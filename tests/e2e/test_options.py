"""Bad options and config files exit with status 2 and one clear line naming
the key and the value; --help lists every option with defaults; --list-commands
prints the Markdown command table."""

import os
import tempfile
import time
import unittest

from lss_harness import Daemon, run_cli


class BadOptions(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="lss-e2e-opt-")
        self.base = ["--state-dir", os.path.join(self.tmp.name, "state"), "--pty",
                     os.path.join(self.tmp.name, "tty")]

    def tearDown(self):
        self.tmp.cleanup()

    def config(self, text):
        path = os.path.join(self.tmp.name, "c.toml")
        with open(path, "w") as f:
            f.write(text)
        return path

    def assert_exit2(self, args, *fragments):
        status, out, err = run_cli(*(self.base + args))
        self.assertEqual(status, 2, "args %s: status %s, stderr %r" % (args, status, err))
        self.assertEqual(out, "", "nothing on stdout (no READY)")
        lines = [l for l in err.splitlines() if l.strip()]
        self.assertEqual(len(lines), 1, "one line expected: %r" % err)
        for f in fragments:
            self.assertIn(f, lines[0])

    def test_bad_command_line(self):
        self.assert_exit2(["--baud", "1234"], "--baud", "1234", "unsupported baud")
        self.assert_exit2(["--servos", "3-1"], "--servos", "3-1")
        self.assert_exit2(["--servos", "0-300"], "--servos", "0-300")
        self.assert_exit2(["--model", "LSS-XX"], "--model", "LSS-XX")
        self.assert_exit2(["--tcp", "0.0.0.0:0"], "0.0.0.0:0", "--allow-remote")
        self.assert_exit2(["--tcp", "127.0.0.1"], "127.0.0.1", "HOST:PORT")
        self.assert_exit2(["--timing", "slow"], "--timing", "slow")
        self.assert_exit2(["--boot-delay", "-3"], "--boot-delay")
        self.assert_exit2(["--frobnicate"], "frobnicate")

    def assert_exact(self, args, line, base=None):
        """Exit 2, nothing on stdout, exactly `line` on stderr, and nothing created: no pty link."""
        status, out, err = run_cli(*((self.base if base is None else base) + args))
        self.assertEqual((status, out, err), (2, "", line + "\n"), "args %s" % args)
        self.assertFalse(os.path.lexists(self.base[3]), "the pty link exists after the failure")

    def test_messages_name_what_was_typed(self):
        self.assert_exact(["--mjcf", "/nonexistent.xml"], "lss-emu: error: --mjcf = /nonexistent.xml: no such file")
        bad_xml = self.config("<mujoco")
        status, _, err = run_cli(*(self.base + ["--mjcf", bad_xml]))
        self.assertEqual((status, len(err.splitlines())), (2, 1), err)
        self.assertTrue(err.startswith("lss-emu: error: --mjcf = %s: " % bad_xml), err)
        afile = self.config("")
        self.assert_exact(["--state-dir", afile], "lss-emu: error: --state-dir = %s: not a directory" % afile,
                          base=self.base[2:])
        self.assert_exact(["--servo", "1"], "lss-emu: error: unknown option --servo (did you mean --servos?)")
        self.assert_exact(["--boot-dealy", "1"], "lss-emu: error: unknown option --boot-dealy (did you mean --boot-delay?)")
        self.assert_exact(["--frobnicate"], "lss-emu: error: unknown option --frobnicate (see --help)")
        self.assert_exact(["1"], "lss-emu: error: unexpected argument 1 (options start with --; see --help)")
        status, out, err = run_cli("ctl", "power", "sideways", "2")
        self.assertEqual((status, out, len(err.splitlines())), (2, "", 1), err)
        self.assertTrue(err.startswith("lss-emu ctl: error: ") and "sideways" in err, err)

    def test_files_are_checked_before_anything_is_created(self):
        """Scenario, token file and model errors come before the pty and before any log line."""
        missing = os.path.join(self.tmp.name, "missing.toml")
        self.assert_exact(["--scenario", missing], "lss-emu: error: --scenario = %s: no such file" % missing)
        scenario = self.config('[[event]]\nat_s = 1\naction = "power"\nservo = 9\npower = "off"\n')
        self.assert_exact(["--scenario", scenario],
                          "lss-emu: error: %s: event 1 (line 1): field 'servo': no servo with ID 9 on bus 'bus0'"
                          % scenario)
        token = os.path.join(self.tmp.name, "token")
        open(token, "w").close()
        self.assert_exact(["--control", "127.0.0.1:0", "--control-token-file", token],
                          "lss-emu: error: --control-token-file = %s: the file is empty" % token)
        self.assert_exact(["--control", "127.0.0.1:0", "--control-token-file", missing],
                          "lss-emu: error: --control-token-file = %s: no such file" % missing)

    def test_version(self):
        status, out, err = run_cli("--version")
        self.assertEqual((status, err), (0, ""))
        cmake = open(os.path.join(os.path.dirname(__file__), "..", "..", "CMakeLists.txt")).read()
        import re
        version = re.search(r"project\(lss-emu VERSION (\S+)", cmake).group(1)
        self.assertEqual(out, "lss-emu %s\n" % version)

    def test_bad_config_files(self):
        self.assert_exit2(["--config", os.path.join(self.tmp.name, "missing.toml")], "missing.toml", "cannot read")
        self.assert_exit2(["--config", self.config("colour = 3\n")], "colour", "unknown key")
        self.assert_exit2(["--config", self.config("baud = 1000\n")], "baud = 1000", "unsupported baud")
        self.assert_exit2(["--config", self.config("servos = \"1,x\"\n")], "servos", "1,x")
        self.assert_exit2(["--config", self.config("[[bus]]\nwheels = 4\n")], "bus[0].wheels", "unknown key")
        self.assert_exit2(["--config", self.config("not toml at all\n")], "c.toml", "invalid TOML")
        self.assert_exit2(["--config", self.config("tcp = \"10.0.0.1:5\"\n")], "10.0.0.1:5", "--allow-remote")

    def test_pty_path_is_a_regular_file(self):
        path = os.path.join(self.tmp.name, "tty")
        with open(path, "w") as f:
            f.write("precious")
        self.assert_exit2([], path, "not a symlink")
        with open(path) as f:
            self.assertEqual(f.read(), "precious")

    def test_stale_link_replaced(self):
        path = os.path.join(self.tmp.name, "nested", "dir", "tty")
        os.makedirs(os.path.dirname(path))
        os.symlink("/dev/pts/does-not-exist", path)
        with Daemon(workdir=self.tmp.name) as d:
            pass
        with Daemon(pty_path=path, workdir=self.tmp.name) as d:
            self.assertEqual(d.ready["pty"], path)
            self.assertTrue(os.readlink(path).startswith("/dev/pts/"))

    def test_help_and_list_commands(self):
        status, out, err = run_cli("--help")
        self.assertEqual(status, 0)
        for opt in ["--config", "--pty", "--tcp", "--control", "--servos", "--model", "--baud", "--state-dir",
                    "--boot-delay", "--mjcf", "--timing", "--seed", "--scenario", "--allow-remote", "--log-level",
                    "--list-commands", "/tmp/ttyLSS0", "115200", "1.25"]:
            self.assertIn(opt, out)
        status, out, err = run_cli("--list-commands")
        self.assertEqual(status, 0, err)
        self.assertIn("|", out)
        self.assertIn("QD", out)
        # The README's command table is this output (scripts/update-readme-table.sh regenerates it).
        readme = open(os.path.join(os.path.dirname(__file__), "..", "..", "README.md")).read()
        begin, end = "<!-- commands:begin -->\n", "<!-- commands:end -->"
        self.assertIn(begin, readme)
        section = readme.split(begin, 1)[1].split(end, 1)[0]
        self.assertEqual(section, out, "README command table is stale: run scripts/update-readme-table.sh")
        # The README's options table is --list-options, made from the one table of options.
        status, out, err = run_cli("--list-options")
        self.assertEqual(status, 0, err)
        for opt in ["--sniff FILE", "--sniff-format", "--trace FILE", "--trace-rate", "--record FILE", "--version"]:
            self.assertIn("`" + opt, out)
        section = readme.split("<!-- options:begin -->\n", 1)[1].split("<!-- options:end -->", 1)[0]
        self.assertEqual(section, out, "README options table is stale: run scripts/update-readme-table.sh")

    def test_config_file_drives_the_bus(self):
        cfg = self.config('baud = 230400\ntiming = "fast"\n[[servo]]\nid = 7\nmodel = "LSS-HT1"\n'
                          'eeprom = { led = 4 }\n')
        from lss_harness import query, wait_answering
        with Daemon("--config", cfg, workdir=self.tmp.name) as d, d.open_pty(230400) as p:
            wait_answering(p, 7)
            self.assertEqual(query(p, "#7QMS"), "*7QMSLSS-HT1")
            self.assertEqual(query(p, "#7QLED"), "*7QLED4")
            self.assertIsNone(query(p, "#0QID", timeout=0.1))

    PAN_TILT = """<mujoco model="pan-tilt">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81"/>
  <default><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="pan_link" pos="0 0 0.1">
      <joint name="pan" type="hinge" axis="0 0 1"/>
      <geom type="cylinder" size="0.015 0.005" mass="0.02"/>
      <body name="tilt_link" pos="0 0 0.03">
        <joint name="tilt" type="hinge" axis="0 1 0"/>
        <geom type="box" size="0.03 0.005 0.005" pos="0.03 0 0" mass="0.03"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""

    def test_config_maps_servos_to_named_joints(self):
        mjcf = os.path.join(self.tmp.name, "pan_tilt.xml")
        with open(mjcf, "w") as f:
            f.write(self.PAN_TILT)
        cfg = self.config('servos = "1-2"\nmjcf = "%s"\n[[servo]]\nid = 1\njoint = "pan"\n'
                          '[[servo]]\nid = 2\njoint = "tilt"\n' % mjcf)
        from lss_harness import query, wait_answering
        with Daemon("--config", cfg, workdir=self.tmp.name) as d, d.open_pty() as p:
            wait_answering(p, 2)
            p.write(b"#1D300\r#2D-200\r")
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline:
                q1, q2 = int(query(p, "#1QD")[4:]), int(query(p, "#2QD")[4:])
                if abs(q1 - 300) <= 20 and abs(q2 + 200) <= 20:
                    break
                time.sleep(0.05)
            self.assertLessEqual(abs(q1 - 300), 20, "pan at %d" % q1)
            self.assertLessEqual(abs(q2 + 200), 20, "tilt at %d" % q2)
        # A joint the model does not have: exit 2, naming it.
        bad = self.config('servos = "1-2"\nmjcf = "%s"\n[[servo]]\nid = 1\njoint = "pan"\n'
                          '[[servo]]\nid = 2\njoint = "elbow"\n' % mjcf)
        self.assert_exit2(["--config", bad], "elbow")


if __name__ == "__main__":
    unittest.main()
