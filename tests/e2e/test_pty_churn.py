"""Hosts that open the pty, write a query and close it at once, again and
again, with the TCP endpoint listening too (issue 14): a host that then opens
it and queries is answered every time, under both timings, and does not read
the replies meant for the hosts that left (a closed serial port loses them).
A pytest suite that opens the port per test does exactly this."""

import os
import select
import time
import unittest

import serial

from lss_harness import Daemon, wait_answering

CYCLES = 500
PROBE_EVERY = 10
GAP_S = 0.003  # after each close: the reply is due while nobody has the pty open


def probe(path, timeout=0.5):
    """Opens the pty raw (no flush, unlike pyserial), asks servo 0 for its LED
    colour; returns (answered, stale replies to the churn's queries read first)."""
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        os.write(fd, b"#0QLED\r")
        got = b""
        deadline = time.monotonic() + timeout
        while b"*0QLED0\r" not in got and time.monotonic() < deadline:
            if select.select([fd], [], [], max(0.0, deadline - time.monotonic()))[0]:
                got += os.read(fd, 4096)
        return b"*0QLED0\r" in got, got.count(b"*0QID0\r")
    finally:
        os.close(fd)


def pyserial_write_close(path):
    s = serial.Serial(path, 115200, timeout=0.1)
    s.write(b"#0QID\r")
    s.close()


def raw_write_close(path):
    """Writes a query and closes without reading, sometimes before its reply is
    due, sometimes after (then the reply waits unread in the tty)."""
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
    os.write(fd, b"#0QID\r")
    raw_write_close.n += 1
    time.sleep(0.001 * (raw_write_close.n % 3))
    os.close(fd)


raw_write_close.n = 0


class PtyChurn(unittest.TestCase):
    def churn(self, timing, write_close, gap_s):
        with Daemon("--timing", timing) as d:  # the harness listens on TCP too
            self.assertIn("tcp", d.ready)
            with d.open_pty() as p:
                wait_answering(p, 0)
            lost, stale = [], 0
            for i in range(CYCLES):
                write_close(d.pty_path)
                if gap_s:
                    time.sleep(gap_s)
                if i % PROBE_EVERY == PROBE_EVERY - 1:
                    answered, n = probe(d.pty_path)
                    stale += n
                    if not answered:
                        lost.append(i)
            what = "%s timing, %s" % (timing, write_close.__name__)
            self.assertEqual(lost, [], "%s: %d of %d probes got no reply" % (what, len(lost), CYCLES // PROBE_EVERY))
            if gap_s:
                # Each host left before reading its reply; a loaded machine may run
                # the daemon late now and then. Before the fix: 20-90 %.
                self.assertLess(stale, CYCLES // 5, "%s: %d stale replies reached a later host" % (what, stale))
            self.assertTrue(d.alive())

    def test_back_to_back_real_timing(self):
        self.churn("real", pyserial_write_close, 0)

    def test_back_to_back_fast_timing(self):
        self.churn("fast", pyserial_write_close, 0)

    def test_replies_to_hosts_gone_are_not_read_later_real_timing(self):
        self.churn("real", raw_write_close, GAP_S)

    def test_replies_to_hosts_gone_are_not_read_later_fast_timing(self):
        self.churn("fast", raw_write_close, GAP_S)


if __name__ == "__main__":
    unittest.main()
