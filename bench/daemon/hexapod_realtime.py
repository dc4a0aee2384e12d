"""Does the hexapod (models/hexapod.toml: 18 servos at 921600, a free torso, foot contacts) run in
real time on one core? Starts the daemon pinned to one CPU, runs examples/hexapod/walker.py on
another (stand up, hold, walk, stop: the host reading every period with broadcast slots at 60 Hz)
and reads, from the daemon itself over that run:
- the physics step's cost: CPU time of the lss-physics thread (the MuJoCo step of every period
  while the host talks) per physics period, against the 1 ms budget;
- the whole daemon's CPU time per period (both threads: bus, firmware, control law, step);
- GET /v1/bus: physics periods run and late_ticks (periods run more than 1 ms after their due
  time), max_lag_us, resyncs, reply_byte_late_us;
- the walker's own count of periods whose state read was incomplete.
docs/benchmarks.md ("The hexapod in real time") has the figures.
    /usr/bin/python3 bench/daemon/hexapod_realtime.py --build build [--walk-s 20] [--cpu 0] [--rt 10]"""

import argparse
import json
import os
import re
import subprocess
import sys

import bench_daemon as bd

TOP = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def thread_cpu_s(pid, name):
    """CPU seconds of the threads of `pid` called `name` (/proc/PID/task/*/comm), from schedstat."""
    total = 0.0
    for tid in os.listdir("/proc/%d/task" % pid):
        try:
            with open("/proc/%d/task/%s/comm" % (pid, tid)) as f:
                if f.read().strip() != name:
                    continue
            with open("/proc/%d/task/%s/schedstat" % (pid, tid)) as f:
                total += int(f.read().split()[0]) * 1e-9
        except FileNotFoundError:
            pass
    return total


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(TOP, "build"))
    ap.add_argument("--walk-s", type=float, default=20.0)
    ap.add_argument("--cpu", type=int, default=None, help="the CPU the daemon is pinned to (default: the first allowed)")
    ap.add_argument("--rt", type=int, default=0, metavar="PRIO",
                    help="run the daemon's threads at SCHED_FIFO priority PRIO (root or CAP_SYS_NICE; 0: normal)")
    a = ap.parse_args()
    allowed = sorted(os.sched_getaffinity(0))
    cpu = a.cpu if a.cpu is not None else allowed[0]
    emu = bd.Emu(os.path.join(a.build, "lss-emu"), "--config", os.path.join(TOP, "models", "hexapod.toml"),
                 "--mjcf", os.path.join(TOP, "models", "hexapod.xml"), "--control", "127.0.0.1:0",
                 "--boot-delay", "0.3")
    try:
        bd.pin(emu.proc.pid, cpu)
        if a.rt:
            for tid in os.listdir("/proc/%d/task" % emu.proc.pid):
                os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(a.rt))
        before = emu.get("/v1/bus")
        cpu0, phys0 = emu.cpu_s(), thread_cpu_s(emu.proc.pid, "lss-physics")
        walker = [sys.executable, os.path.join(TOP, "examples", "hexapod", "walker.py"), emu.pty,
                  "--walk-s", str(a.walk_s)]
        out = subprocess.run(walker, stdout=subprocess.PIPE, universal_newlines=True, check=True,
                             preexec_fn=lambda: bd.pin(os.getpid(), bd.other_cpu(cpu))).stdout
        summary = json.loads(re.search(r"^summary (.*)$", out, re.M).group(1))
        after = emu.get("/v1/bus")
        cpu1, phys1 = emu.cpu_s(), thread_cpu_s(emu.proc.pid, "lss-physics")
        servos = emu.get("/v1/servos")
    finally:
        emu.stop()
    ticks = after["counters"]["physics_ticks"] - before["counters"]["physics_ticks"]
    late = after["real_time"]["late_ticks"] - before["real_time"]["late_ticks"]
    rt = after["real_time"]
    print("hexapod, 18 servos at 921600, daemon pinned to CPU %d%s, walker on CPU %s"
          % (cpu, " at SCHED_FIFO %d" % a.rt if a.rt else "", bd.other_cpu(cpu)))
    print("  run: %d physics periods (%.1f s), walker: %d periods, %d incomplete state reads, %d late"
          % (ticks, ticks / 1000.0, summary["periods"], summary["incomplete_periods"], summary["late_periods"]))
    print("  physics step (lss-physics thread): %.1f us CPU per period = %.1f %% of the 1 ms budget"
          % ((phys1 - phys0) / ticks * 1e6, (phys1 - phys0) / ticks * 1e5))
    print("  whole daemon: %.1f us CPU per period = %.1f %% of one core"
          % ((cpu1 - cpu0) / ticks * 1e6, (cpu1 - cpu0) / ticks * 1e5))
    collisions = after["counters"]["collisions"] - before["counters"]["collisions"]
    print("  late_ticks %d of %d, max_lag_us %d, resyncs %d, collisions %d, reply_byte_late_us p50 %s p99 %s max %s"
          % (late, ticks, rt["max_lag_us"], rt["resyncs"], collisions, rt["reply_byte_late_us"]["p50"],
             rt["reply_byte_late_us"]["p99"], rt["reply_byte_late_us"]["max"]))
    print("  safe mode: %s; max QC read %d mA; standing femur QC %.0f mA"
          % ([s["id"] for s in servos if s["status"] == 10] or "none", summary["max_current_ma"],
             summary["stand_femur_ma"] or 0))
    return 0 if late == 0 and summary["incomplete_periods"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
