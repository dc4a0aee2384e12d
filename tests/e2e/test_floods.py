"""Floods and storms (issues 14, 24): random bytes by the megabyte over the pty and
TCP, then a query answered at once with bounded RSS growth; a host writing
faster than the wire is held back, never loses a byte (HostLine: 1 MiB at
921600 under real timing over the pty, TCP and RFC 2217, its write taking what
the wire takes and a query right after it answered right after it, the control
API and other clients served meanwhile; 10 MiB under fast timing); a garbage flood
under real timing answered once its wire time has passed; pty reopen and TCP
connect/close storms (some reset, some mid-reply) with the fd count back to
where it started; the control port under half-open (slowloris) connections
still serving, and oversized or garbage requests refused with 413/431/400."""

import http.client
import json
import os
import random
import socket
import struct
import threading
import time
import unittest
import urllib.request

import serial

from lss_harness import Daemon, query, read_reply, wait_answering

FAST = ("--timing", "fast", "--physics", "kinematic")


def rss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def fd_count(pid):
    return len(os.listdir("/proc/%d/fd" % pid))


def settle_fds(pid, want, timeout=5.0):
    """The daemon's fd count once it has closed what the storm left (bounded wait)."""
    deadline = time.monotonic() + timeout
    n = fd_count(pid)
    while n > want and time.monotonic() < deadline:
        time.sleep(0.05)
        n = fd_count(pid)
    return n


def drain(sock, quiet_s=0.2):
    sock.settimeout(quiet_s)
    try:
        while sock.recv(65536):
            pass
    except socket.timeout:
        pass


def best_latency_ms(port, text, expect, tries=5):
    """Best of a few query round trips (a loaded machine adds its own delays)."""
    best = None
    for _ in range(tries):
        t0 = time.monotonic()
        got = query(port, text, timeout=1.0)
        dt = (time.monotonic() - t0) * 1000
        if got == expect:
            best = dt if best is None else min(best, dt)
    return best


class Floods(unittest.TestCase):
    def test_random_megabytes_then_a_prompt_answer(self):
        rng = random.Random(1)
        with Daemon(*FAST, boot_delay=0) as d, d.open_pty(timeout=1.0) as p:
            wait_answering(p, 0)
            rss0 = rss_kb(d.proc.pid)
            chunk = bytes(rng.randrange(256) for _ in range(65536))
            for _ in range(160):  # 10 MiB over the pty
                p.write(chunk)
                p.reset_input_buffer()
            s = d.connect_tcp(timeout=2.0)
            for _ in range(64):  # 4 MiB over TCP
                s.sendall(chunk)
            p.write(b"\r")
            s.sendall(b"\r")
            time.sleep(0.3)
            drain(s)
            p.reset_input_buffer()
            best = best_latency_ms(p, "#0QID", "*0QID0")
            self.assertIsNotNone(best, "no answer after the flood")
            self.assertLess(best, 10.0, "best of 5 round trips %.1f ms" % best)
            growth = rss_kb(d.proc.pid) - rss0
            print("flood: best round trip %.2f ms, RSS growth %d KiB" % (best, growth))
            self.assertLess(growth, 16 * 1024, "RSS grew %d KiB during 14 MiB of garbage" % growth)
            self.assertTrue(d.alive())
            s.close()

    def test_garbage_under_real_timing_answered_after_its_wire_time(self):
        rng = random.Random(2)
        with Daemon("--physics", "kinematic", boot_delay=0) as d, d.open_pty(timeout=1.0) as p:
            wait_answering(p, 0)
            garbage = bytes(rng.randrange(256) for _ in range(5760))  # 0.5 s of line at 115200
            wire_s = len(garbage) * 10 / 115200
            t0 = time.monotonic()
            p.write(garbage + b"\r#0QID\r")
            deadline = t0 + wire_s + 3.0
            got = b""
            while b"*0QID0\r" not in got and time.monotonic() < deadline:
                got += p.read(64)
            took = time.monotonic() - t0
            print("garbage flood: wire time %.3f s, answered after %.3f s" % (wire_s, took))
            self.assertIn(b"*0QID0\r", got, "no answer within 3 s after the wire time")
            self.assertGreater(took, wire_s * 0.9, "answered before the garbage could have crossed the wire")

    def test_reopen_and_reconnect_storms_leave_no_fd_behind(self):
        rng = random.Random(3)
        with Daemon(*FAST, boot_delay=0) as d:
            with d.open_pty() as p:
                wait_answering(p, 0)
            pid = d.proc.pid
            s = d.connect_tcp()
            self.assertEqual(query(s, "#0QID"), "*0QID0")
            s.close()
            before = settle_fds(pid, 0, 0.2)
            for i in range(500):
                fd = os.open(d.pty_path, os.O_RDWR | os.O_NOCTTY)
                if i % 3 == 0:
                    os.write(fd, b"#0QID\r")
                os.close(fd)
            host, port = d.tcp_address()
            for i in range(1000):
                c = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                c.connect((host, port))
                if i % 4 == 0:
                    c.sendall(b"#0QID\r#1QID\r#2QID\r")  # closed mid-reply
                if i % 2 == 0:  # reset instead of FIN
                    c.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
                c.close()
            after = settle_fds(pid, before)
            print("storms: fds before %d, after %d" % (before, after))
            self.assertEqual(after, before, "fds before the storms %d, after %d" % (before, after))
            with d.open_pty() as p:
                self.assertEqual(query(p, "#0QID"), "*0QID0")


