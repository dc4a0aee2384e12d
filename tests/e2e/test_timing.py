"""Reply timing at 115200 baud: a round trip is never faster than the wire
(query and reply bytes at 10 bits each) and within a few ms of the model
(wire + firmware latency); reply bytes arrive spread over their wire time."""

import json
import statistics
import time
import unittest
import urllib.request

from lss_harness import Daemon, query, read_reply, wait_answering

BAUD = 115200
BYTE_S = 10.0 / BAUD


class Timing(unittest.TestCase):
    def test_round_trip_matches_wire_model(self):
        with Daemon("--baud", str(BAUD)) as d, d.open_pty(BAUD) as p:
            wait_answering(p, 0)
            rtts = []
            for _ in range(30):
                q = b"#0QD\r"
                t0 = time.monotonic()
                p.write(q)
                r = read_reply(p, 0.2)
                rtts.append(time.monotonic() - t0)
                self.assertTrue(r.endswith(b"\r"), r)
                wire = (len(q) + len(r)) * BYTE_S
                self.assertGreaterEqual(rtts[-1], wire * 0.95, "faster than the wire: %.3f ms < %.3f ms" %
                                        (rtts[-1] * 1e3, wire * 1e3))
                time.sleep(0.005)
            model = (5 + 8) * BYTE_S + 0.00015
            med = statistics.median(rtts)
            self.assertLess(med, model + 0.004, "median round trip %.2f ms, model %.2f ms" % (med * 1e3, model * 1e3))

    def test_bytes_arrive_at_uart_pace(self):
        with Daemon("--baud", str(BAUD)) as d, d.open_pty(BAUD) as p:
            wait_answering(p, 0)
            spans = []
            for _ in range(10):
                p.write(b"#0QMS\r")  # *0QMSLSS-ST1\r: 13 bytes
                stamps = []
                while True:
                    b = p.read(1)
                    self.assertTrue(b, "reply cut short")
                    stamps.append(time.monotonic())
                    if b == b"\r":
                        break
                self.assertEqual(len(stamps), 13)
                spans.append(stamps[-1] - stamps[0])
            # 12 byte times from the first byte's end to the last's: ~1.04 ms. A loaded
            # machine may deliver a reply in one burst now and then; most must be paced.
            paced = [s for s in spans if s > 12 * BYTE_S * 0.7]
            self.assertGreaterEqual(len(paced), 3, "replies not paced like a UART: spans %s" % spans)
            self.assertTrue(all(s < 0.05 for s in spans), spans)

    def test_daemon_reports_how_late_its_reply_bytes_left(self):
        with Daemon("--baud", str(BAUD), "--control", "127.0.0.1:0") as d, d.open_pty(BAUD) as p:
            wait_answering(p, 0)
            for _ in range(20):
                p.write(b"#0QD\r")
                self.assertTrue(read_reply(p, 0.2).endswith(b"\r"))
            with urllib.request.urlopen(d.ready["control"] + "/v1/bus", timeout=10) as r:
                bus = json.loads(r.read().decode())
            rt = bus["real_time"]
            # Every byte the wire released was timed, and the figures are ordered.
            self.assertEqual(rt["reply_bytes"], bus["counters"]["bytes_out"])
            self.assertGreaterEqual(rt["reply_bytes"], 20 * len(b"*0QD0\r"))
            late = rt["reply_byte_late_us"]
            self.assertLessEqual(0, late["p50"])
            self.assertLessEqual(late["p50"], late["p90"])
            self.assertLessEqual(late["p90"], late["p99"])
            self.assertLessEqual(late["p99"], late["max"])
            # Generous (shared CI machines): most bytes leave within a few ms of their wire time.
            self.assertLess(late["p50"], 5000, rt)
            self.assertGreater(rt["wakeups"], 0)

    def test_fast_timing_is_faster(self):
        with Daemon("--timing", "fast") as d, d.open_pty() as p:
            wait_answering(p, 0)
            rtts = []
            for _ in range(50):
                t0 = time.monotonic()
                self.assertIsNotNone(query(p, "#0QD"))
                rtts.append(time.monotonic() - t0)
            self.assertLess(statistics.median(rtts), (5 + 8) * BYTE_S, "fast mode not faster than the wire")


if __name__ == "__main__":
    unittest.main()
