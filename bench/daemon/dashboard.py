"""Benchmark of the dashboard's streams (docs/benchmarks.md, "Dashboard streams").

18 servos at 921600 baud with MuJoCo and a full-speed host loop on the pty (one #<id>QD in flight,
back to back); in alternating windows, with and without what an open dashboard reads: GET /v1/events
with state at 20 Hz, world poses at 20 Hz and the sniffer on, read by a separate client process.
Per window, from differences of GET /metrics and GET /v1/bus: the share of reply bytes written more
than 500 us after their wire time (p99 <= 500 us means at most 1 %), physics ticks late, and the
daemon's CPU. The daemon is pinned to one CPU, the host loop and the reader to another (bench_daemon.pin).
Then 251 servos with a state stream at 10 Hz: how many events arrive in a few seconds.

  /usr/bin/python3 bench/daemon/dashboard.py --build build [--quick] [--fifo 10]
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import threading
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_daemon import Emu, default_cpus, open_port, other_cpu, pin, proc_cpu_s, wait_answer  # noqa: E402

# A separate process reading the stream as the page does, counting events (printed at SIGTERM / EOF).
READER = r"""
import signal, socket, sys
host, port, query = sys.argv[1], int(sys.argv[2]), sys.argv[3]
s = socket.create_connection((host, port))
s.sendall(("GET /v1/events?%s HTTP/1.1\r\nHost: x\r\n\r\n" % query).encode())
counts, buf, n = {}, b"", 0
def done(*_):
    print(" ".join("%s=%d" % kv for kv in sorted(counts.items())), "bytes=%d" % n, flush=True)
    sys.exit(0)
signal.signal(signal.SIGTERM, done)
while True:
    b = s.recv(65536)
    if not b:
        done()
    n += len(b)
    buf += b
    while b"\n\n" in buf:
        block, buf = buf.split(b"\n\n", 1)
        for line in block.split(b"\n"):
            if line.startswith(b"event: "):
                k = line[7:].decode()
                counts[k] = counts.get(k, 0) + 1
"""


def fifo(pid, priority):
    """SCHED_FIFO at `priority` for every thread of `pid` (0: leaves them as they are). On a machine
    loaded by other work the figures then measure the daemon, not the other jobs' share of the CPUs."""
    if not priority:
        return
    for tid in os.listdir("/proc/%d/task" % pid):
        try:
            os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(priority))
        except OSError:
            pass


def metrics(url):
    with urllib.request.urlopen(url + "/metrics", timeout=10) as r:
        text = r.read().decode()
    buckets = {}
    for m in re.finditer(r'^lss_reply_byte_lateness_us_bucket\{[^}]*le="([^"]+)"\} (\S+)$', text, re.M):
        buckets[m.group(1)] = float(m.group(2))
    late = re.search(r"^lss_physics_late_ticks_total\{[^}]*\} (\S+)$", text, re.M)
    return buckets, float(late.group(1)) if late else 0.0


class HostLoop(threading.Thread):
    """Full-speed round trips on the pty: #<id>QD, wait for the reply, the next at once."""

    def __init__(self, path, ids, baud):
        super().__init__(daemon=True)
        self.port = open_port(path, baud)
        self.ids = ids
        self.stop_flag = False
        self.count = 0

    def run(self):
        self.port.timeout = 0.5
        i = 0
        while not self.stop_flag:
            self.port.write(b"#%dQD\r" % self.ids[i % len(self.ids)])
            if self.port.read_until(b"\r").endswith(b"\r"):
                self.count += 1
            i += 1


def start_reader(url, query, cpu, priority=0):
    host, port = url[len("http://"):].rsplit(":", 1)

    def setup():
        pin(os.getpid(), cpu)
        fifo(os.getpid(), priority)

    return subprocess.Popen([sys.executable, "-c", READER, host, port, query], stdout=subprocess.PIPE,
                            universal_newlines=True, preexec_fn=setup)


def stop_reader(p):
    p.terminate()
    out = p.communicate(timeout=10)[0].strip()
    return dict((k, int(v)) for k, v in (kv.split("=") for kv in out.split()) if v.isdigit())


