"""Regression guard (CTest perf_daemon_cost, label "perf"): a short version of the daemon bench's
cost figure. An idle daemon with 251 servos and MuJoCo, its CPU per simulated second against a
bare mj_step of the model it writes with --write-mjcf (bench_daemon.cost_ratio), the least of a
few alternating windows (noise only ever adds CPU). Fails when that ratio exceeds the limit in
perf_guard.json (the figure CI reads plus a loaded machine's spread): the real targets stay in the
bench (docs/benchmarks.md). Then the idle bus in virtual time (lss_bench_bus_cost: no wall clock,
so steady), failing above the idle target (1.10 x bare) plus the margin recorded in
perf_guard.json.
  /usr/bin/python3 bench/daemon/perf_guard.py --build BUILD"""

import argparse
import json
import os
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_daemon  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    a = ap.parse_args()
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "perf_guard.json")) as f:
        guard = json.load(f)
    recorded = guard["daemon_over_bare_251_idle"]
    bench = os.path.join(a.build, "bench", "physics", "lss_bench_physics")
    binary = os.path.join(a.build, "lss-emu")
    emu = bench_daemon.Emu(binary, "--servos", "0-250", "--boot-delay", "0.3")
    try:
        time.sleep(0.7)  # past the boot silence: every servo holding, as in the bench
        # Each window on one CPU, the daemon and the bare step together (bench_daemon.pin).
        cpus = bench_daemon.cpu_list(bench_daemon.default_cpus())
        cost = bench_daemon.cost_ratio(binary, emu, bench, ["--servos", "0-250"], 3, 1.0, steps=1000, cpus=cpus)
    finally:
        emu.stop()
    if cost is None:
        print("perf guard: %s not built" % bench)
        return 1
    best = min(cost["ratios"])
    limit = guard["daemon_over_bare_251_idle_fails_above"]
    print("perf guard: daemon/bare (251 servos idle) windows [%s], least %.2f; recorded %.2f, fails above %.2f" % (
        ", ".join("%.2f" % r for r in cost["ratios"]), best, recorded, limit))
    ok = best <= limit
    # lss-emu's own logic in virtual time (no wall clock, steady to a few %): the idle target
    # (<= 1.10 x bare mj_step of the written model) with the margin in perf_guard.json.
    bus_cost = os.path.join(a.build, "bench", "daemon", "lss_bench_bus_cost")
    if os.path.exists(bus_cost):
        cpu = bench_daemon.cpu_list(bench_daemon.default_cpus())[0]
        out = subprocess.run([bus_cost, "--rounds", "5", "--ticks", "300"], stdout=subprocess.PIPE,
                             universal_newlines=True, timeout=60, check=True,
                             preexec_fn=(lambda: os.sched_setaffinity(0, {cpu})) if cpu is not None else None).stdout
        ratio = float(re.search(r"ratio ([0-9.]+)", out).group(1))
        vlimit = guard["bus_cost_idle_virtual_fails_above"]
        print("perf guard: in virtual time, idle tick / bare mj_step %.3f (target %.2f), fails above %.2f" % (
            ratio, guard["bus_cost_idle_virtual_target"], vlimit))
        ok = ok and ratio <= vlimit
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