FLOOD = 1 << 20
BAUD = 921600


def wait_reply(port, want, timeout):
    """Reads replies until `want` (bytes) comes; returns the seconds it took or None."""
    t0 = time.monotonic()
    got = b""
    while time.monotonic() - t0 < timeout:
        r = read_reply(port, timeout=timeout - (time.monotonic() - t0))
        if not r:
            break
        got += r
        if want in got:
            return time.monotonic() - t0
    return None


def get_json(d, path):
    with urllib.request.urlopen(d.ready["control"] + path, timeout=5) as r:
        return json.loads(r.read())


class HostLine(unittest.TestCase):
    """shared/DESIGN.md "The host line": the host's write() blocks as on a UART."""

    def flood(self, open_port, write, extra=()):
        with Daemon("--baud", str(BAUD), "--physics", "kinematic", "--control", "127.0.0.1:0", *extra,
                    boot_delay=0) as d:
            port = open_port(d)
            self.assertEqual(query(port, "#0QID", timeout=1.0), "*0QID0")
            base = get_json(d, "/v1/bus")["counters"]["bytes_in"]
            flood = (b"xyz \r\n0123456789ABCDEF" * (FLOOD // 22 + 1))[:FLOOD]  # no '#': no frame
            wire_s = (FLOOD + 6) * 10 / BAUD
            times = {}
            if isinstance(port, socket.socket):
                port.settimeout(wire_s + 5)

            def host():
                t0 = time.monotonic()
                write(port, flood)
                times["written"] = time.monotonic() - t0
                write(port, b"#0QID\r")
                left = wait_reply(port, b"*0QID0\r", wire_s + 5)
                times["answered"] = None if left is None else time.monotonic() - t0

            th = threading.Thread(target=host)
            th.start()
            # Meanwhile the control API answers at once, and another client's query
            # takes its turn on the line: answered long before the flood has left.
            time.sleep(1.0)
            other = d.connect_tcp(timeout=wire_s + 5)
            t_other = time.monotonic()
            other.sendall(b"#1QID\r")
            other_s = wait_reply(other, b"*1QID1\r", wire_s + 5)
            slowest = 0.0
            while th.is_alive():
                t = time.monotonic()
                self.assertEqual(get_json(d, "/v1/health")["status"], "ok")
                slowest = max(slowest, time.monotonic() - t)
                th.join(0.2)
            other.close()
            counters = get_json(d, "/v1/bus")["counters"]
            print("%s: 1 MiB at %d: wire %.2f s, write() took %.2f s, query answered after %s s; another "
                  "client answered after %s s; control API slowest %.0f ms" % (
                      self.id().rsplit(".", 1)[1], BAUD, wire_s, times["written"], times["answered"],
                      other_s and round(other_s, 3), slowest * 1000))
            self.assertIsNotNone(times["answered"], "the query after the flood was never answered")
            self.assertNotIn("host_bytes_overflowed", counters)
            self.assertEqual(counters["bytes_in"] - base, FLOOD + 6 + 6, "host bytes lost")
            self.assertGreater(times["written"], wire_s * 0.9, "the write did not wait for the wire")
            self.assertLess(times["written"], wire_s * 1.1)
            self.assertGreater(times["answered"], wire_s * 0.98)
            self.assertLess(times["answered"], wire_s * 1.1, "the query waited beyond the flood's wire time")
            self.assertLess(slowest, 1.0, "the control API stalled behind a held-back host")
            self.assertIsNotNone(other_s, "another client's query was never answered")
            self.assertLess(other_s, 2.0, "another client waited for the whole flood")
            self.assertTrue(d.alive())

    def test_pty_flood_takes_its_wire_time_and_loses_nothing(self):
        def open_pty(d):
            return serial.Serial(d.pty_path, BAUD, timeout=1.0)
        self.flood(open_pty, lambda p, b: p.write(b))

    def test_tcp_flood_takes_its_wire_time_and_loses_nothing(self):
        def open_tcp(d):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 16384)  # a small send buffer, as an adapter's FIFO
            s.connect(d.tcp_address())
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            return s
        self.flood(open_tcp, lambda s, b: s.sendall(b))

    def test_rfc2217_flood_takes_its_wire_time_and_loses_nothing(self):
        def open_rfc(d):
            p = serial.serial_for_url(d.ready["rfc2217"], baudrate=BAUD, timeout=1.0)
            p._socket.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 16384)  # as the TCP host's
            p._socket.settimeout(60)  # pyserial's 5 s: its write() blocks for the whole flood, as on a UART
            return p
        self.flood(open_rfc, lambda p, b: p.write(b), extra=("--rfc2217", "127.0.0.1:0"))

    def test_ten_mebibytes_under_fast_timing_then_the_query_answered(self):
        # At 57600 the fast wire takes 5.8 MB/s: a host writing through a pty outruns it.
        with Daemon(*FAST, "--baud", "57600", boot_delay=0) as d, d.open_pty(57600, timeout=1.0) as p:
            wait_answering(p, 0)
            rss0 = rss_kb(d.proc.pid)
            chunk = (b"xyz \r\n0123456789" * 4096)[:65536]  # no '#': no frame
            wire_s = (160 * len(chunk) + 6) * 10 / 57600 / 1000
            t0 = time.monotonic()
            for _ in range(160):  # 10 MiB
                p.write(chunk)
            p.write(b"#0QID\r")
            reply = read_reply(p, timeout=10.0)
            took = time.monotonic() - t0
            growth = rss_kb(d.proc.pid) - rss0
            print("10 MiB under fast timing at 57600: wire %.2f s, answered after %.2f s, RSS growth %d KiB" % (
                wire_s, took, growth))
            self.assertEqual(reply, b"*0QID0\r", "the query after 10 MiB was lost")
            self.assertGreater(took, wire_s * 0.95)
            self.assertLess(growth, 16 * 1024)
            self.assertTrue(d.alive())

