"""Benchmarks of the lss-emu daemon, each measured beside its baseline in one run.
See docs/benchmarks.md ("Daemon") for what each figure means and the targets."""

import argparse
import json
import os
import re
import select
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

import serial


def pct(values, p):
    s = sorted(values)
    return s[min(len(s) - 1, int(round(p / 100.0 * (len(s) - 1))))]


def read_ready(proc, log_path, timeout_s):
    """The READY line's JSON of a daemon started with stdout=PIPE; raises with its log if it exits first."""
    line = b""
    while not line.endswith(b"\n"):
        r, _, _ = select.select([proc.stdout], [], [], timeout_s)
        if not r:
            raise RuntimeError("no READY")
        b = os.read(proc.stdout.fileno(), 1)
        if not b:
            raise RuntimeError("exited: " + open(log_path).read())
        line += b
    return json.loads(line.decode().split(" ", 1)[1])


class Emu:
    def __init__(self, binary, *args):
        self.dir = tempfile.mkdtemp(prefix="lss-bench-")
        self.pty = os.path.join(self.dir, "tty")
        cmd = [binary, "--pty", self.pty, "--state-dir", os.path.join(self.dir, "state"), "--log-level", "warn"]
        cmd += list(args)
        self.t_exec = time.monotonic()
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=open(os.path.join(self.dir, "log"), "wb"))
        self.ready = read_ready(self.proc, os.path.join(self.dir, "log"), 30)
        self.t_ready = time.monotonic()

    def get(self, path):
        with urllib.request.urlopen(self.ready["control"] + path, timeout=10) as r:
            return json.loads(r.read().decode())

    def cpu_s(self):
        return proc_cpu_s(self.proc.pid)

    def rss_kb(self):
        with open("/proc/%d/status" % self.proc.pid) as f:
            return int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        self.proc.wait(20)
        shutil.rmtree(self.dir, ignore_errors=True)


def open_port(path, baud=115200):
    return serial.Serial(path, baud, timeout=1.0)


def round_trip(port, q=b"#0QD\r"):
    t0 = time.perf_counter()
    port.write(q)
    r = port.read_until(b"\r")
    return time.perf_counter() - t0, r


def wait_answer(port, q=b"#0QID\r"):
    port.timeout = 0.05
    for _ in range(400):
        port.write(q)
        if port.read_until(b"\r").endswith(b"\r"):
            port.timeout = 1.0
            port.reset_input_buffer()
            return
    raise RuntimeError("servo never answered")


class PtyEcho:
    """A plain pty with no lss-emu behind it: a child process answers each line written to
    `.name` with `reply`. This process keeps the slave open until close(), so the child
    never reads EIO while no port is open."""

    def __init__(self, reply):
        master, self._slave = os.openpty()
        self.name = os.ttyname(self._slave)
        self._pid = os.fork()
        if self._pid == 0:
            os.close(self._slave)
            buf = b""
            while True:
                try:
                    b = os.read(master, 256)
                except OSError:  # EIO: the parent closed the slave first
                    b = b""
                if not b:
                    os._exit(0)
                buf += b
                while b"\r" in buf:
                    _, buf = buf.split(b"\r", 1)
                    os.write(master, reply)
        os.close(master)

    def close(self):
        os.close(self._slave)
        os.kill(self._pid, signal.SIGKILL)
        os.waitpid(self._pid, 0)


def echo_baseline(n):
    """Round trips through a plain pty echo answering with a reply of the same size."""
    echo = PtyEcho(b"*0QD1234\r")
    port = serial.Serial(echo.name, 115200, timeout=1.0)
    for _ in range(50):
        round_trip(port)
    rtts = [round_trip(port)[0] for _ in range(n)]
    port.close()
    echo.close()
    return rtts


def _per_thread(pid, name, parse):
    """Sum of parse(text of /proc/PID/task/TID/<name>) over the process's threads (one that ended
    meanwhile counts nothing)."""
    total = 0
    for tid in os.listdir("/proc/%d/task" % pid):
        try:
            with open("/proc/%d/task/%s/%s" % (pid, tid, name)) as f:
                total += parse(f.read())
        except FileNotFoundError:
            pass
    return total


