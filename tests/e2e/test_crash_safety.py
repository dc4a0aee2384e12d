"""Crash safety of the EEPROM files (issue 14): the daemon is killed with
SIGKILL at random moments during bursts of configuration writes, hundreds of
times on the same state directory, and restarted each time. Every restart
starts; every EEPROM file is a whole image the servo saved (the old or the
new one), never corrupt, and no temporary file survives a restart; a value
acknowledged by a later query is never lost once its write had time to
complete.

"Had time" is HAD_TIME_S after the acknowledging reply. The EEPROM writer
thread (emulator/daemon/write_behind_store.*) starts on a save at once, with
no deliberate delay; a write is a temporary file, fsync, rename over the old
file, fsync of the directory (emulator/servo/eeprom_store.cpp): milliseconds.
HAD_TIME_S leaves a loaded machine a wide margin. Most kills come within
60 ms of the burst's start, before any write can have had that time; every
LATE_EVERY-th cycle's kill comes later than HAD_TIME_S, so the writes
acknowledged early in its burst must survive it (the test counts them, and
fails if no cycle had one)."""

import glob
import json
import os
import random
import signal
import socket
import tempfile
import threading
import time
import unittest

from lss_harness import Daemon, query

CYCLES = int(os.environ.get("LSS_CRASH_CYCLES", "150"))
HAD_TIME_S = 0.25
LATE_EVERY = 6  # one cycle in this many is killed HAD_TIME_S + 50..150 ms into its burst
SERVOS = (0, 1, 2)
ARGS = ("--timing", "fast", "--physics", "kinematic", "--servos", "0-2", "--log-level", "warn")


def files_of(state):
    return sorted(glob.glob(os.path.join(state, "**", "*"), recursive=True))


class CrashSafety(unittest.TestCase):
    def check_files(self, state, written, cycle):
        """Every servo file parses and holds an origin some write (or the factory) gave it."""
        for path in files_of(state):
            if os.path.isdir(path):
                continue
            name = os.path.basename(path)
            if name.endswith(".json.tmp"):
                continue  # a write the kill interrupted: removed at the next start (checked there)
            self.assertRegex(name, r"^servo-\d+\.json$", "cycle %d: unexpected file %s" % (cycle, path))
            with open(path) as f:
                doc = json.load(f)  # a torn file fails here
            self.assertEqual(doc["format"], "lss-emu-eeprom", path)
            origin = doc["values"].get("origin_ddeg", 0)
            self.assertIn(origin, written, "cycle %d: %s holds origin %d, never written" % (cycle, path, origin))

    def test_sigkill_during_config_writes(self):
        rng = random.Random(14)
        t_start = time.monotonic()
        with tempfile.TemporaryDirectory(prefix="lss-crash-") as work:
            state = os.path.join(work, "state")
            os.makedirs(os.path.join(work, "run"))
            # Per servo: every origin ever written, and the history (value, acked_at).
            written = {s: {0} for s in SERVOS}
            history = {s: [] for s in SERVOS}
            durable = {s: 0 for s in SERVOS}  # last value acked HAD_TIME_S before a kill (factory 0)
            durable_checks = 0  # values acked in a burst that had time before its kill, checked after it
            running = []  # the cycle's daemon: killed if a check fails before the cycle kills it
            try:
                for cycle in range(CYCLES):
                    d = Daemon(*ARGS, boot_delay=0, pty=False, state_dir=state, workdir=os.path.join(work, "run"))
                    running[:] = [d]
                    d.start()  # raises when a restart does not start
                    if cycle:
                        self.assertFalse([p for p in files_of(state) if p.endswith(".tmp")],
                                         "cycle %d: a temporary file survived the restart" % cycle)
                    s = d.connect_tcp(timeout=1.0)
                    # What survived the last kill: the durable value or one written after it.
                    for sid in SERVOS:
                        got = query(s, "#%dQO" % sid, timeout=1.0)
                        self.assertIsNotNone(got, "cycle %d: servo %d silent after restart" % (cycle, sid))
                        value = int(got[len("*%dQO" % sid):])
                        later = [v for v, _ in history[sid][self.index_of(history[sid], durable[sid]):]]
                        self.assertIn(value, [durable[sid]] + later,
                                      "cycle %d: servo %d has origin %d; %d was acknowledged and had time"
                                      % (cycle, sid, value, durable[sid]))
                        history[sid] = [(value, 0.0)]
                        durable[sid] = value
                    # A burst of writes, each acknowledged by a query; SIGKILL at a random moment.
                    late = cycle % LATE_EVERY == LATE_EVERY - 1
                    kill_at = time.monotonic() + (rng.uniform(HAD_TIME_S + 0.05, HAD_TIME_S + 0.15) if late
                                                  else rng.uniform(0.0, 0.06))
                    killed = threading.Event()

                    def kill(d=d, killed=killed):
                        d.proc.send_signal(signal.SIGKILL)
                        killed.set()
                    killer = threading.Timer(max(0.0, kill_at - time.monotonic()), kill)
                    killer.start()
                    try:
                        while True:
                            sid = rng.choice(SERVOS)
                            value = rng.randrange(-1800, 1800)
                            written[sid].add(value)
                            history[sid].append((value, None))
                            s.sendall(b"#%dCO%d\r" % (sid, value))
                            got = query(s, "#%dQO" % sid, timeout=0.5)
                            if got != "*%dQO%d" % (sid, value):
                                break
                            history[sid][-1] = (value, time.monotonic())
                            if rng.random() < 0.1:
                                # Let some writes become durable before the kill; once it came, the
                                # cycle is over (nothing is waited for after it).
                                killed.wait(HAD_TIME_S + 0.02)
                    except OSError:
                        pass
                    killer.join()
                    d.proc.wait(5)
                    killed_at = kill_at
                    s.close()
                    d.kill()
                    d._stderr.close()
                    for sid in SERVOS:
                        for k, (value, acked) in enumerate(history[sid]):
                            if acked is not None and acked + HAD_TIME_S <= killed_at:
                                durable[sid] = value
                                durable_checks += k > 0  # written in this burst (entry 0 is what the restart read)
                    self.check_files(state, set().union(*written.values()), cycle)
            finally:
                for d in running:
                    d.kill()
            elapsed = time.monotonic() - t_start
            print("crash safety: %d SIGKILL cycles in %.1f s; %d acknowledged writes had time before their kill "
                  "and were checked after it" % (CYCLES, elapsed, durable_checks))
            self.assertGreater(durable_checks, 0, "no write had time before a kill: the durability check never ran")

    @staticmethod
    def index_of(history, value):
        for i in range(len(history) - 1, -1, -1):
            if history[i][0] == value:
                return i
        return 0


if __name__ == "__main__":
    unittest.main()
