#!/usr/bin/python3
"""End to end: a scenario file (--scenario) drives a timeline of faults and
environment changes in the running daemon, and invalid scenario files are
rejected at start with one line naming the entry and the field (exit 2)."""
import os
import shutil
import subprocess
import tempfile
import unittest

from lss_harness import ControlDaemon as Daemon, binary, wait_until

TIMELINE = """
# servo 1 drops its replies from 1.0 s to 3.0 s; servo 2 from 2.0 s until removed at 4.0 s;
# the supply sags to 9 V at 1.0 s. (Windows are wide: a loaded CI machine may run us late.)
[[event]]
at_s = 1.0
action = "fault"
kind = "drop_reply"
servo = 1
duration_ms = 2000

[[event]]
at_ms = 2000
action = "fault"
kind = "drop_reply"
servo = 2
name = "two"

[[event]]
at_s = 4.0
action = "remove_fault"
fault = "two"

[[event]]
at_s = 1.0
action = "environment"
supply_mv = 9000
"""
SILENCE_S = 0.3


def write(tmp, text):
    path = os.path.join(tmp, "scenario.toml")
    with open(path, "w") as f:
        f.write(text)
    return path


class ScenarioTimeline(unittest.TestCase):
    def test_timeline_drives_the_daemon(self):
        tmp = tempfile.mkdtemp(prefix="lss-e2e-scn-")
        try:
            d = Daemon(servos="1-2", boot_delay=0.2, physics="kinematic",
                       extra=["--scenario", write(tmp, TIMELINE)])
            try:
                def servos_with_faults():
                    return [f["servo"] for f in d.get("/v1/faults")[1]]
                if d.get("/v1/health")[1]["now_us"] < 800000:  # (else the machine was too slow to see t < 1 s)
                    self.assertEqual(servos_with_faults(), [])
                    self.assertNotEqual(d.get("/v1/environment")[1]["supply_mv"], 9000)
                # 1.0 s .. 3.0 s: servo 1 drops; from 2.0 s servo 2 too.
                wait_until(lambda: servos_with_faults() == [1], 3.0, interval_s=0.02, what="first scenario fault")
                self.assertIsNone(d.query("#1QID\r", SILENCE_S)[1])
                self.assertEqual(d.get("/v1/environment")[1]["supply_mv"], 9000)
                # 3.0 s .. 4.0 s: only servo 2's is left.
                wait_until(lambda: servos_with_faults() == [2], 4.0, interval_s=0.02, what="second fault only")
                self.assertIsNone(d.query("#2QID\r", SILENCE_S)[1])
                self.assertIsNotNone(d.query("#1QID\r")[1])
                # 4.0 s: removed by the timeline.
                wait_until(lambda: servos_with_faults() == [], 3.0, interval_s=0.02, what="all removed")
                self.assertIsNotNone(d.query("#2QID\r")[1])
                log = d.stderr()
                self.assertIn("by scenario event 1", log)
                self.assertRegex(log, r"fault f2 removed at \d+ us by scenario event 3")
            finally:
                d.close()
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


class ScenarioRejected(unittest.TestCase):
    CASES = [
        ("[[event]]\nat_s = 1\naction = \"fault\"\nkind = \"blok\"\nservo = 1\n", ["event 1", "'kind'", "blok"]),
        ("[[event]]\nat_s = 1\naction = \"fault\"\nkind = \"block\"\nservo = 9\n", ["event 1", "'servo'", "9"]),
        ("[[event]]\nat_s = 1\naction = \"fault\"\nkind = \"delay_reply\"\n", ["event 1", "'delay_ms'"]),
        ("[[event]]\naction = \"clear_faults\"\n", ["event 1", "'at_s'"]),
        ("[[event]]\nat_s = 1\naction = \"clear_faults\"\n[[event]]\nat_s = 2\naction = \"remove_fault\"\nfault = \"x\"\n",
         ["event 2", "'fault'"]),
        ("[[event]\n", ["invalid TOML"]),
    ]

    def test_invalid_files_exit_2_with_one_clear_line(self):
        tmp = tempfile.mkdtemp(prefix="lss-e2e-scn-")
        try:
            for text, needles in self.CASES:
                path = write(tmp, text)
                p = subprocess.run([binary(), "--pty", os.path.join(tmp, "tty"), "--servos", "1-2",
                                    "--physics", "kinematic", "--state-dir", tmp, "--scenario", path],
                                   capture_output=True, text=True, timeout=20)
                self.assertEqual(p.returncode, 2, text)
                self.assertNotIn("READY", p.stdout)
                errors = [l for l in p.stderr.splitlines() if "scenario.toml" in l]
                self.assertEqual(len(errors), 1, p.stderr)
                for n in needles:
                    self.assertIn(n, errors[0], text)
            p = subprocess.run([binary(), "--pty", os.path.join(tmp, "tty"), "--physics", "kinematic",
                                "--state-dir", tmp, "--scenario", os.path.join(tmp, "missing.toml")],
                               capture_output=True, text=True, timeout=20)
            self.assertEqual(p.returncode, 2)
            self.assertIn("missing.toml", p.stderr)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
