"""Does trace sampling delay reply bytes? Two daemons of the same build, 251 servos at 921600,
one with --trace FILE --trace-rate 100 and one without, are driven in turn by a full-speed host
loop (#<id>QD to every ID, each as soon as the reply arrived) in alternating windows of one run;
each reports the lateness of its reply bytes (GET /v1/bus real_time.reply_byte_late_us: how much
later than its virtual time each byte reached the pty). Prints both and their difference.

    /usr/bin/python3 bench/daemon/trace_lateness.py --build BUILD [--windows 6] [--seconds 3]
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_daemon import Emu  # noqa: E402
from cost_vs import BUS, booted, host_window  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--windows", type=int, default=6)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--rate", default="100")
    a = ap.parse_args()
    binary = os.path.join(a.build, "lss-emu")
    emus = {"no trace": Emu(binary, *BUS)}
    trace = os.path.join(emus["no trace"].dir, "trace.csv")
    emus["trace %s Hz" % a.rate] = Emu(binary, *BUS, "--trace", trace, "--trace-rate", a.rate)
    try:
        ports = {k: booted(e) for k, e in emus.items()}
        start = {k: e.get("/v1/bus")["real_time"] for k, e in emus.items()}
        trips = {k: 0.0 for k in emus}
        for w in range(a.windows):
            order = list(emus) if w % 2 == 0 else list(reversed(list(emus)))
            for k in order:
                trips[k] += host_window(emus[k], ports[k], a.seconds)[1] * a.seconds
        rows = {}
        for k, e in emus.items():
            rt = e.get("/v1/bus")["real_time"]
            rows[k] = rt["reply_byte_late_us"]
            print("%-13s reply bytes %7d, round trips %6d: lateness p50 %4d us, p90 %4d, p99 %4d, max %5d; "
                  "late ticks %d" % (k, rt["reply_bytes"] - start[k]["reply_bytes"], trips[k], rows[k]["p50"],
                                     rows[k]["p90"], rows[k]["p99"], rows[k]["max"], rt["late_ticks"]))
        a_, b_ = rows.values()
        print("trace_lateness: p99 with trace - without: %+d us (p50 %+d, p90 %+d)" %
              (b_["p99"] - a_["p99"], b_["p50"] - a_["p50"], b_["p90"] - a_["p90"]))
        if os.path.exists(trace):
            print("trace file: %.1f MB" % (os.path.getsize(trace) / 1e6))
    finally:
        for e in emus.values():
            e.stop()


if __name__ == "__main__":
    main()
