"""Two lss-emu builds (before / after a change) against bare mj_step, in one run.

Both daemons run the same bus (default: 251 idle servos, real timing) side by side; in each
window their CPU is read over the same wall-clock seconds, then a bare mj_step of the model
they generate (--write-mjcf) is timed. Each figure is a ratio taken in one window, so both
builds see the same moments of a shared machine; the medians are printed.

With --host, each window instead drives one daemon at a time with a full-speed host loop
(#<id>QD to every ID in turn at 921600, each as soon as the reply arrived), alternating
which goes first, the other daemon and the echo stopped (SIGSTOP) meanwhile; its CPU over the
window is compared as above, and each thread's CPU and context switches a round trip are
printed at the end. With --paced-echo, the
same loop also drives the ideal paced echo (bench/daemon/paced_echo.cpp, writing as the
daemon's driver does: 921600, 150 us latency, 50 us output hold, the same reply bytes as the
daemons' idle servos, --echo-value): a program that does
nothing but pace these replies through a pty, the floor of any emulator's cost there.

--shared-floor runs the bare step, one a millisecond, beside the echo on its CPU during the echo's
window, and prints the daemons against the sum of the two: an emulator on one CPU does both jobs,
and each evicts the other's caches.

Idle, --paced-floor also times the bare step paced as a quiet daemon runs (--batch steps every
--batch ms, lss_bench_physics --paced --batch: the caches go cold between batches as the daemon's
do) and prints the daemons against that floor too.

    /usr/bin/python3 bench/daemon/cost_vs.py --before OLD/lss-emu --after NEW/lss-emu \\
        --physics-bench BUILD/bench/physics/lss_bench_physics [--windows 5] [--seconds 2] \\
        [--host [--paced-echo BUILD/bench/daemon/lss_bench_paced_echo [--shared-floor]]] [--paced-floor]
"""

import argparse
import os
import signal
import statistics
import subprocess
import sys
import time

import serial

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_daemon import (Emu, PacedEcho, bare_step_cpu, bare_step_result, bare_step_start, cpu_list,  # noqa: E402
                          default_cpus, other_cpu, pin, thread_delta, thread_times)

BUS = ["--servos", "0-250", "--baud", "921600", "--boot-delay", "0.3", "--control", "127.0.0.1:0"]


def booted(emu):
    port = serial.Serial(emu.pty, 921600, timeout=0.05)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        port.write(b"#250QID\r")
        if port.read_until(b"\r").endswith(b"\r"):
            return port
    raise RuntimeError("no reply from servo 250")


def host_window(emu, port, seconds, threads=None):
    """CPU seconds per second of `emu` while a host queries it at full speed; round trips/s. With
    `threads` (a dict), adds each thread's [CPU s, context switches] and the round
    trips ("trips") of the window to it."""
    th0 = thread_times(emu.proc.pid)
    c0, t0 = emu.cpu_s(), time.monotonic()
    trips, i = 0, 0
    while time.monotonic() - t0 < seconds:
        port.write(b"#%dQD\r" % i)
        trips += port.read_until(b"\r").endswith(b"\r")
        i = (i + 1) % 251
    wall = time.monotonic() - t0
    cpu = (emu.cpu_s() - c0) / wall
    if threads is not None:
        for k, v in thread_delta(thread_times(emu.proc.pid), th0).items():
            row = threads.setdefault(k, [0.0, 0])
            for j, x in enumerate(v):
                row[j] += x
        threads["trips"] = threads.get("trips", 0) + trips
    return cpu, trips / wall


def print_threads(name, threads):
    """Per round trip, thread by thread: CPU and context switches."""
    n = threads.get("trips", 0)
    if not n:
        return
    rows = ["%s %.1f us, %.2f context switches" % (k, v[0] / n * 1e6, v[1] / n)
        for k, v in sorted(threads.items(), key=lambda kv: kv[0]) if k != "trips" and v[0] > 0]
    print("%s, a round trip by thread: %s" % (name, "; ".join(rows)))


