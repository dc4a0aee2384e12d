#!/usr/bin/python3
"""End to end: the dashboard's live stream GET /v1/events (Server-Sent Events)
and POST /v1/console on a real lss-emu: state, world and sniff events at the
rates asked, ids increasing; the console's line on the wire as the host's,
with its reply on the pty; bad queries refused before the stream starts; ten
streams at once; a reader that stops reading dropped with the daemon's memory
bounded and its replies on time; a token-protected daemon refusing the stream
without the token (the page itself needs none)."""
import json
import os
import socket
import tempfile
import time
import unittest
import urllib.request

from lss_harness import ControlDaemon, Daemon, wait_until

TOKEN = "t0k-events-0123456789abcdef"


def host_port(url):
    host, port = url[len("http://"):].rstrip("/").rsplit(":", 1)
    return host, int(port)


class Stream:
    """A raw GET /v1/events reader: parses the SSE events it receives."""

    def __init__(self, url, query, token=None, rcvbuf=None):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if rcvbuf:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        self.sock.connect(host_port(url))
        headers = "Authorization: Bearer %s\r\n" % token if token else ""
        path = "/v1/events" + ("?" + query if query else "")
        self.sock.sendall(("GET %s HTTP/1.1\r\nHost: x\r\n%s\r\n" % (path, headers)).encode())
        self.buf = b""
        self.status = None
        self.headers = ""
        self.events = []  # (id, event, data)
        self.closed = False

    def pump(self, seconds, until=None):
        """Reads for `seconds` (or until the server closes, or until `until(self)` holds)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end and not self.closed and not (until and until(self)):
            self.sock.settimeout(max(0.01, end - time.monotonic()))
            try:
                chunk = self.sock.recv(65536)
            except socket.timeout:
                break
            if not chunk:
                self.closed = True
                break
            self.buf += chunk
            self._parse()
        return self

    def _parse(self):
        if self.status is None:
            if b"\r\n\r\n" not in self.buf:
                return
            head, self.buf = self.buf.split(b"\r\n\r\n", 1)
            self.headers = head.decode()
            self.status = int(self.headers.split(" ")[1])
            if self.status != 200:
                return
        if self.status != 200:
            return
        while b"\n\n" in self.buf:
            block, self.buf = self.buf.split(b"\n\n", 1)
            fields = {}
            for line in block.decode().split("\n"):
                if line.startswith(":"):
                    continue
                k, _, v = line.partition(": ")
                fields[k] = v
            if "event" in fields:
                self.events.append((int(fields["id"]), fields["event"], json.loads(fields["data"])))

    def of(self, kind):
        return [d for _, e, d in self.events if e == kind]

    def close(self):
        self.sock.close()


def rss_kib(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


class Events(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = ControlDaemon(servos="1-2")

    @classmethod
    def tearDownClass(cls):
        cls.d.close()

    def test_state_world_and_sniff_at_the_rates_asked(self):
        s = Stream(self.d.url, "state_hz=20&world_hz=20&sniff=1")
        try:
            s.pump(0.5)
            self.assertEqual(s.status, 200, s.headers)
            self.assertIn("Content-Type: text/event-stream", s.headers)
            self.d.send("#1QD\r")
            s.pump(1.5)
            ids = [i for i, _, _ in s.events]
            self.assertEqual(ids, sorted(ids))
            self.assertEqual(len(set(ids)), len(ids))
            states, worlds = s.of("state"), s.of("world")
            # 2 s at 20 Hz: 40 each; generous on a loaded machine.
            self.assertGreaterEqual(len(states), 15)
            self.assertGreaterEqual(len(worlds), 15)
            st = states[-1]
            self.assertEqual([x["id"] for x in st["servos"]], [1, 2])
            for k in ("status", "position_ddeg", "winding_dc", "case_dc", "blink", "led", "current_ma"):
                self.assertIn(k, st["servos"][0])
            self.assertNotIn("session", st["servos"][0])
            self.assertIn("supply_mv", st["environment"])
            self.assertEqual(st["bus"]["name"], "bus0")
            self.assertIsInstance(st["faults"], list)
            self.assertGreater(len(worlds[-1]["poses"]), 2)
            self.assertEqual(len(worlds[-1]["poses"][0]), 7)
            records = [r for batch in s.of("sniff") for r in batch]
            self.assertTrue(any(r.get("dir") == "host" and "#1QD" in r.get("raw", "") for r in records), records[:5])
            self.assertTrue(any("*1QD" in r.get("raw", "") for r in records), records[:5])
        finally:
            s.close()

    def test_console_line_reaches_the_bus_as_the_hosts(self):
        s = Stream(self.d.url, "state_hz=0&sniff=1")
        try:
            s.pump(0.3)
            self.d.drain()
            status, j = self.d.http("POST", "/v1/console", {"line": "#2QD"})
            self.assertEqual(status, 200, j)
            self.assertEqual(j["bytes"], 5)  # "\r" added
            reply = self.d.read_for(0.5)
            self.assertIn(b"*2QD", reply)  # the host under test hears the reply too
            s.pump(0.5)
            records = [r for batch in s.of("sniff") for r in batch]
            self.assertTrue(any(r.get("dir") == "host" and "#2QD" in r.get("raw", "") for r in records), records)
        finally:
            s.close()
        for body, field in (({"line": "#1QD" * 65}, "line"), ({"line": "#1QD\u00e9"}, "line"),
                            ({"line": "#1\tQD"}, "line"), ({"lien": "#1QD"}, "lien"), ({}, "line")):
            status, j = self.d.http("POST", "/v1/console", body)
            self.assertEqual(status, 400, body)
            self.assertIn("'%s'" % field, j["error"])

    def test_bad_queries_are_refused_before_the_stream(self):
        for q in ("state_hz=51", "world_hz=-1", "state_hz=x", "sniff=2", "rate=3"):
            s = Stream(self.d.url, q).pump(2.0)
            self.assertEqual(s.status, 400, q)
            s.close()

    def test_ten_streams_at_once(self):
        streams = [Stream(self.d.url, "state_hz=10&world_hz=10") for _ in range(10)]
        try:
            end = time.monotonic() + 3.0
            while time.monotonic() < end:
                for s in streams:
                    s.pump(0.02)
            for s in streams:
                self.assertEqual(s.status, 200)
                self.assertGreaterEqual(len(s.of("state")), 10)
                self.assertGreaterEqual(len(s.of("world")), 10)
        finally:
            for s in streams:
                s.close()


class SlowReader(unittest.TestCase):
    def test_a_reader_that_stops_reading_is_dropped(self):
        # 100 servos at 50 Hz: ~2 MB/s of state, so a reader that never reads passes 1 MiB in seconds.
        d = ControlDaemon(servos="1-100", physics="kinematic")
        try:
            before = rss_kib(d.proc.pid)
            s = Stream(d.url, "state_hz=50&sniff=1", rcvbuf=4096)
            wait_until(lambda: "event stream closed: its backlog passed the limit" in d.stderr(), 30.0,
                       what="the slow reader dropped")
            grown = rss_kib(d.proc.pid) - before
            self.assertLess(grown, 32 * 1024, "the daemon grew by %d KiB" % grown)
            # The bus went on: a query is answered, and a new stream works.
            self.assertEqual(d.value(1, "QID"), 1)
            t = Stream(d.url, "state_hz=10").pump(5.0, until=lambda t: len(t.of("state")) >= 3)
            self.assertGreaterEqual(len(t.of("state")), 3)
            t.close()
            s.close()
        finally:
            d.close()


class Token(unittest.TestCase):
    def test_stream_needs_the_token_and_the_page_does_not(self):
        with tempfile.TemporaryDirectory(prefix="lss-events-") as tmp:
            token_file = os.path.join(tmp, "token")
            with open(token_file, "w") as f:
                f.write(TOKEN + "\n")
            with Daemon("--control", "127.0.0.1:0", "--control-token-file", token_file, "--physics", "kinematic",
                        boot_delay=0) as d:
                url = d.ready["control"]
                s = Stream(url, "state_hz=10").pump(5.0, until=lambda s: s.status is not None)
                self.assertEqual(s.status, 401)
                s.close()
                s = Stream(url, "state_hz=10", token=TOKEN).pump(5.0, until=lambda s: len(s.of("state")) >= 3)
                self.assertEqual(s.status, 200)
                self.assertGreaterEqual(len(s.of("state")), 3)
                s.close()
                with urllib.request.urlopen(d.ready["dashboard"], timeout=5) as r:
                    self.assertEqual(r.status, 200)
                d.stop()
                self.assertNotIn(TOKEN, d.log())


if __name__ == "__main__":
    unittest.main()