def window(emu, seconds):
    b0, l0 = metrics(emu.ready["control"])
    c0, w0 = proc_cpu_s(emu.proc.pid), time.monotonic()
    time.sleep(seconds)
    c1, w1 = proc_cpu_s(emu.proc.pid), time.monotonic()
    b1, l1 = metrics(emu.ready["control"])
    total = b1["+Inf"] - b0["+Inf"]
    over = total - (b1["500"] - b0["500"])
    return {"cpu": (c1 - c0) / (w1 - w0), "bytes": total, "over500": over, "late_ticks": l1 - l0}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--windows", type=int, default=0, help="windows of each kind (default 6, --quick 3)")
    ap.add_argument("--seconds", type=float, default=0, help="seconds per window (default 4, --quick 2)")
    ap.add_argument("--fifo", type=int, default=0,
                    help="run the daemon, the host loop and the reader at this SCHED_FIFO priority (0: off)")
    a = ap.parse_args()
    binary = os.path.join(a.build, "lss-emu")
    windows = a.windows or (3 if a.quick else 6)
    seconds = a.seconds or (2.0 if a.quick else 4.0)
    cpus = default_cpus().split(",")
    daemon_cpu = int(cpus[0]) if cpus[0] != "none" else None
    client_cpu = other_cpu(daemon_cpu)

    emu = Emu(binary, "--servos", "1-18", "--baud", "921600", "--boot-delay", "0.3", "--control", "127.0.0.1:0")
    pin(emu.proc.pid, daemon_cpu)
    fifo(emu.proc.pid, a.fifo)
    fifo(os.getpid(), a.fifo)  # the host loop's thread, started below, inherits it
    port = open_port(emu.pty, 921600)
    wait_answer(port, b"#18QID\r")
    port.close()
    loop = HostLoop(emu.pty, list(range(1, 19)), 921600)
    loop.start()
    if client_cpu is not None:
        os.sched_setaffinity(0, {client_cpu})
    time.sleep(1.0)
    rows = {"without": [], "with": []}
    events = []
    for i in range(windows):
        rows["without"].append(window(emu, seconds))
        reader = start_reader(emu.ready["control"], "state_hz=20&world_hz=20&sniff=1", client_cpu, a.fifo)
        time.sleep(0.3)
        rows["with"].append(window(emu, seconds))
        events.append(stop_reader(reader))
    loop.stop_flag = True
    loop.join(5)
    round_trips = loop.count
    emu.stop()

    def summary(name):
        r = rows[name]
        total = sum(x["bytes"] for x in r)
        over = sum(x["over500"] for x in r)
        return (statistics.median(x["cpu"] for x in r), total, over, sum(x["late_ticks"] for x in r))

    cpu0, bytes0, over0, late0 = summary("without")
    cpu1, bytes1, over1, late1 = summary("with")
    extra = [w["cpu"] - wo["cpu"] for w, wo in zip(rows["with"], rows["without"])]
    per_s = {k: sum(e.get(k, 0) for e in events) / (windows * (seconds + 0.3)) for k in ("state", "world", "sniff")}
    print("dashboard: 18 servos at 921600, MuJoCo, full-speed host loop (%d round trips), %d x %.0f s windows each,"
          " daemon on CPU %s, host loop and reader on CPU %s, SCHED_FIFO %s" % (
              round_trips, windows, seconds, daemon_cpu, client_cpu, a.fifo or "off"))
    print("dashboard:   without streams: daemon %.1f %% of a core; reply bytes > 500 us late: %d of %d (%.3f %%);"
          " late physics ticks %d" % (cpu0 * 100, over0, bytes0, 100.0 * over0 / max(bytes0, 1), late0))
    print("dashboard:   with streams (state 20 Hz, world 20 Hz, sniff): daemon %.1f %% of a core; reply bytes > 500 us"
          " late: %d of %d (%.3f %%); late physics ticks %d; events/s received: state %.1f, world %.1f, sniff %.1f" % (
              cpu1 * 100, over1, bytes1, 100.0 * over1 / max(bytes1, 1), late1, per_s["state"], per_s["world"],
              per_s["sniff"]))
    print("dashboard:   extra CPU for serving the streams: median %.2f %% of a core [%s] (target <= 5 %%);"
          " p99 lateness <= 500 us: %s (target: yes); late ticks with streams: %d (target 0)" % (
              statistics.median(extra) * 100, ", ".join("%.2f" % (e * 100) for e in extra),
              "yes" if over1 <= 0.01 * bytes1 else "no", late1))

    # 251 servos: the table's stream at 10 Hz keeps up.
    emu = Emu(binary, "--servos", "0-250", "--boot-delay", "0.3", "--control", "127.0.0.1:0")
    pin(emu.proc.pid, daemon_cpu)
    fifo(emu.proc.pid, a.fifo)
    time.sleep(1.0)
    span = 3.0 if a.quick else 6.0
    reader = start_reader(emu.ready["control"], "state_hz=10", client_cpu, a.fifo)
    c0, w0 = proc_cpu_s(emu.proc.pid), time.monotonic()
    time.sleep(span)
    c1, w1 = proc_cpu_s(emu.proc.pid), time.monotonic()
    got = stop_reader(reader)
    rt = emu.get("/v1/bus")["real_time"]
    emu.stop()
    print("dashboard: 251 servos, state stream at 10 Hz for %.0f s: %d state events (%.1f/s, target 10), %.1f MiB,"
          " daemon %.1f %% of a core; reply-byte lateness p99 %d us, late ticks %d" % (
              span, got.get("state", 0), got.get("state", 0) / span, got.get("bytes", 0) / 2**20,
              (c1 - c0) / (w1 - w0) * 100, rt["reply_byte_late_us"]["p99"], rt["late_ticks"]))


if __name__ == "__main__":
    sys.exit(main())
