"""Soak benchmark of lss-emu: a long real-timing run with 251 servos, a host loop (over the pty or
the TCP endpoint), faults coming and going and the control API polled, beside an idle lss-emu
started with the same options and a plain pty echo (the machine's own pty noise).
See docs/reliability.md ("Soak") for what each figure means and the targets."""

import argparse
import json
import multiprocessing
import os
import re
import sys
import threading
import time
import urllib.request

import serial

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "daemon"))
from bench_daemon import Emu, PtyEcho, round_trip, wait_answer  # noqa: E402

BAUD = 921600
OPTIONS = ("--servos", "0-250", "--baud", str(BAUD), "--timing", "real",
           "--control", "127.0.0.1:0", "--tcp", "127.0.0.1:0")
# Faults go only to these servos; the host loop queries every other one, so no fault
# explains a missed reply of the loop.
FAULT_SERVOS = (5, 6, 7)
FAULTS = (
    {"kind": "heat", "watts": 20},
    {"kind": "delay_reply", "delay_ms": 20},
    {"kind": "drop_reply"},
    {"kind": "corrupt_reply", "bit_flips": 2},
    {"kind": "block"},
    {"kind": "external_torque", "torque_mnm": 200},
    {"kind": "encoder_offset", "offset_ddeg": 100},
    {"kind": "truncate_reply"},
)
FAULT_EVERY_S = 2.0     # a new fault this often, each lasting FAULT_LIFE_MS
FAULT_LIFE_MS = 3000
POLL_EVERY_S = 0.2      # GET /v1/bus, /v1/servos/5, /metrics
REPLY_TIMEOUT_S = 1.0   # no reply by then: missed (the wire time of a reply is ~0.1 ms)
SLOW_S = 0.020          # a reply later than this (round trip) counts as slow
BEHIND = "physics behind real time by"  # the driver's warning: lag > 20 ms, at most one per 5 s


