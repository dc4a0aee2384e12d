"""A whole robot's state in one line, as Lynxmotion's C++ bus library (behind its
ros2_control plugin) reads it: QD, QC and QS of six servos chained in one
firmware-370 group line, answered completely and in line order, many times in a
row: 1000 times at 921600 with --timing fast, 500 times at 115200 with
--timing real (about 15 ms a line: 8 s, kept short for CI)."""

import re
import time
import unittest

from lss_harness import Daemon, wait_answering

IDS = range(6)
LINE = b"".join(b"#%dQD0QC0QS0" % i for i in IDS) + b"\r"
EXPECTED = [(i, q) for i in IDS for q in ("QD", "QC", "QS")]
REPLY = re.compile(rb"\*(\d+)(QD|QC|QS)(-?\d+)\r")
# Per line, generous for a loaded machine: the real-timing answer takes about 15 ms.
TIMEOUT_S = 10.0


def read_replies(port, count, timeout):
    """Bytes up to the count-th b'\\r', or what arrived by the timeout."""
    deadline = time.monotonic() + timeout
    out = b""
    while out.count(b"\r") < count:
        left = deadline - time.monotonic()
        if left <= 0:
            break
        port.timeout = left
        out += port.read(max(1, port.in_waiting))
    return out


class ChainedRead(unittest.TestCase):
    def check_in_a_row(self, port, times):
        for n in range(times):
            port.write(LINE)
            got = read_replies(port, len(EXPECTED), TIMEOUT_S)
            replies = [(int(m.group(1)), m.group(2).decode()) for m in REPLY.finditer(got)]
            self.assertEqual(b"".join(m.group(0) for m in REPLY.finditer(got)), got,
                             "line %d: not only well-formed replies: %r" % (n, got))
            self.assertEqual(replies, EXPECTED, "line %d of %d: %r" % (n, times, got))

    def test_fast_timing_at_921600_1000_times(self):
        with Daemon("--timing", "fast", "--baud", "921600", "--servos", "0-5") as d, d.open_pty(921600) as p:
            wait_answering(p, 5, timeout=30.0)
            self.check_in_a_row(p, 1000)

    def test_real_timing_at_115200_500_times(self):
        with Daemon("--timing", "real", "--baud", "115200", "--servos", "0-5") as d, d.open_pty(115200) as p:
            wait_answering(p, 5, timeout=30.0)
            self.check_in_a_row(p, 500)


if __name__ == "__main__":
    unittest.main()