def proc_cpu_s(pid):
    """CPU time of a process's threads, in seconds: the scheduler's nanoseconds on a CPU
    (/proc/PID/task/*/schedstat) where the kernel keeps them; else utime + stime, which a kernel
    with tick accounting samples at its tick (docs/benchmarks.md, "Third round")."""
    if os.path.exists("/proc/%d/schedstat" % pid):
        return _per_thread(pid, "schedstat", lambda text: int(text.split()[0])) * 1e-9
    with open("/proc/%d/stat" % pid) as f:
        parts = f.read().rsplit(")", 1)[1].split()
    return (int(parts[11]) + int(parts[12])) / os.sysconf("SC_CLK_TCK")


def thread_times(pid):
    """Each thread's CPU so far, by its name: {comm: [CPU s (schedstat), context switches]};
    threads of one name are summed. (No user / system split: utime and stime are sampled at the
    kernel's tick, and the same binary read 45 + 47 and 30 + 61 us a round trip in one run.)"""
    out = {}
    for tid in os.listdir("/proc/%d/task" % pid):
        try:
            base = "/proc/%d/task/%s/" % (pid, tid)
            with open(base + "comm") as f:
                name = f.read().strip()
            with open(base + "schedstat") as f:
                run_ns = int(f.read().split()[0])
            with open(base + "status") as f:
                switches = sum(int(x) for x in re.findall(r"ctxt_switches:\s+(\d+)", f.read()))
        except FileNotFoundError:
            continue
        row = out.setdefault(name, [0.0, 0])
        row[0] += run_ns * 1e-9
        row[1] += switches
    return out


def thread_delta(after, before):
    """after - before of two thread_times() readings, thread by thread."""
    return {k: [a - b for a, b in zip(v, before.get(k, [0.0, 0]))] for k, v in after.items()}


def proc_sleeps(pid):
    """Times the process's threads went to sleep (voluntary context switches, summed over threads):
    each one is a wake-up later."""
    return _per_thread(pid, "status",
                       lambda text: int(re.search(r"voluntary_ctxt_switches:\s+(\d+)", text).group(1)))


class PacedEcho:
    """The ideal paced echo (bench/daemon/paced_echo.cpp): the real-timing baseline."""

    def __init__(self, binary, *args):
        self.proc = subprocess.Popen([binary] + [str(a) for a in args], stdout=subprocess.PIPE)
        self.pty = self.proc.stdout.readline().decode().strip()

    def cpu_s(self):
        return proc_cpu_s(self.proc.pid)

    def stop(self):
        """Stops it; returns its own record of how late its writes were: {"p50": .., "p90": .., ...} in us."""
        self.proc.send_signal(signal.SIGTERM)
        out = self.proc.stdout.read().decode()
        self.proc.wait(20)
        m = re.search(r"late_us count=(\d+) p50=(\d+) p90=(\d+) p99=(\d+) max=(\d+)", out)
        if not m:
            return None
        return dict(zip(("count", "p50", "p90", "p99", "max"), (int(x) for x in m.groups())))


BYTE_S = 10.0 / 115200  # 10 bits per byte at 115200
LATENCY_S = 150e-6      # BusConfig::reply_latency_us


def wire_model_s(q, r):
    """The modelled round trip: query and reply bytes on the wire plus the firmware latency."""
    return (len(q) + len(r)) * BYTE_S + LATENCY_S


def added_delays(port, ids, count):
    """Reply time minus the wire model of `count` QD queries."""
    out = []
    for i in range(count):
        q = b"#%dQD\r" % ids[i % len(ids)]
        rtt, r = round_trip(port, q)
        if r.endswith(b"\r"):
            out.append(rtt - wire_model_s(q, r))
        time.sleep(0.002)
    return out


def spread(values):
    return "median %.0f, p90 %.0f, p99 %.0f, max %.0f us" % (
        statistics.median(values) * 1e6, pct(values, 90) * 1e6, pct(values, 99) * 1e6, max(values) * 1e6)


def physics_bench(a):
    path = a.physics_bench or os.path.join(a.build, "bench", "physics", "lss_bench_physics")
    return path if os.path.exists(path) else None


def pin(pid, cpu):
    """Moves every thread of process `pid` to CPU `cpu` (None: leaves them where they are).

    Why: the CPUs of a VM need not be alike. On the 2-core VM of docs/benchmarks.md ("Pinned"),
    a bare mj_step takes 60 us on CPU 0 and 90-97 us on CPU 1, run after run, so a daemon and a
    bare step the scheduler put on different CPUs differ by half for that alone. A ratio means
    something only between two programs on the same CPU. Threads started later inherit the
    affinity of the thread that starts them."""
    if cpu is None:
        return
    for tid in os.listdir("/proc/%d/task" % pid):
        try:
            os.sched_setaffinity(int(tid), {cpu})
        except OSError:  # the thread ended, or a container forbids it: that thread stays unpinned
            pass


