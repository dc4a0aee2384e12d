"""Several 251-servo buses in one lss-emu (issue 15, "Scale").

Writes a config of --buses buses of --servos servos each (IDs from 0, real timing, MuJoCo,
nobody talking), starts the daemon and measures exec -> READY, then over --seconds: the
"physics behind real time" warnings in its log (start-up included), the late physics ticks
and re-syncs each bus reports (GET /v1/bus), and the daemon's CPU. Beside it, in the same
run, the bare steps of as many separate copies of one bus's model (--write-mjcf of that bus),
stepped in turn as the daemon's buses are separate worlds: the ratio daemon CPU / bare CPU. The
figure against one copy stepped that many times (its data stays in cache: 3.5-5 % cheaper a
step) is printed beside it, as the ratio was taken before 2026-12-24.

With --windows N (N > 1, the default 6) the --seconds are N windows, each followed by the bare steps on the
same CPU while the daemon is stopped (SIGSTOP; it re-syncs when continued, and the next window
starts after that): the median of the N ratios, so that a machine whose speed drifts during the
run (it did, by 60 %, on 2026-12-24) cannot set the daemon's minute against a bare figure taken
in another state. Warnings are then counted within the windows only (a stop makes its own).
--windows 1 is the single window of before 2026-12-24 04:00 UTC.

    /usr/bin/python3 bench/daemon/scale.py --build build [--buses 4] [--servos 251] [--seconds 60]
        [--windows N]
"""

import argparse
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_daemon import bare_step_cpu, cpu_list, pin, proc_cpu_s, proc_sleeps, read_ready  # noqa: E402

BEHIND = "behind real time"


def behind_count(log_path):
    with open(log_path, errors="replace") as f:
        return sum(BEHIND in l for l in f)


def windowed(a, p, log_path, bench, mjcf, cpu, ready_ms):
    """--windows: N windows of the daemon, each followed by the bare steps with the daemon stopped."""
    per = a.seconds / a.windows
    ratios, behind = [], 0
    for w in range(a.windows):
        b0 = behind_count(log_path)
        c0, t0 = proc_cpu_s(p.pid), time.monotonic()
        time.sleep(per)
        c1, t1 = proc_cpu_s(p.pid), time.monotonic()
        behind += behind_count(log_path) - b0
        daemon = (c1 - c0) / (t1 - t0)
        p.send_signal(signal.SIGSTOP)
        try:
            bare = bare_step_cpu(bench, mjcf, 1000, cpu=cpu, worlds=a.buses) * 1000 * a.buses
        finally:
            p.send_signal(signal.SIGCONT)
        time.sleep(0.5)  # past the re-sync of its restart
        ratios.append(daemon / bare)
        print("scale: window %d: daemon %.1f %% of a core, bare steps of %d worlds %.1f %%: %.2f" %
              (w + 1, daemon * 100, a.buses, bare * 100, ratios[-1]))
    print("scale: %d buses x %d servos%s: exec -> READY %.0f ms; %d windows of %.0f s: daemon / bare median %.2f "
          "(%.2f-%.2f); 'behind real time' warnings within the windows %d" %
          (a.buses, a.servos, "" if cpu is None else " on CPU %d" % cpu, ready_ms, a.windows, per,
           statistics.median(ratios), min(ratios), max(ratios), behind))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--physics-bench", help="default: BUILD/bench/physics/lss_bench_physics")
    ap.add_argument("--buses", type=int, default=4)
    ap.add_argument("--servos", type=int, default=251)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--windows", type=int, default=6,
                    help="split --seconds into this many windows, the bare steps after each (see above); "
                         "1: one window, the bare steps after the daemon has exited (default: %(default)s)")
    ap.add_argument("--cpu", default=str(min(os.sched_getaffinity(0))),
                    help="the one CPU the daemon (from exec) and the bare steps run on (bench_daemon.pin), "
                         "or 'none' (default: %(default)s)")
    a = ap.parse_args()
    cpu = cpu_list(a.cpu)[0]
    binary = os.path.join(a.build, "lss-emu")
    bench = a.physics_bench or os.path.join(a.build, "bench", "physics", "lss_bench_physics")
    work = tempfile.mkdtemp(prefix="lss-bench-scale-")
    try:
        servos = "0-%d" % (a.servos - 1)
        conf = os.path.join(work, "buses.toml")
        with open(conf, "w") as f:
            f.write('state_dir = "%s"\ncontrol = "127.0.0.1:0"\nlog_level = "info"\n' % os.path.join(work, "state"))
            for i in range(a.buses):
                f.write('\n[[bus]]\nname = "bus%d"\npty = "%s"\nservos = "%s"\n' % (i, os.path.join(work, "tty%d" % i),
                                                                                    servos))
        mjcf = os.path.join(work, "bus.xml")
        subprocess.run([binary, "--pty", os.path.join(work, "w"), "--servos", servos, "--write-mjcf", mjcf], check=True)

        log_path = os.path.join(work, "log")
        t0 = time.monotonic()
        p = subprocess.Popen([binary, "--config", conf], stdout=subprocess.PIPE, stderr=open(log_path, "wb"),
                             preexec_fn=(lambda: pin(os.getpid(), cpu)) if cpu is not None else None)
        ready = read_ready(p, log_path, 60)
        ready_ms = (time.monotonic() - t0) * 1000
        if a.windows > 1:
            windowed(a, p, log_path, bench, mjcf, cpu, ready_ms)
            p.send_signal(signal.SIGTERM)
            p.wait(30)
            return
        c0, s0, w0 = proc_cpu_s(p.pid), proc_sleeps(p.pid), time.monotonic()
        time.sleep(a.seconds)
        c1, s1, w1 = proc_cpu_s(p.pid), proc_sleeps(p.pid), time.monotonic()
        daemon = (c1 - c0) / (w1 - w0)
        sleeps = (s1 - s0) / (w1 - w0)
        with urllib.request.urlopen(ready["control"] + "/v1/buses", timeout=10) as r:
            buses = json.loads(r.read().decode())
        p.send_signal(signal.SIGTERM)
        p.wait(30)
        log = open(log_path, errors="replace").read()
        behind = [l for l in log.splitlines() if BEHIND in l]
        # CPU s per simulated second, all buses: N worlds in turn, and one world N times
        bare = bare_step_cpu(bench, mjcf, 2000, cpu=cpu, worlds=a.buses) * 1000 * a.buses
        bare_one = bare_step_cpu(bench, mjcf, 2000, cpu=cpu) * 1000 * a.buses
        print("scale: %d buses x %d servos%s: exec -> READY %.0f ms; over %.0f s: daemon CPU %.1f %% of a core, "
              "bare mj_steps of %d worlds %.1f %% (daemon / bare %.2f; against one world stepped %d times %.1f %%: "
              "%.2f); 'behind real time' warnings %d; the daemon's threads slept %.0f times a second" %
              (a.buses, a.servos, "" if cpu is None else " on CPU %d" % cpu, ready_ms, a.seconds, daemon * 100,
               a.buses, bare * 100, daemon / bare, a.buses, bare_one * 100, daemon / bare_one, len(behind), sleeps))
        for b in buses:
            rt = b.get("real_time", {})
            print("scale:   %s: physics ticks %d, late %d, re-syncs %d, max lag %d us" % (
                b["name"], b["counters"]["physics_ticks"], rt.get("late_ticks", -1), rt.get("resyncs", -1),
                rt.get("max_lag_us", -1)))
        for l in behind[:8]:
            print("scale:   log: " + re.sub(r"^\S+ \S+ ", "", l))
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
