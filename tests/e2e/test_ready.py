"""READY line: printed once every endpoint listens, JSON with the pty and tcp
fields; the pty link points at a pty; the TCP port is real; exec→READY fast."""

import os
import stat
import unittest

from lss_harness import Daemon


class ReadyLine(unittest.TestCase):
    def test_ready_fields_and_endpoints(self):
        with Daemon() as d:
            self.assertTrue(d.ready_line.startswith('READY {"pty": "'), d.ready_line)
            self.assertEqual(set(d.ready), {"pty", "tcp"})
            self.assertEqual(d.ready["pty"], d.pty_path)
            self.assertTrue(os.path.islink(d.pty_path))
            self.assertTrue(os.readlink(d.pty_path).startswith("/dev/pts/"))
            self.assertTrue(stat.S_ISCHR(os.stat(d.pty_path).st_mode))
            host, port = d.tcp_address()
            self.assertEqual(host, "127.0.0.1")
            self.assertGreater(port, 0)
            d.connect_tcp().close()
            self.assertLess(d.ready_at - d.exec_at, 3.0, "exec to READY took too long")
        self.assertFalse(os.path.lexists(d.pty_path), "pty link left behind")

    def test_tcp_only(self):
        with Daemon(pty=False) as d:
            self.assertEqual(set(d.ready), {"tcp"})


if __name__ == "__main__":
    unittest.main()