def stopped_others(emus, echo, keep):
    """SIGSTOPs every daemon and the echo but `keep` (an idle one wakes 250 times a second on the
    window's CPU and evicts the measured one's caches); returns them, to SIGCONT after."""
    others = [e for e in list(emus.values()) + ([echo] if echo else []) if e is not keep]
    for e in others:
        e.proc.send_signal(signal.SIGSTOP)
    time.sleep(0.3)  # past the re-sync of `keep`'s own restart
    return others


def resume(others):
    for e in others:
        e.proc.send_signal(signal.SIGCONT)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", required=True)
    ap.add_argument("--after", required=True)
    ap.add_argument("--physics-bench", required=True)
    ap.add_argument("--windows", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--host", action="store_true")
    ap.add_argument("--paced-echo", help="with --host: also drive this ideal paced echo")
    ap.add_argument("--paced-floor", action="store_true",
                    help="idle: also the bare step paced --batch steps every --batch ms, the daemons against it")
    ap.add_argument("--batch", type=int, default=4,
                    help="steps a quiet daemon runs a wake-up: DriverLimits::quiet_defer_us (3 ms) / the period, "
                         "plus the one due (default: %(default)s)")
    ap.add_argument("--shared-floor", action="store_true",
                    help="with --paced-echo: also run the bare step, one a millisecond, beside the echo on its "
                         "CPU, and print the daemons against that sum (an emulator on one CPU does both jobs)")
    ap.add_argument("--echo-value", default="0",
                    help="the paced echo's reply value: what the daemons' idle servos answer to QD, so that "
                         "both write as many bytes a reply (default: %(default)s)")
    ap.add_argument("--hold-us", type=int, default=50, help="the paced echo's output hold (DriverLimits)")
    ap.add_argument("--cpus", default=default_cpus(),
                    help="CPUs the windows take in turn: the daemons, the paced echo and the bare step of a "
                         "window all on that one, the host loop on another (bench_daemon.pin); 'none': "
                         "nothing pinned (default: %(default)s)")
    a = ap.parse_args()
    cpus = cpu_list(a.cpus)

    emus = {"before": Emu(a.before, *BUS), "after": Emu(a.after, *BUS)}
    echo = PacedEcho(a.paced_echo, 921600, 150, a.hold_us, a.echo_value) if a.host and a.paced_echo else None
    echo_cpu, echo_ratio = [], []
    # The floor at each daemon's own rate: bare step + the echo's CPU per round trip x the daemon's
    # round trips/s (a daemon that answers more round trips than the echo does more work).
    at_rate = {"before": [], "after": []}
    try:
        ports = {k: booted(e) for k, e in emus.items()}
        echo_port = serial.Serial(echo.pty, 921600, timeout=0.05) if echo else None
        mjcf = os.path.join(emus["after"].dir, "bus.xml")
        subprocess.run([a.after, "--pty", emus["after"].pty + ".w", "--write-mjcf", mjcf] + BUS, check=True)
        ratio = {"before": [], "after": []}
        trips = {"before": [], "after": []}
        wakes = {"before": 0, "after": 0}       # driver wake-ups during the host windows
        trip_count = {"before": 0, "after": 0}
        cpus_of = {"before": [], "after": []}  # each window's CPU (of a core)
        echo_trips = []
        threads = {"before": {}, "after": {}, "paced echo": {}}
        paced_of, paced_ratio = [], {"before": [], "after": []}  # --paced-floor
        shared = []  # --shared-floor: (echo + the step beside it, the step beside it) in CPU s a second
        for w in range(a.windows):
            on = cpus[w % len(cpus)]
            if on is not None:
                for e in list(emus.values()) + ([echo] if echo else []):
                    pin(e.proc.pid, on)
                pin(os.getpid(), other_cpu(on))  # the host loop (and the bare step's parent)
                time.sleep(0.1)  # their next wake-ups run there
            cpu = {}
            order = ["before", "after"] if w % 2 == 0 else ["after", "before"]
            if a.host:
                for k in order:
                    w0 = emus[k].get("/v1/bus")["real_time"]["wakeups"]
                    others = stopped_others(emus, echo, emus[k])
                    try:
                        cpu[k], t = host_window(emus[k], ports[k], a.seconds, threads[k])
                    finally:
                        resume(others)
                    trips[k].append(t)
                    cpus_of[k].append(cpu[k])
                    wakes[k] += emus[k].get("/v1/bus")["real_time"]["wakeups"] - w0
                    trip_count[k] += t * a.seconds
                if echo:
                    others = stopped_others(emus, echo, echo)
                    beside = None
                    if a.shared_floor:  # the bare step paced one a millisecond beside the echo, on its CPU
                        beside = bare_step_start(a.physics_bench, mjcf, int(a.seconds * 1000) + 300, paced=True,
                                                 cpu=on)
                        time.sleep(0.15)  # past its model's load
                    try:
                        c, t = host_window(echo, echo_port, a.seconds, threads["paced echo"])
                    finally:
                        resume(others)
                    if beside:
                        step_s = bare_step_result(beside, timeout=60)
                        shared.append((c + step_s * 1000, step_s * 1000))
                        print("window %d: bare mj_step paced beside the echo %.1f %% of a core" % (w + 1,
                                                                                                 step_s * 1e5))
                    echo_cpu.append(c)
                    echo_trips.append(t)
                    print("window %d: paced echo %.1f %% of a core, round trips/s %.0f" % (w + 1, c * 100, t))
            elif on is None:  # side by side over the same seconds
                c0 = {k: e.cpu_s() for k, e in emus.items()}
                t0 = time.monotonic()
                time.sleep(a.seconds)
                wall = time.monotonic() - t0
                cpu = {k: (e.cpu_s() - c0[k]) / wall for k, e in emus.items()}
            else:
                # One at a time on the window's CPU, the other stopped: two daemons on one CPU evict
                # each other's caches (the same binary read 1.13 and 1.25 x bare side by side there).
                for k in order:
                    other = emus["after" if k == "before" else "before"]
                    other.proc.send_signal(signal.SIGSTOP)
                    time.sleep(0.3)  # past the re-sync of its own restart
                    c0, t0 = emus[k].cpu_s(), time.monotonic()
                    time.sleep(a.seconds)
                    cpu[k] = (emus[k].cpu_s() - c0) / (time.monotonic() - t0)
                    other.proc.send_signal(signal.SIGCONT)
            bare = bare_step_cpu(a.physics_bench, mjcf, 2000, cpu=on) * 1000  # CPU s per simulated second
            for k in cpu:
                ratio[k].append(cpu[k] / bare)
            if a.paced_floor and not a.host:
                paced = bare_step_cpu(a.physics_bench, mjcf, 2000, paced=True, cpu=on, batch=a.batch) * 1000
                paced_of.append(paced / bare)
                for k in cpu:
                    paced_ratio[k].append(cpu[k] / paced)
                print("window %d: bare mj_step paced %d every %d ms %.1f %% of a core (%.3f x back to back); "
                      "before %.2f, after %.2f x it" % (w + 1, a.batch, a.batch, paced * 100, paced / bare,
                                                      paced_ratio["before"][-1], paced_ratio["after"][-1]))
            if echo:
                echo_ratio.append(echo_cpu[-1] / bare)
                for k in cpu:
                    at_rate[k].append(cpu[k] / (bare + echo_cpu[-1] / echo_trips[-1] * trips[k][-1]))
            print("window %d%s: bare mj_step %.1f %% of a core; before %.1f %% (%.2f x bare), after %.1f %% "
                  "(%.2f x bare)%s" % (w + 1, "" if on is None else " (CPU %d)" % on, bare * 100,
                                       cpu["before"] * 100, ratio["before"][-1],
                                       cpu["after"] * 100, ratio["after"][-1],
                                       "; round trips/s %.0f / %.0f" % (trips["before"][-1], trips["after"][-1])
                                       if a.host else ""))
            sys.stdout.flush()
        print("cost_vs (%s): daemon / bare mj_step, median of %d windows: before %.2f, after %.2f "
              "(after / before %.3f)" % ("full-speed host at 921600" if a.host else "251 servos idle", a.windows,
                                         statistics.median(ratio["before"]), statistics.median(ratio["after"]),
                                         statistics.median(x / y for x, y in zip(ratio["after"], ratio["before"]))))
        if paced_of:
            print("against the bare step paced %d every %d ms (median %.3f x back to back), median of windows: "
                  "before %.2f, after %.2f" % (a.batch, a.batch, statistics.median(paced_of),
                                               statistics.median(paced_ratio["before"]),
                                               statistics.median(paced_ratio["after"])))
        if echo_cpu:
            e = statistics.median(echo_cpu)
            print("paced echo, median %.1f %% of a core, %.2f x bare; bare mj_step + paced echo (%.2f x bare): "
                  "the floor of an emulator serving this host in real time"
                  % (e * 100, statistics.median(echo_ratio), 1 + statistics.median(echo_ratio)))
            print("daemon / the floor, median of windows: per second before %.2f, after %.2f; at the daemon's "
                  "own round-trip rate (bare + the echo's CPU per round trip x the daemon's round trips/s) "
                  "before %.2f, after %.2f" % (
                      statistics.median(r / (1 + x) for r, x in zip(ratio["before"], echo_ratio)),
                      statistics.median(r / (1 + x) for r, x in zip(ratio["after"], echo_ratio)),
                      statistics.median(at_rate["before"]), statistics.median(at_rate["after"])))
            print("CPU per round trip, medians: paced echo %.0f us; before %.0f us, after %.0f us (bare step "
                  "included)" % (statistics.median(c / t for c, t in zip(echo_cpu, echo_trips)) * 1e6,
                                 statistics.median(c / t for c, t in zip(cpus_of["before"], trips["before"])) * 1e6,
                                 statistics.median(c / t for c, t in zip(cpus_of["after"], trips["after"])) * 1e6))
        if shared:
            print("against the paced echo with the bare step paced beside it on its CPU (median %.1f %% of a "
                  "core, the step %.1f %%), median of windows: before %.2f, after %.2f" % (
                      statistics.median(x for x, _ in shared) * 100, statistics.median(y for _, y in shared) * 100,
                      statistics.median(cpus_of["before"][i] / shared[i][0] for i in range(len(shared))),
                      statistics.median(cpus_of["after"][i] / shared[i][0] for i in range(len(shared)))))
        if a.host:
            for k, v in threads.items():
                print_threads(k, v)
            print("driver wake-ups per round trip (physics periods included): before %.2f, after %.2f" % (
                wakes["before"] / trip_count["before"], wakes["after"] / trip_count["after"]))
        for k, e in emus.items():  # since start: dominated by the windows' round trips
            rt = e.get("/v1/bus")["real_time"]
            late = rt["reply_byte_late_us"]
            print("%s: driver wake-ups %d; reply-byte lateness p50 / p90 / p99 %d / %d / %d us; late ticks %d"
                  % (k, rt["wakeups"], late["p50"], late["p90"], late["p99"], rt.get("late_ticks", -1)))  # -1: an older build
    finally:
        for e in emus.values():
            e.stop()
        if echo:
            late = echo.stop()
            if late:
                print("paced echo: write lateness p50 / p90 / p99 %d / %d / %d us" % (late["p50"], late["p90"],
                                                                                   late["p99"]))


if __name__ == "__main__":
    main()