class ControlPort(unittest.TestCase):
    def request(self, d, method, path, body=None, headers=None, timeout=5.0):
        host, port = d.ready["control"][len("http://"):].rsplit(":", 1)
        c = http.client.HTTPConnection(host, int(port), timeout=timeout)
        c.request(method, path, body=body, headers=headers or {})
        r = c.getresponse()
        r.read()
        c.close()
        return r.status

    def raw(self, d, data):
        host, port = d.ready["control"][len("http://"):].rsplit(":", 1)
        s = socket.create_connection((host, int(port)), timeout=5.0)
        s.sendall(data)
        out = b""
        try:
            while True:
                b = s.recv(4096)
                if not b:
                    break
                out += b
        except (socket.timeout, ConnectionResetError):
            pass
        s.close()
        return out

    def test_slowloris_and_bad_requests(self):
        with Daemon("--control", "127.0.0.1:0", *FAST, boot_delay=0) as d:
            host, port = d.ready["control"][len("http://"):].rsplit(":", 1)
            slow = []
            for _ in range(40):  # half-open: a request line and never the end of the headers
                c = socket.create_connection((host, int(port)), timeout=5.0)
                c.sendall(b"GET /v1/health HTTP/1.1\r\nHost: x\r\nX-Slow: ")
                slow.append(c)
            t0 = time.monotonic()
            self.assertEqual(self.request(d, "GET", "/v1/health"), 200)
            took = time.monotonic() - t0
            print("slowloris: a request beside 40 half-open connections took %.1f ms" % (took * 1000))
            self.assertLess(took, 1.0, "a normal request took %.2f s beside 40 half-open connections" % took)
            # Announced 1 MiB body (the server answers at the header, before the client has sent it all).
            self.assertIn(b" 413 ", self.raw(d, b"POST /v1/faults HTTP/1.1\r\nHost: x\r\nContent-Length: 1048576\r\n"
                                              b"Content-Type: application/json\r\n\r\n" + b" " * 4096))
            self.assertIn(b" 431 ", self.raw(d, b"GET /v1/health HTTP/1.1\r\nHost: x\r\nX-Big: " + b"a" * 65536 +
                                              b"\r\n\r\n"))
            self.assertIn(b" 400 ", self.raw(d, bytes(random.Random(4).randrange(256) for _ in range(4096)) +
                                              b"\r\n\r\n"))
            for c in slow:
                c.close()
            self.assertEqual(self.request(d, "GET", "/v1/health"), 200)


if __name__ == "__main__":
    unittest.main()