def cpu_list(text):
    """--cpus: "0,1" -> [0, 1]; "none" -> [None] (nothing pinned: the scheduler places everything)."""
    if text == "none":
        return [None]
    cpus = [int(c) for c in text.split(",")]
    allowed = os.sched_getaffinity(0)
    for c in cpus:
        if c not in allowed:
            raise SystemExit("--cpus: CPU %d is not one this process may use (%s)" % (c, sorted(allowed)))
    return cpus


def default_cpus():
    """The first two CPUs this process may use, in turn (one window on each), or "none" on one CPU."""
    allowed = sorted(os.sched_getaffinity(0))
    return ",".join(str(c) for c in allowed[:2]) if len(allowed) > 1 else "none"


def other_cpu(cpu):
    """A CPU other than `cpu` for the host loop (None: no preference)."""
    if cpu is None:
        return None
    rest = sorted(os.sched_getaffinity(0) - {cpu})
    return rest[0] if rest else None


def bare_step_start(bench, mjcf, steps, paced=False, cpu=None, worlds=1, batch=1):
    """Starts a bare mj_step run of `mjcf` (lss_bench_physics --bare-mjcf, on CPU `cpu` if given: see
    pin) and returns it; bare_step_result waits for its figure. See bare_step_cpu for the rest."""
    return subprocess.Popen([bench, "--bare-mjcf", mjcf, "--steps", str(steps), "--worlds", str(worlds)] +
                            (["--paced", "--batch", str(batch)] if paced else []),
                            stdout=subprocess.PIPE, preexec_fn=lambda: pin(os.getpid(), cpu),
                            universal_newlines=True)


def bare_step_result(proc, timeout=None):
    """CPU seconds of one step of a run bare_step_start started, once it has ended."""
    out = proc.communicate(timeout=timeout)[0]
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, proc.args, out)
    return float(re.search(r"bare mj_step ([\d.]+) us", out).group(1)) * 1e-6


def bare_step_cpu(bench, mjcf, steps, paced=False, cpu=None, worlds=1, batch=1):
    """CPU seconds of one bare mj_step of `mjcf` (lss_bench_physics --bare-mjcf: its thread's CPU time),
    back to back or, paced, one a millisecond (caches cold between steps, as in the daemon), or
    `batch` of them every `batch` ms; on CPU `cpu` if given (see pin). With worlds > 1: a step of
    one of that many separate copies of the model, stepped in turn (as a daemon's buses are
    separate worlds)."""
    return bare_step_result(bare_step_start(bench, mjcf, steps, paced, cpu, worlds, batch))


