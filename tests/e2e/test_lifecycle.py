"""SIGTERM/SIGINT exit 0, remove the pty link, and EEPROM values survive a
restart; garbage on the bus never kills the daemon; a host at another baud
than the servos hears nothing and the log says both rates."""

import os
import random
import signal
import tempfile
import time
import unittest

from lss_harness import Daemon, query, read_reply, wait_answering


class Lifecycle(unittest.TestCase):
    def test_eeprom_survives_restart(self):
        with tempfile.TemporaryDirectory(prefix="lss-e2e-state-") as state:
            with Daemon(state_dir=state) as d, d.open_pty() as p:
                wait_answering(p, 2)
                p.write(b"#2CLED5\r")
                p.write(b"#2CO-120\r")
                self.assertEqual(query(p, "#2QLED"), "*2QLED5")
                time.sleep(0.05)
                status = d.stop()
                self.assertEqual(status, 0, d.log())
                self.assertFalse(os.path.lexists(d.pty_path))
            with Daemon(state_dir=state) as d, d.open_pty() as p:
                wait_answering(p, 2)
                self.assertEqual(query(p, "#2QLED"), "*2QLED5")
                self.assertEqual(query(p, "#2QO"), "*2QO-120")
                self.assertEqual(query(p, "#1QLED"), "*1QLED0")  # the others untouched
                self.assertEqual(d.stop(signal.SIGINT), 0)

    def test_garbage_does_not_kill_it(self):
        rng = random.Random(5)
        with Daemon() as d, d.open_pty() as p:
            wait_answering(p, 0)
            # Host bytes move at the wire's pace too (115200: ~11.5 bytes/ms), so keep it to ~0.4 s of line.
            p.write(bytes(rng.randrange(256) for _ in range(3000)))
            p.write(b"#" * 1000 + b"\r")
            p.write(b"#0" + b"9" * 300 + b"\r")
            p.write(b"\x00\xff\r\n\n#\r#-1QD\r#99999QD\r#0QD-\r#0D\r")
            time.sleep(0.8)
            p.reset_input_buffer()
            s = d.connect_tcp()
            s.sendall(bytes(rng.randrange(256) for _ in range(3000)))
            time.sleep(0.6)
            p.reset_input_buffer()
            self.assertEqual(query(p, "#0QID", timeout=0.5), "*0QID0")
            self.assertEqual(read_reply(s, 0.5), b"*0QID0\r")  # every endpoint sees every reply
            self.assertEqual(query(s, "#1 q i d", timeout=0.5), "*1QID1")
            s.close()
            self.assertTrue(d.alive())
            self.assertEqual(d.stop(), 0)

    def test_baud_mismatch_is_silent_and_logged(self):
        with Daemon("--baud", "115200") as d:
            with d.open_pty(115200) as p:
                wait_answering(p, 0)
            with d.open_pty(9600) as p:
                for _ in range(3):
                    self.assertIsNone(query(p, "#0QID", timeout=0.2))
            self.assertIn("9600", d.log())
            self.assertIn("listens at 115200", d.log())
            with d.open_pty(115200) as p:
                self.assertEqual(query(p, "#0QID", timeout=0.3), "*0QID0")


if __name__ == "__main__":
    unittest.main()
