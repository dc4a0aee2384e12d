#!/usr/bin/python3
"""End to end: record a session through the pty and the control API (moves,
queries, a broadcast both servos answer at once, random corrupt_reply faults,
a power cycle, a supply change) with --record, then `lss-emu replay` it twice
as fast as possible and once at another speed: the bytes the host read from
the pty, the record's own digest and every replay's output agree byte for
byte, and their sniffer lines and traces agree with each other. A truncated
or damaged record is refused with the byte offset (exit 2)."""
import json
import os
import subprocess
import time
import unittest
import urllib.request
import zlib

from lss_harness import Daemon, binary


def http(base, method, path, body=None):
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(base + path, data=data, method=method, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=5) as r:
        return json.loads(r.read() or b"null")


def replay(record, *args):
    return subprocess.run([binary(), "replay", record, *args], capture_output=True, timeout=60)


class RecordAndReplay(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = Daemon("--servos", "1-2", "--seed", "5", "--control", "127.0.0.1:0", "--record", "session.rec",
                       boot_delay=0.2, tcp=False)
        cls.record = os.path.join(cls.d.workdir, "session.rec")
        cls.d.cmd[cls.d.cmd.index("session.rec")] = cls.record
        cls.d.start()
        cls.live = cls.run_session()
        assert cls.d.stop() == 0, cls.d.log()
        with open(cls.record, "rb") as f:
            cls.text = f.read()

    @classmethod
    def tearDownClass(cls):
        cls.d.__exit__(None, None, None)

    @classmethod
    def run_session(cls):
        ctl = cls.d.ready["control"]
        port = cls.d.open_pty(timeout=0.05)
        got = bytearray()

        def send(text, wait_s=0.05):
            port.write(text)
            end = time.monotonic() + wait_s
            while time.monotonic() < end:
                got.extend(port.read(4096))

        deadline = time.monotonic() + 5
        while b"*1QD" not in got and time.monotonic() < deadline:
            send(b"#1QD\r", 0.1)
        send(b"#1D900\r#2D-450\r#1QD\r")
        send(b"#254QD\r")  # both answer at once: a collision
        fault = http(ctl, "POST", "/v1/faults", {"kind": "corrupt_reply", "servo": 2, "probability": 0.5, "bit_flips": 2})
        for _ in range(8):
            send(b"#2QD\r", 0.02)
        http(ctl, "DELETE", "/v1/faults/" + fault["id"])
        http(ctl, "POST", "/v1/servos/1/power", {"action": "cycle"})
        http(ctl, "PUT", "/v1/environment", {"supply_mv": 7000})
        send(b"#2QV\r#1QD\r#2QD\r", 0.4)  # servo 1 is booting: only servo 2 answers
        send(b"#1QD\r#2Q\r", 0.2)
        port.close()
        return bytes(got)

    def end_line(self):
        return json.loads(self.text.rstrip(b"\n").rsplit(b"\n", 1)[1])["end"]["buses"][0]

    def test_the_record_digest_is_what_the_host_read(self):
        self.assertGreater(len(self.live), 60)
        self.assertIn(b"*1QD", self.live)
        end = self.end_line()
        self.assertEqual(end["out_bytes"], len(self.live))
        self.assertEqual(end["out_crc32"], "%08x" % zlib.crc32(self.live))

    def test_replays_reproduce_the_live_bytes_sniff_and_trace(self):
        outputs, sniffs, traces = [], [], []
        for args in (["--as-fast-as-possible"], ["--as-fast-as-possible"], ["--speed", "8"]):
            n = len(outputs)
            out, sniff, trace = (os.path.join(self.d.workdir, "%s%d" % (k, n)) for k in ("out", "sniff", "trace"))
            r = replay(self.record, *args, "--output", out, "--sniff", sniff, "--trace", trace)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn(b"replay: output identical (%d bytes, crc32 %08x)" % (len(self.live), zlib.crc32(self.live)),
                          r.stdout)
            for path, acc in ((out, outputs), (sniff, sniffs), (trace, traces)):
                with open(path, "rb") as f:
                    acc.append(f.read())
        for o in outputs:
            self.assertEqual(o, self.live)
        self.assertIn(b'"dir":"host"', sniffs[0].replace(b" ", b""))
        self.assertGreater(traces[0].count(b"\n"), 100)
        self.assertEqual(sniffs[1], sniffs[0])
        self.assertEqual(sniffs[2], sniffs[0])
        self.assertEqual(traces[1], traces[0])
        self.assertEqual(traces[2], traces[0])

    def refused(self, text):
        path = os.path.join(self.d.workdir, "bad.rec")
        with open(path, "wb") as f:
            f.write(text)
        r = replay(path, "--as-fast-as-possible")
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        lines = r.stderr.decode().strip().splitlines()
        self.assertEqual(len(lines), 1, r.stderr)
        return lines[0]

    def test_a_truncated_record_is_refused_with_the_offset(self):
        cut = len(self.text) // 2
        line_start = self.text.rindex(b"\n", 0, cut) + 1
        self.assertIn("byte %d: truncated" % line_start, self.refused(self.text[:cut]))

    def test_a_damaged_record_is_refused_with_the_offset(self):
        starts = [0] + [i + 1 for i, c in enumerate(self.text[:-1]) if c == 0x0A]
        bad = bytearray(self.text)
        bad[starts[5] + 6] ^= 0x01
        self.assertIn("byte %d: line 6: crc mismatch" % starts[5], self.refused(bytes(bad)))


if __name__ == "__main__":
    unittest.main()
