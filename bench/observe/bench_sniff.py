"""Cost of the sniffer and the trace on a busy bus (docs/benchmarks.md "Sniffer and trace").

251 servos at 921600 baud, real timing, MuJoCo; a host loop queries #<id>QD for every
ID in turn, each as soon as the previous reply arrived, for --seconds. Run three
times: nothing enabled, --sniff FILE, --sniff FILE --trace FILE.csv (100 Hz),
and that again --rounds times in alternating order, so each configuration sees
the same moments of a shared machine. For each run: round trips per second, how
late reply bytes left the daemon after their wire time (p50/p99/max, the
daemon's own histogram from GET /v1/bus), physics periods run late (> 1 ms after
due) of those run, re-syncs, the daemon's CPU, and the sniffer lines written and
dropped.

    /usr/bin/python3 bench/observe/bench_sniff.py --build build [--seconds 10] [--rounds 2]
"""

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request

import serial

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "daemon"))
from bench_daemon import proc_cpu_s, read_ready  # noqa: E402


def run(binary, seconds, extra):
    work = tempfile.mkdtemp(prefix="lss-bench-sniff-")
    tty = os.path.join(work, "tty")
    args = [binary, "--pty", tty, "--state-dir", os.path.join(work, "state"), "--servos", "0-250",
            "--baud", "921600", "--boot-delay", "0.3", "--control", "127.0.0.1:0", "--log-level", "warn"]
    args += [a.replace("WORK", work) for a in extra]
    log = open(os.path.join(work, "log"), "wb")
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=log)
    ready = read_ready(p, os.path.join(work, "log"), 60)
    port = serial.Serial(tty, 921600, timeout=0.05)
    time.sleep(0.6)
    while True:  # booted
        port.write(b"#250QID\r")
        if port.read_until(b"\r").endswith(b"\r"):
            break

    trips, lost = 0, 0
    c0, t0 = proc_cpu_s(p.pid), time.monotonic()
    i = 0
    while time.monotonic() - t0 < seconds:
        port.write(b"#%dQD\r" % i)
        if port.read_until(b"\r").endswith(b"\r"):
            trips += 1
        else:
            lost += 1
        i = (i + 1) % 251
    wall = time.monotonic() - t0
    c1 = proc_cpu_s(p.pid)
    with urllib.request.urlopen(ready["control"] + "/v1/bus", timeout=10) as r:
        bus = json.loads(r.read().decode())
    rt = bus.get("real_time", {})
    rt["physics_ticks"] = bus["counters"]["physics_ticks"]
    port.close()
    p.send_signal(signal.SIGTERM)
    p.wait(30)
    log.close()
    text = open(os.path.join(work, "log")).read()
    sniff = os.path.join(work, "s.jsonl")
    lines = sum(1 for _ in open(sniff)) if os.path.exists(sniff) else 0
    m = re.search(r"sniff \S+: (\d+) line\(s\) dropped", text)
    shutil.rmtree(work, ignore_errors=True)
    return {"trips_s": trips / wall, "no_reply": lost, "cpu": (c1 - c0) / wall, "lines": lines,
            "dropped": int(m.group(1)) if m else 0, "rt": rt}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    binary = os.path.join(a.build, "lss-emu")
    configs = [("nothing enabled", []), ("--sniff", ["--sniff", "WORK/s.jsonl"]),
               ("--sniff + --trace 100 Hz", ["--sniff", "WORK/s.jsonl", "--trace", "WORK/t.csv"])]
    for k in range(a.rounds):
        for name, extra in (configs if k % 2 == 0 else configs[::-1]):
            r = run(binary, a.seconds, extra)
            rt = r["rt"]
            late = rt.get("reply_byte_late_us", {})
            print("sniff bench: %-26s %6.0f round trips/s, %d unanswered; reply bytes late p50 %s us, p99 %s us, "
                  "max %s us; late ticks %s of %s; %s re-sync(s); daemon CPU %.0f %% of a core; %d sniffer lines, "
                  "%d dropped" %
                  (name, r["trips_s"], r["no_reply"], late.get("p50"), late.get("p99"), late.get("max"),
                   rt.get("late_ticks"), rt.get("physics_ticks"), rt.get("resyncs"), r["cpu"] * 100, r["lines"],
                   r["dropped"]))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
