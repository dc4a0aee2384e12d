"""Boot silence: the servos ignore the bus for the boot delay (1.25 s by default)
after power-on, then answer queries with the exact reply format."""

import re
import time
import unittest

from lss_harness import Daemon, query


class BootSilence(unittest.TestCase):
    def test_silent_then_answers(self):
        with Daemon(boot_delay=None) as d:  # the default 1.25 s
            with d.open_pty() as p:
                # Virtual time 0 is just before READY: well inside the silence.
                while time.monotonic() - d.ready_at < 1.0:
                    self.assertIsNone(query(p, "#0QD", timeout=0.05), "answered during boot silence")
                t = None
                while time.monotonic() - d.ready_at < 4.0:
                    r = query(p, "#0QD", timeout=0.05)
                    if r is not None:
                        t = time.monotonic() - d.ready_at
                        break
                self.assertIsNotNone(t, "never answered after boot")
                self.assertGreater(t, 1.15)
                self.assertLess(t, 2.0)
                self.assertRegex(r, r"^\*0QD-?\d+$")
                self.assertEqual(query(p, "#5QID"), "*5QID5")
                self.assertIsNone(query(p, "#9QD", timeout=0.1), "an absent ID answered")
                self.assertIn("booted", d.log())


if __name__ == "__main__":
    unittest.main()
