"""A move observed through repeated QD: the position goes from the start towards
the target monotonically and settles near it (MuJoCo physics)."""

import time
import unittest

from lss_harness import Daemon, query, wait_answering


class Move(unittest.TestCase):
    def test_move_seen_through_qd(self):
        with Daemon() as d, d.open_pty() as p:
            wait_answering(p, 1)
            start = int(query(p, "#1QD")[4:])
            target = 900 if start < 450 else 0
            p.write(b"#1D%d\r" % target)
            seen = []
            t0 = time.monotonic()
            while time.monotonic() - t0 < 4.0:
                r = query(p, "#1QD")
                self.assertIsNotNone(r)
                seen.append(int(r[4:]))
                if abs(seen[-1] - target) <= 20 and len(seen) > 3:
                    break
                time.sleep(0.02)
            self.assertLessEqual(abs(seen[-1] - target), 20, "did not reach %d: %s" % (target, seen[-10:]))
            mid = [v for v in seen if min(start, target) + 50 < v < max(start, target) - 50]
            self.assertTrue(mid, "no intermediate position seen: %s" % seen)
            sign = 1 if target > start else -1
            for a, b in zip(seen, seen[1:]):
                self.assertGreaterEqual(sign * (b - a), -15, "moved backwards: %s" % seen)
            self.assertEqual(query(p, "#1QDT"), "*1QDT%d" % target)


if __name__ == "__main__":
    unittest.main()