class HostLoop(threading.Thread):
    """Queries QD then QC of every servo not in FAULT_SERVOS, one query in flight."""

    def __init__(self, url):
        super().__init__(daemon=True)
        self.port = serial.serial_for_url(url, BAUD, timeout=REPLY_TIMEOUT_S)
        wait_answer(self.port, b"#0QID\r")
        time.sleep(0.3)  # a reply to an earlier probe of wait_answer may still come: drop it
        self.port.reset_input_buffer()
        self.port.timeout = REPLY_TIMEOUT_S
        self.ids = [i for i in range(251) if i not in FAULT_SERVOS]
        self.queries = self.missed = self.garbled = self.slow = 0
        self.stop = threading.Event()

    def run(self):
        n = 0
        while not self.stop.is_set():
            sid = self.ids[(n // 2) % len(self.ids)]
            cmd = b"QD" if n % 2 == 0 else b"QC"
            n += 1
            t = time.monotonic()
            self.port.write(b"#%d%s\r" % (sid, cmd))
            r = self.port.read_until(b"\r")
            self.queries += 1
            self.slow += time.monotonic() - t > SLOW_S
            if not r.endswith(b"\r"):
                self.missed += 1
                print("soak: %s: no reply to #%d%s" % (time.strftime("%H:%M:%S"), sid, cmd.decode()), file=sys.stderr)
                self.port.reset_input_buffer()
            elif not re.fullmatch(rb"\*%d%s-?\d+\r" % (sid, cmd), r):
                self.garbled += 1
                print("soak: %s: #%d%s answered %r" % (time.strftime("%H:%M:%S"), sid, cmd.decode(), r), file=sys.stderr)
                time.sleep(0.05)  # let whatever else is on the line arrive, then drop it
                self.port.reset_input_buffer()
        self.port.close()


class ControlLoop(threading.Thread):
    """Polls the control API and adds a fault on FAULT_SERVOS every FAULT_EVERY_S."""

    def __init__(self, emu):
        super().__init__(daemon=True)
        self.emu = emu
        self.polls = self.faults = self.errors = 0
        self.paths = ["/v1/bus", "/v1/servos/5"]
        try:
            self.request("/metrics")
            self.paths.append("/metrics")
        except OSError:
            print("soak: no GET /metrics in this build; not polled", file=sys.stderr)
        self.stop = threading.Event()

    def request(self, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        with urllib.request.urlopen(urllib.request.Request(self.emu.ready["control"] + path, data=data),
                                    timeout=10) as r:
            return r.status, r.read()

    def run(self):
        next_fault = time.monotonic()
        k = 0
        while not self.stop.wait(POLL_EVERY_S):
            try:
                for path in self.paths:
                    self.request(path)
                    self.polls += 1
                if time.monotonic() >= next_fault:
                    spec = dict(FAULTS[k % len(FAULTS)], servo=FAULT_SERVOS[k % len(FAULT_SERVOS)],
                                duration_ms=FAULT_LIFE_MS)
                    k += 1
                    status, _ = self.request("/v1/faults", spec)
                    self.faults += status == 201
                    self.errors += status != 201
                    next_fault += FAULT_EVERY_S
            except OSError as e:  # urllib's HTTPError and URLError are OSErrors
                self.errors += 1
                print("soak: control API error: %s" % e, file=sys.stderr)


PROBE_QUERY = b"#1QD\r"
PROBE_REPLY = b"*1QD0\r"
PROBE_PAUSE_S = 0.001   # between round trips: the probe should load the machine little
PROBE_FIELDS = ("round_trips", "over_timeout", "over_slow", "worst_ms")


def pty_probe(seconds, totals):
    """The machine's own pty noise, with no lss-emu in the path: round trips through a plain
    pty echo, added up in `totals` (a shared array of PROBE_FIELDS)."""
    echo = PtyEcho(PROBE_REPLY)
    port = serial.Serial(echo.name, BAUD, timeout=10.0)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        dt, _ = round_trip(port, PROBE_QUERY)
        with totals.get_lock():
            totals[0] += 1
            totals[1] += dt > REPLY_TIMEOUT_S
            totals[2] += dt > SLOW_S
            totals[3] = max(totals[3], dt * 1000.0)
        time.sleep(PROBE_PAUSE_S)
    port.close()
    echo.close()


class Probe:
    """pty_probe in a forked process of its own (its own interpreter: no GIL shared with the
    host loop); .stats() reads its totals so far."""

    def __init__(self, seconds):
        ctx = multiprocessing.get_context("fork")
        self._totals = ctx.Array("d", len(PROBE_FIELDS))
        self._proc = ctx.Process(target=pty_probe, args=(seconds, self._totals), daemon=True)

    def start(self):
        self._proc.start()

    def stats(self):
        with self._totals.get_lock():
            return dict(zip(PROBE_FIELDS, self._totals))

    def finish(self):
        if self._proc.exitcode:
            print("soak: the pty probe failed (exit %d); its figures are missing" % self._proc.exitcode,
                  file=sys.stderr)
        self._proc.terminate()
        self._proc.join(10)


def fd_count(pid):
    return len(os.listdir("/proc/%d/fd" % pid))


def behind_warnings(emu):
    with open(os.path.join(emu.dir, "log"), errors="replace") as f:
        return f.read().count(BEHIND)


def sample(emu):
    bus = emu.get("/v1/bus")
    rt = bus["real_time"]
    return {"rss": emu.rss_kb(), "fds": fd_count(emu.proc.pid), "resyncs": rt["resyncs"],
            "late": rt["late_ticks"], "ticks": bus["counters"]["physics_ticks"],
            "lost": rt["lost_us"], "lag": rt["max_lag_us"], "behind": behind_warnings(emu),
            "p99": rt["reply_byte_late_us"]["p99"]}


def row(minute, s, h, c):
    return ("%3d  %8d %4d  %7d %6d %7d %5d  %5d %6d  %7d %9d %10d %6d %10d" %
            (minute, s["rss"], s["fds"], h.queries, h.missed, h.garbled, h.slow, c.faults, c.polls,
             s["resyncs"], s["lost"], s["lag"], s["behind"], s["late"]))


def probe_row(p):
    return "      probe: round trips %d, over %g s %d, over %d ms %d, worst %.1f ms" % (
        p["round_trips"], REPLY_TIMEOUT_S, p["over_timeout"], SLOW_S * 1000, p["over_slow"], p["worst_ms"])


def idle_row(s):
    return "      idle: %8d %4d  resyncs %d lost_us %d max_lag_us %d behind %d late_ticks %d" % (
        s["rss"], s["fds"], s["resyncs"], s["lost"], s["lag"], s["behind"], s["late"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", required=True)
    ap.add_argument("--minutes", type=int, default=10)
    ap.add_argument("--minute-s", type=float, default=60.0, help="length of a 'minute' (shorter: a quick check)")
    ap.add_argument("--link", choices=("pty", "tcp"), default="pty",
                    help="how the host loop reaches the busy daemon: its pty (pyserial at %d baud) or its raw TCP"
                         " endpoint (pyserial's socket://)" % BAUD)
    ap.add_argument("--pin", action="store_true",
                    help="both daemons on one CPU, the host loop, API poller and probe on another: the host side's"
                         " CPU then does not compete with the daemons (needs two CPUs)")
    a = ap.parse_args()
    if a.minutes < 2:
        sys.exit("soak: MINUTES must be at least 2 (minute 1 is the warm-up)")
    pinned = ""
    if a.pin:
        cpus = sorted(os.sched_getaffinity(0))
        if len(cpus) < 2:
            sys.exit("soak: --pin needs two CPUs; this process may run on %d" % len(cpus))
        # Affinity is inherited at fork and by new threads: the daemons (and every thread they start)
        # get the first CPU; then this process, before it starts any thread or the probe, the second.
        os.sched_setaffinity(0, {cpus[0]})
    busy = Emu(a.binary, *OPTIONS)
    idle = Emu(a.binary, *OPTIONS)
    if a.pin:
        os.sched_setaffinity(0, {cpus[1]})
        pinned = "; daemons on CPU %d, host loop, API poller and probe on CPU %d" % (cpus[0], cpus[1])
    host = HostLoop(busy.pty if a.link == "pty" else "socket://" + busy.ready["tcp"])
    ctl = ControlLoop(busy)
    probe = Probe(a.minutes * a.minute_s + 5)
    print("soak: %d min, lss-emu pid %d (host loop over its %s, faults on servos %s, API polled) beside idle pid %d"
          " and a plain pty echo (the probe); %s%s"
          % (a.minutes, busy.proc.pid, a.link, ",".join(map(str, FAULT_SERVOS)), idle.proc.pid, " ".join(OPTIONS),
             pinned))
    print("(counts are totals since the start; slow: round trip > %d ms; behind: 'behind > 20 ms' warnings)"
          % (SLOW_S * 1000))
    print("min   rss_kB  fds  queries missed garbled  slow faults  polls  resyncs   lost_us max_lag_us behind late_ticks")
    s0, i0 = sample(busy), sample(idle)
    print(row(0, s0, host, ctl))
    print(idle_row(i0))
    host.start()
    ctl.start()
    probe.start()
    t0 = time.monotonic()
    rows = []
    try:
        for m in range(1, a.minutes + 1):
            time.sleep(max(0.0, t0 + a.minute_s * m - time.monotonic()))
            s, i = sample(busy), sample(idle)
            rows.append((s, i))
            print(row(m, s, host, ctl))
            print(idle_row(i))
            print(probe_row(probe.stats()))
            sys.stdout.flush()
            if host.is_alive() is False or busy.proc.poll() is not None:
                print("soak: host loop or daemon stopped early", file=sys.stderr)
                break
    finally:
        host.stop.set()
        ctl.stop.set()
        host.join(5)
        ctl.join(15)
        probe.finish()
        busy.stop()
        idle.stop()
    summary(rows, s0, i0, host, ctl, probe.stats())


def summary(rows, s0, i0, host, ctl, probe):
    (b1, i1), (bn, inn) = rows[0], rows[-1]
    growth = bn["rss"] - b1["rss"]
    idle_growth = inn["rss"] - i1["rss"]
    print("soak: RSS %d kB at start, %d kB after minute 1, %d kB at the end: growth after minute 1 %+d kB"
          " (target < 1024); idle %+d kB" % (s0["rss"], b1["rss"], bn["rss"], growth, idle_growth))
    print("soak: fds %d at start, %d at the end; idle %d -> %d" % (s0["fds"], bn["fds"], i0["fds"], inn["fds"]))
    print("soak: %d queries, %d missed, %d garbled (target 0), %d slower than %d ms; %d faults added, %d API polls,"
          " %d API errors" % (host.queries, host.missed, host.garbled, host.slow, SLOW_S * 1000, ctl.faults,
                              ctl.polls, ctl.errors))
    print("soak: the machine's own pty noise (a plain pty echo, no lss-emu): %d round trips, %d over %g s"
          " (what the host loop counts as missed), %d over %d ms, worst %.1f ms; misses of the host loop"
          " over the pty are the machine's, not lss-emu's, when the probe has them too"
          % (probe["round_trips"], probe["over_timeout"], REPLY_TIMEOUT_S, probe["over_slow"], SLOW_S * 1000,
             probe["worst_ms"]))
    def late(a, b):  # late ticks after minute 1, per million periods run
        ticks = b["ticks"] - a["ticks"]
        return b["late"] - a["late"], ticks, 1e6 * (b["late"] - a["late"]) / ticks if ticks else 0.0
    bl, bt, bppm = late(b1, bn)
    il, it, ippm = late(i1, inn)
    print("soak: late ticks after minute 1 (run > 1 ms after due): busy %d of %d periods (%.1f ppm), idle %d of %d"
          " (%.1f ppm); target: busy not beyond idle" % (bl, bt, bppm, il, it, ippm))
    print("soak: busy: resyncs %d, lost_us %d, max_lag_us %d, 'behind >20 ms' warnings %d,"
          " reply byte lateness p99 %d us" % (bn["resyncs"], bn["lost"], bn["lag"], bn["behind"], bn["p99"]))
    print("soak: idle: resyncs %d, lost_us %d, max_lag_us %d, 'behind >20 ms' warnings %d"
          % (inn["resyncs"], inn["lost"], inn["lag"], inn["behind"]))


if __name__ == "__main__":
    main()
