"""Hosts that open the pty, write a query and close it at once, again and
again, with the TCP endpoint listening too (issue 14): a host that then opens
it and queries is answered every time, under both timings, and does not read
the replies meant for the hosts that left (a closed serial port loses them).
A pytest suite that opens the port per test does exactly this.

Issue 24 (PtyReconnect): what a client writes before it closes goes on the wire
at its time and the replies to it never reach the next client, even when the
daemon runs late and finds the close and the next open queued together: the
issue's loop (500 pyserial opens, `#3QD` before every 7th close, a `#2QID`
probe every 50th) with and without the control port and TCP, both timings;
a client closing with its reply in flight, then one that reads only its own;
a reconnect storm with every endpoint on."""

import json
import os
import select
import socket
import threading
import time
import unittest
import urllib.request

import serial

from lss_harness import Daemon, read_reply, wait_answering

CYCLES = 500
PROBE_EVERY = 10
GAP_S = 0.003  # after each close: the reply is due while nobody has the pty open


def probe(path, timeout=0.5):
    """Opens the pty raw (no flush, unlike pyserial), asks servo 0 for its LED
    colour; returns (answered, stale replies to the churn's queries read first,
    asked twice). A query the kernel merged with the last client's bytes (it
    was written before the daemon read those; docs/reliability.md) may go
    unanswered, never answered to the wrong client: it is asked once more."""
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        got = b""
        for attempt in range(2):
            os.write(fd, b"#0QLED\r")
            deadline = time.monotonic() + (timeout if attempt else 0.2)
            while b"*0QLED0\r" not in got and time.monotonic() < deadline:
                if select.select([fd], [], [], max(0.0, deadline - time.monotonic()))[0]:
                    got += os.read(fd, 4096)
            if b"*0QLED0\r" in got:
                break
        return b"*0QLED0\r" in got, got.count(b"*0QID0\r"), attempt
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
            lost, stale, again = [], 0, 0
            for i in range(CYCLES):
                write_close(d.pty_path)
                if gap_s:
                    time.sleep(gap_s)
                if i % PROBE_EVERY == PROBE_EVERY - 1:
                    answered, n, twice = probe(d.pty_path)
                    stale += n
                    again += twice
                    if not answered:
                        lost.append(i)
            what = "%s timing, %s" % (timing, write_close.__name__)
            print("%s: %d stale, %d of %d probes asked twice" % (what, stale, again, CYCLES // PROBE_EVERY))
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


def issue_loop(path, cycles=500, shared=False):
    """The issue's loop; returns (probes whose reply was not their own, probes
    that read nothing and asked again). shared: other hosts query servo 1
    meanwhile (one wire: their replies reach the pty too), so a probe reads
    until its own and fails on any other. A probe whose bytes the kernel merged
    with the last client's (it wrote before the daemon read those; see
    docs/reliability.md) may get no reply: it asks once more, as a host does."""
    wrong, lost = [], []
    for i in range(cycles):
        s = serial.Serial(path, 115200, timeout=0.5)
        if i % 50 == 49:
            for attempt in range(2):
                s.reset_input_buffer()
                s.write(b"#2QID\r")
                r = s.read_until(b"\r")
                while shared and r.startswith(b"*1QID1"):
                    r = s.read_until(b"\r")
                if r or attempt:
                    break
                lost.append(i)
            if r != b"*2QID2\r":
                wrong.append((i, r))
        if i % 7 == 0:
            s.write(b"#3QD\r")
        s.close()
    return wrong, lost


class PtyReconnect(unittest.TestCase):
    def loop(self, timing, *extra, tcp=False):
        with Daemon("--timing", timing, "--physics", "kinematic", *extra, tcp=tcp, boot_delay=0) as d:
            with d.open_pty() as p:
                wait_answering(p, 2)
                wait_answering(p, 3)
            t0 = time.monotonic()
            wrong, lost = issue_loop(d.pty_path)
            print("%s timing %s: 500 cycles in %.1f s, %d of 10 probes read another's reply %s, %d asked twice" % (
                timing, " ".join(extra) or "(pty only)", time.monotonic() - t0, len(wrong), wrong[:3], len(lost)))
            self.assertEqual(wrong, [], "probes that read a reply not to their query")
            self.assertTrue(d.alive())

    def test_issue_loop_fast_with_control_and_tcp(self):
        self.loop("fast", "--control", "127.0.0.1:0", tcp=True)

    def test_issue_loop_real_with_control_and_tcp(self):
        self.loop("real", "--control", "127.0.0.1:0", tcp=True)

    def test_issue_loop_fast_pty_only(self):
        self.loop("fast")

    def test_issue_loop_real_pty_only(self):
        self.loop("real")

    def test_a_client_closing_with_its_reply_in_flight_leaves_nothing_for_the_next(self):
        # Real timing at 9600: a QD query takes 5.2 ms on the wire, its reply's first
        # byte is out 6.4 ms after it was written. The client closes before that, with
        # its queries and replies in flight; the next opens raw (no flush) at once.
        # (A reply written while the client was still open and left unread can reach
        # a raw client opening before the daemon saw the close: those rounds, where
        # the close came late, are not counted; docs/reliability.md.)
        with Daemon("--baud", "9600", "--physics", "kinematic", tcp=False, boot_delay=0) as d:
            with serial.Serial(d.pty_path, 9600, timeout=1.0) as p:
                wait_answering(p, 3)
            counted, again = 0, 0
            for n in range(20):
                a = os.open(d.pty_path, os.O_RDWR | os.O_NOCTTY)
                t0 = time.monotonic()
                os.write(a, b"#3QD\r#3QD\r#3QD\r")  # answered over ~35 ms after it was written
                time.sleep(0.001 * (n % 4))
                os.close(a)
                late = time.monotonic() - t0 > 0.006
                b = os.open(d.pty_path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
                os.write(b, b"#2QID\r")
                got = b""
                for attempt in range(2):
                    deadline = time.monotonic() + (1.0 if attempt else 0.3)
                    while b"*2QID2\r" not in got and time.monotonic() < deadline:
                        if select.select([b], [], [], 0.05)[0]:
                            got += os.read(b, 4096)
                    if got or attempt:
                        break
                    again += 1  # merged with the last client's bytes (the limit): asked once more
                    os.write(b, b"#2QID\r")
                time.sleep(0.05)  # anything else that would still come
                while select.select([b], [], [], 0)[0]:
                    got += os.read(b, 4096)
                os.close(b)
                if late:
                    continue
                counted += 1
                self.assertEqual(got, b"*2QID2\r", "round %d: the new client read %r" % (n, got))
            print("in flight: %d of 20 rounds counted, %d asked twice" % (counted, again))
            self.assertGreaterEqual(counted, 10)

    def test_a_tcp_client_connecting_with_replies_in_flight_reads_only_its_own(self):
        # The same over TCP (one listener serves TCP and RFC 2217): a client that
        # connects while replies to an earlier client's queries are still on the
        # wire gets none of them, then its own.
        def read_for(s, secs, until=None):
            got, deadline = b"", time.monotonic() + secs
            while time.monotonic() < deadline and (until is None or until not in got):
                if select.select([s], [], [], 0.01)[0]:
                    chunk = s.recv(4096)
                    if not chunk:
                        break
                    got += chunk
            return got

        with Daemon("--baud", "9600", "--physics", "kinematic", pty=False, boot_delay=0) as d:
            with d.connect_tcp() as c:
                c.sendall(b"#3QD\r")
                self.assertEqual(read_for(c, 1.0, b"\r"), b"*3QD0\r")
            for n in range(10):
                a = d.connect_tcp()
                a.sendall(b"#3QD\r#3QD\r#3QD\r")  # answered over ~35 ms
                time.sleep(0.002 * (n % 4))
                a.close()
                b = d.connect_tcp()
                early = read_for(b, 0.08)  # the replies to a's queries end meanwhile
                b.sendall(b"#2QID\r")
                own = read_for(b, 1.0, b"*2QID2\r") + read_for(b, 0.05)
                b.close()
                self.assertEqual((early, own), (b"", b"*2QID2\r"), "round %d" % n)

    def test_reconnect_storm_with_every_endpoint_on(self):
        # The issue's loop (1000 pty cycles, 20 probes) while two threads connect,
        # write and close TCP and RFC 2217 clients and a third polls the control
        # API, all at once: every probe reads its own reply, nothing fails, and
        # the daemon's descriptors are back where they started.
        with Daemon("--timing", "fast", "--physics", "kinematic", "--control", "127.0.0.1:0",
                    "--rfc2217", "127.0.0.1:0", boot_delay=0) as d:
            with d.open_pty() as p:
                wait_answering(p, 2)
            fds_before = len(os.listdir("/proc/%d/fd" % d.proc.pid))
            host, port = d.tcp_address()
            rhost, rport = d.ready["rfc2217"][len("rfc2217://"):].rsplit(":", 1)
            stop = threading.Event()
            errors = []
            counts = {"tcp": 0, "rfc2217": 0, "control": 0}

            def tcp_storm(addr, kind):
                while not stop.is_set():
                    try:
                        c = socket.create_connection(addr, timeout=5.0)
                        if counts[kind] % 2 == 0:
                            c.sendall(b"#9QID\r")  # no servo 9: bytes on the line, no reply to collide with a probe's
                        c.close()
                    except OSError as e:
                        errors.append(repr(e))
                    counts[kind] += 1
                    time.sleep(0.0005)  # a storm, not a SYN flood: the listen backlog drops SYNs past it

            def control_poll():
                while not stop.is_set():
                    try:
                        with urllib.request.urlopen(d.ready["control"] + "/v1/bus", timeout=2) as r:
                            json.loads(r.read())
                    except OSError as e:
                        errors.append(repr(e))
                    counts["control"] += 1

            threads = [threading.Thread(target=tcp_storm, args=((host, port), "tcp")),
                       threading.Thread(target=tcp_storm, args=((rhost, int(rport)), "rfc2217")),
                       threading.Thread(target=control_poll)]
            for t in threads:
                t.start()
            t0 = time.monotonic()
            try:
                wrong, lost = issue_loop(d.pty_path, 1000, shared=True)
            finally:
                stop.set()
                for t in threads:
                    t.join(5)
            elapsed = time.monotonic() - t0
            fds_after = fds_before + 1
            for _ in range(50):  # closed connections leave the daemon's table as it notices them
                fds_after = len(os.listdir("/proc/%d/fd" % d.proc.pid))
                if fds_after <= fds_before:
                    break
                time.sleep(0.05)
            print("storm: 1000 pty cycles (20 probes) in %.1f s beside %d TCP and %d RFC 2217 connections and %d API "
                  "polls; %d probes wrong %s, %d asked twice; fds %d before, %d after" % (
                      elapsed, counts["tcp"], counts["rfc2217"], counts["control"], len(wrong), wrong[:3], len(lost),
                      fds_before, fds_after))
            self.assertEqual(wrong, [], "probes that read a reply not to their query")
            self.assertEqual(errors, [])
            self.assertLessEqual(fds_after, fds_before)
            with d.open_pty() as p:
                wait_answering(p, 2)
            self.assertTrue(d.alive())


if __name__ == "__main__":
    unittest.main()