def cost_ratio(binary, emu, bench, bus_args, runs, window_s, steps=2000, paced=False, cpus=(None,)):
    """Daemon CPU per simulated second (the running `emu`, idle, real timing: one simulated second a
    second) over a bare mj_step's CPU for one simulated second (1000 steps) of the model the daemon
    writes with --write-mjcf for the same bus options, in `runs` alternating windows; the median ratio.
    Window i pins the daemon and then the bare step to cpus[i % len(cpus)] (see pin; None: unpinned).
    With paced, also against a bare mj_step paced at 1 kHz ("ratios_paced"). None without the physics bench."""
    if not bench:
        return None
    mjcf = os.path.join(emu.dir, "bus.xml")
    subprocess.run([binary, "--pty", emu.pty + ".w", "--write-mjcf", mjcf] + bus_args, check=True)
    daemon, bare, ratios, paced_ratios = [], [], [], []
    for i in range(runs):
        cpu = cpus[i % len(cpus)]
        if cpu is not None:
            pin(emu.proc.pid, cpu)
            time.sleep(0.1)  # its next wake-ups run there
        c0, w0 = emu.cpu_s(), time.monotonic()
        time.sleep(window_s)
        c1, w1 = emu.cpu_s(), time.monotonic()
        d = (c1 - c0) / (w1 - w0)
        b = bare_step_cpu(bench, mjcf, steps, cpu=cpu) * 1000
        daemon.append(d)
        bare.append(b)
        ratios.append(d / b)
        if paced:
            paced_ratios.append(d / (bare_step_cpu(bench, mjcf, 1000, paced=True, cpu=cpu) * 1000))
    return {"daemon": statistics.median(daemon), "bare": statistics.median(bare),
            "ratio": statistics.median(ratios), "ratios": ratios, "ratios_paced": paced_ratios}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--physics-bench", help="lss_bench_physics binary (default: BUILD/bench/physics/)")
    ap.add_argument("--paced-echo", help="lss_bench_paced_echo binary (default: BUILD/bench/daemon/)")
    ap.add_argument("--cpus", default=default_cpus(),
                    help="CPUs the cost windows take in turn, daemon and bare step on the same one (see pin), "
                         "or 'none' (default: %(default)s)")
    a = ap.parse_args()
    cpus = cpu_list(a.cpus)
    binary = os.path.join(a.build, "lss-emu")
    n = 500 if a.quick else 3000

    # 1. Round trip over the pty, fast timing, vs a plain pty echo loop.
    base = echo_baseline(n)
    emu = Emu(binary, "--timing", "fast", "--boot-delay", "0.2")
    ready_s = emu.t_ready - emu.t_exec
    rss6 = emu.rss_kb()
    port = open_port(emu.pty)
    wait_answer(port)
    for _ in range(50):
        round_trip(port)
    fast = [round_trip(port)[0] for _ in range(n)]
    # 3. Round trips per second in fast mode (sequential, one query in flight).
    t0 = time.perf_counter()
    count = 0
    while time.perf_counter() - t0 < (1.0 if a.quick else 3.0):
        round_trip(port)
        count += 1
    rate = count / (time.perf_counter() - t0)
    port.close()
    emu.stop()
    ratio = statistics.median(fast) / statistics.median(base)
    print("daemon: pty round trip (fast) median %.1f us, p99 %.1f us; plain pty echo median %.1f us, p99 %.1f us;"
          " ratio %.2f (target <= 2)" % (statistics.median(fast) * 1e6, pct(fast, 99) * 1e6,
                                          statistics.median(base) * 1e6, pct(base, 99) * 1e6, ratio))
    print("daemon: round trips/s (fast, one in flight): %.0f" % rate)
    print("daemon: exec -> READY %.0f ms (6 servos, MuJoCo); RSS %.1f MiB" % (ready_s * 1e3, rss6 / 1024.0))

    # 2. Added delay in real timing with 251 servos and physics running, in blocks alternating with
    #    the ideal paced echo (same client, same machine, same moments), and as the daemon timed it.
    emu = Emu(binary, "--servos", "0-250", "--boot-delay", "0.3", "--control", "127.0.0.1:0")
    ready251 = emu.t_ready - emu.t_exec
    rss251 = emu.rss_kb()
    port = open_port(emu.pty)
    wait_answer(port, b"#250QID\r")
    echo_bin = a.paced_echo or os.path.join(a.build, "bench", "daemon", "lss_bench_paced_echo")
    echo = PacedEcho(echo_bin) if os.path.exists(echo_bin) else None
    echo_port = open_port(echo.pty) if echo else None
    time.sleep(0.5)
    ids = list(range(251))
    added, ideal = [], []
    blocks = 6
    for b in range(blocks):
        if echo_port:
            ideal += added_delays(echo_port, ids, n // 2 // blocks)
        added += added_delays(port, ids, n // 2 // blocks)
    rt = emu.get("/v1/bus").get("real_time")  # absent in builds before it existed (A/B runs)
    echo_late = None
    if echo:
        echo_port.close()
        echo_late = echo.stop()
    # 4. CPU with 251 servos idle (physics running, nobody talking) against a bare mj_step of the
    #    very model the daemon generated (--write-mjcf), in alternating windows (see cost_ratio).
    cost = cost_ratio(binary, emu, physics_bench(a), ["--servos", "0-250"], 6 if len(cpus) > 1 else 5,
                      1.0 if a.quick else 2.0, paced=True, cpus=cpus)
    port.close()
    emu.stop()
    print("daemon: real timing, 251 servos + MuJoCo, reply time - wire model (query + reply bytes at 10 bits/byte,"
          " 150 us firmware latency), %d queries:" % len(added))
    print("daemon:   lss-emu           %s" % spread(added))
    if ideal:
        print("daemon:   ideal paced echo  %s   (bench/daemon/paced_echo.cpp: the machine's and the client's share)"
              % spread(ideal))
        print("daemon:   lss-emu - ideal   median %+.0f, p90 %+.0f, p99 %+.0f us" % (
            (statistics.median(added) - statistics.median(ideal)) * 1e6,
            (pct(added, 90) - pct(ideal, 90)) * 1e6, (pct(added, 99) - pct(ideal, 99)) * 1e6))
    else:
        print("daemon:   (bench/daemon not built: no ideal paced echo baseline)")
    if rt:
        late = rt["reply_byte_late_us"]
        print("daemon:   each reply byte as lss-emu timed it (GET /v1/bus real_time, %d bytes since start): written"
              " after its wire time by median %d, p90 %d, p99 %d, max %d us; %d re-sync(s)" % (
                  rt["reply_bytes"], late["p50"], late["p90"], late["p99"], late["max"], rt["resyncs"]))
        if echo_late:
            print("daemon:   each reply byte as the ideal paced echo timed it (%d bytes): median %d, p90 %d, p99 %d,"
                  " max %d us" % (echo_late["count"], echo_late["p50"], echo_late["p90"], echo_late["p99"],
                                  echo_late["max"]))
            print("daemon:   lss-emu's own share (lss-emu - ideal, per byte): median %+d, p90 %+d, p99 %+d us"
                  " (targets: median <= 100, p99 <= 500)" % (
                      late["p50"] - echo_late["p50"], late["p90"] - echo_late["p90"],
                      late["p99"] - echo_late["p99"]))
    print("daemon: 251 servos idle: exec -> READY %.0f ms; RSS %.1f MiB" % (ready251 * 1e3, rss251 / 1024.0))
    if cost:
        print("daemon: 251 servos idle: %.1f %% of one core; bare mj_step of its --write-mjcf model at 1 kHz: %.1f %%;"
              " daemon/bare median %.2f of %d alternating windows [%s] (target <= 1.10; CPUs %s in turn)" % (
                  cost["daemon"] * 100, cost["bare"] * 100, cost["ratio"], len(cost["ratios"]),
                  ", ".join("%.2f" % r for r in cost["ratios"]), a.cpus))
        print("daemon:   against a bare mj_step paced at 1 kHz (cold caches, as the daemon's): daemon/bare median %.2f"
              " [%s]" % (statistics.median(cost["ratios_paced"]), ", ".join("%.2f" % r for r in cost["ratios_paced"])))
    else:
        print("daemon: (bench/physics not built: no bare MuJoCo figure)")
    # The same bus in virtual time, in one process (bench/daemon/bus_cost.cpp): lss-emu's own logic
    # against mj_step with no wall clock; the gap to the ratio above is what serving real time costs.
    bus_cost = os.path.join(a.build, "bench", "daemon", "lss_bench_bus_cost")
    if os.path.exists(bus_cost):
        for extra in ([], ["--host", "--inline"], ["--host"]):
            out = subprocess.run([bus_cost] + extra, stdout=subprocess.PIPE, universal_newlines=True,
                                 check=True).stdout.strip()
            print("daemon:   " + out)

    # 5. A query right after a configuration command (an EEPROM file write) against one right after
    #    the same command in session only: the write must not delay the wire.
    emu = Emu(binary, "--boot-delay", "0.3")
    port = open_port(emu.pty)
    wait_answer(port)
    rounds = 100 if a.quick else 300
    after = {}
    for name, fmt in (("LED (session)", b"#0LED%d\r"), ("CLED (EEPROM write)", b"#0CLED%d\r")):
        delays = []
        for i in range(rounds):
            q = fmt % (i % 8) + b"#0QD\r"
            rtt, r = round_trip(port, q)
            if r.endswith(b"\r"):
                delays.append(rtt - wire_model_s(q, r))
            time.sleep(0.005)
        after[name] = delays
    port.close()
    emu.stop()
    s_med, e_med = (statistics.median(after[k]) for k in ("LED (session)", "CLED (EEPROM write)"))
    print("daemon: #0QD right after #0LED: median %.0f us; right after #0CLED (EEPROM file write): median %.0f us;"
          " difference %+.0f us (an EEPROM write must not hold the wire)" % (s_med * 1e6, e_med * 1e6,
                                                                             (e_med - s_med) * 1e6))


if __name__ == "__main__":
    sys.exit(main())
