"""The sniffer, the trace and the metrics of a real daemon (docs/observability.md):
--sniff and --trace files parsed after a run driven through the pty (a query,
a fault, a collision), `lss-emu sniff` on the file, GET /metrics checked by a
strict parser of the Prometheus text format 0.0.4, GET /v1/sniff streaming,
scripts/plot-trace.py drawing a PNG, and bad values exiting 2."""

import csv
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import unittest
import urllib.request

sys.dont_write_bytecode = True
from lss_harness import Daemon, binary, query, run_cli, wait_answering  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
TRACE_COLUMNS = ("t_us,bus,id,status,position_ddeg,target_ddeg,velocity_ddeg_s,duty_pct,current_ma,voltage_mv,"
                 "winding_dc,case_dc,safe_reason").split(",")

NAME = r"[a-zA-Z_:][a-zA-Z0-9_:]*"
LABEL = r'[a-zA-Z_][a-zA-Z0-9_]*="(?:[^"\\\n]|\\\\|\\"|\\n)*"'
SAMPLE = re.compile(r"^(%s)(\{(?:%s)(?:,(?:%s))*\})? ([^ ]+)( -?[0-9]+)?$" % (NAME, LABEL, LABEL))
VALUE = re.compile(r"^(?:[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|[+-]Inf|NaN)$")


def parse_prometheus(text):
    """Strict reader of the text format 0.0.4: returns {family: (type, [(name, labels, value)])}.
    Fails on any line that is not a HELP, a TYPE or a sample, on a TYPE after a family's samples,
    on a sample outside its family, on a family given twice, and on a histogram whose buckets
    are not cumulative or lack +Inf, _sum and _count."""
    assert text.endswith("\n"), "the text must end with a line feed"
    families, current = {}, None
    for n, line in enumerate(text.split("\n")[:-1], 1):
        where = "line %d: %r" % (n, line)
        if line.startswith("# HELP "):
            name = line.split(" ", 3)[2]
            assert re.fullmatch(NAME, name), where
            assert name not in families, "family twice, " + where
            families[name] = [None, []]
            current = name
        elif line.startswith("# TYPE "):
            parts = line.split(" ")
            assert len(parts) == 4 and parts[2] == current, where
            assert parts[3] in ("counter", "gauge", "histogram", "summary", "untyped"), where
            assert not families[current][1], "TYPE after samples, " + where
            families[current][0] = parts[3]
        elif line.startswith("#") or line == "":
            raise AssertionError("unexpected comment or blank, " + where)
        else:
            m = SAMPLE.match(line)
            assert m, "not a sample, " + where
            name, labels, value = m.group(1), m.group(2) or "", m.group(3)
            assert VALUE.match(value), "bad value, " + where
            kind = families[current][0]
            allowed = [current] + ([current + s for s in ("_bucket", "_sum", "_count")] if kind == "histogram" else [])
            assert name in allowed, "sample outside its family %s, %s" % (current, where)
            pairs = dict(re.findall(r'([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\.)*)"', labels))
            families[current][1].append((name, pairs, float(value)))
    for fam, (kind, samples) in families.items():
        assert kind is not None, "no TYPE for " + fam
        if kind == "histogram":
            buckets = [(s[1]["le"], s[2]) for s in samples if s[0] == fam + "_bucket"]
            assert buckets and buckets[-1][0] == "+Inf", fam
            counts = [c for _, c in buckets]
            assert counts == sorted(counts), "buckets not cumulative in " + fam
            count = [s[2] for s in samples if s[0] == fam + "_count"]
            assert count == [counts[-1]], fam
            assert [s for s in samples if s[0] == fam + "_sum"], fam
    return families


def value(families, family, **labels):
    for name, l, v in families[family][1]:
        if name == family and all(l.get(k) == str(x) for k, x in labels.items()):
            return v
    raise AssertionError("no %s%s" % (family, labels))


def http_get(url, timeout=5.0):
    with urllib.request.urlopen(url, timeout=timeout) as r:
        return r.status, r.headers.get("Content-Type"), r.read().decode()


class ObserveTest(unittest.TestCase):
    def test_sniff_and_trace_files_of_a_run(self):
        work = tempfile.mkdtemp(prefix="lss-e2e-observe-")
        self.addCleanup(shutil.rmtree, work, True)
        sniff = os.path.join(work, "s.jsonl")
        trace = os.path.join(work, "t.csv")
        d = Daemon("--servos", "1-2", "--control", "127.0.0.1:0", "--sniff", sniff, "--trace", trace,
                   "--trace-rate", "50", workdir=work)
        with d:
            url = d.ready["control"]
            port = d.open_pty()
            wait_answering(port, 1)
            self.assertEqual(query(port, "#1QD"), "*1QD0")
            port.write(b"#2D300\r")
            port.write(b"#254QID\r")  # both servos answer at once: a collision
            port.read(64)
            req = urllib.request.Request(url + "/v1/faults", method="POST",
                                         data=json.dumps({"kind": "drop_reply", "servo": 1}).encode(),
                                         headers={"Content-Type": "application/json"})
            fid = json.loads(urllib.request.urlopen(req, timeout=5).read())["id"]
            self.assertIsNone(query(port, "#1QD", timeout=0.1))
            _, ctype, text = http_get(url + "/metrics")
            self.assertEqual(ctype, "text/plain; version=0.0.4; charset=utf-8")
            fam = parse_prometheus(text)
            self.assertGreaterEqual(value(fam, "lss_bus_collisions_total", bus="bus0"), 1)
            self.assertEqual(value(fam, "lss_bus_faults_active", bus="bus0"), 1)
            self.assertEqual(value(fam, "lss_servo_powered", bus="bus0", id=2), 1)
            self.assertGreater(value(fam, "lss_servo_voltage_mv", bus="bus0", id=1), 5000)
            ticks = value(fam, "lss_bus_physics_ticks_total", bus="bus0")
            self.assertGreater(ticks, 100)  # well over 0.1 s of 1 ms periods have run
            self.assertLessEqual(value(fam, "lss_physics_late_ticks_total", bus="bus0"), ticks)
            for f in ("lss_servo_status", "lss_servo_position_ddeg", "lss_servo_current_ma",
                      "lss_servo_temperature_dc", "lss_servo_safe_reason", "lss_bus_garbage_bytes_total",
                      "lss_reply_byte_lateness_us", "lss_physics_resyncs_total",
                      "lss_physics_late_ticks_total"):
                self.assertIn(f, fam)
            port.close()
            self.assertEqual(d.stop(), 0)

        with open(sniff) as f:
            lines = [json.loads(l) for l in f]
        for l in lines:
            self.assertTrue(re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{6}Z", l["wall"]), l)
            self.assertEqual(l["bus"], "bus0")
        boots = [l for l in lines if l.get("event") == "boot"]
        self.assertEqual(sorted(b["id"] for b in boots), [1, 2])
        hosts = [l for l in lines if l.get("dir") == "host"]
        self.assertIn({"id": 1, "cmd": "QD", "value": None, "raw": "#1QD\r"},
                      [{k: h[k] for k in ("id", "cmd", "value", "raw")} for h in hosts])
        self.assertIn({"id": 2, "cmd": "D", "value": 300, "raw": "#2D300\r"},
                      [{k: h[k] for k in ("id", "cmd", "value", "raw")} for h in hosts])
        reply = next(l for l in lines if l.get("dir") == "servo" and l["raw"] == "*1QD0\r")
        self.assertEqual((reply["id"], reply["cmd"], reply["value"]), (1, "QD", 0))
        query_end = next(h["t_us"] for h in hosts if h["raw"] == "#1QD\r")
        self.assertEqual(reply["latency_us"], reply["t_us"] - query_end)
        self.assertTrue(100 <= reply["latency_us"] <= 1000, reply)
        self.assertTrue(any(l.get("event") == "fault_added" and l["fault"] == fid for l in lines))
        dropped = [l for l in lines if l.get("event") == "fault" and l["fault"] == fid]
        self.assertEqual([(x["kind"], x["id"], x["raw"]) for x in dropped][:1], [("drop_reply", 1, "*1QD0\r")])
        collisions = [l for l in lines if l.get("event") == "collision"]
        self.assertTrue(collisions and collisions[0]["ids"] == [1, 2], collisions)

        # lss-emu sniff prints the same lines as text.
        p = subprocess.run([binary(), "sniff", sniff], stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=10)
        self.assertEqual(p.returncode, 0, p.stderr)
        text = p.stdout.decode().splitlines()
        self.assertEqual(len(text), len(lines))
        self.assertTrue(any(re.fullmatch(r" +\d+\.\d{6} bus0 host→  #1QD", t) for t in text), text[:5])
        self.assertTrue(any(re.fullmatch(r" +\d+\.\d{6} bus0 ←1     \*1QD0 \(\+\d+ us\)", t) for t in text), text[:5])

        with open(trace, newline="") as f:
            rows = list(csv.reader(f))
        self.assertEqual(rows[0], TRACE_COLUMNS)
        body = rows[1:]
        self.assertGreater(len(body), 20)
        times = sorted({int(r[0]) for r in body})
        for t in times[:-1]:  # one row per servo per sample (the last sample may be cut by the stop)
            self.assertEqual(sorted(r[2] for r in body if int(r[0]) == t), ["1", "2"])
        steps = {b - a for a, b in zip(times, times[1:])}
        self.assertEqual(steps, {20000}, "50 Hz in virtual time")
        moved = [r for r in body if r[2] == "2" and r[5] == "300"]
        self.assertTrue(moved, "servo 2's target shows after #2D300")

        # The plot: one PNG per servo.
        out = os.path.join(work, "plots")
        p = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "scripts", "plot-trace.py"), trace, "--out", out,
                            "--servos", "2", "--sniff", sniff], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           timeout=120)
        self.assertEqual(p.returncode, 0, p.stderr.decode())
        png = os.path.join(out, "trace-bus0-2.png")
        self.assertEqual(os.listdir(out), ["trace-bus0-2.png"])
        with open(png, "rb") as f:
            data = f.read()
        self.assertEqual(data[:8], b"\x89PNG\r\n\x1a\n")
        self.assertEqual(data[12:16], b"IHDR")
        w, h = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
        self.assertTrue(400 <= w <= 2000 and 400 <= h <= 2000, (w, h))
        self.assertTrue(10_000 < len(data) < 1_000_000, len(data))

    def test_live_sniff_stream_and_a_listener_that_leaves(self):
        with Daemon("--servos", "3", "--control", "127.0.0.1:0", "--physics", "kinematic") as d:
            host, port_s = d.ready["control"][len("http://"):].rsplit(":", 1)
            streams = []
            for _ in range(2):
                s = socket.create_connection((host, int(port_s)), timeout=5)
                s.sendall(b"GET /v1/sniff HTTP/1.1\r\nHost: x\r\n\r\n")
                streams.append(s)
            heads = [s.recv(4096) for s in streams]
            for h in heads:
                self.assertIn(b"200 OK", h)
                self.assertIn(b"Transfer-Encoding: chunked", h)
            port = d.open_pty()
            wait_answering(port, 3)
            streams[1].close()  # one listener leaves; the other keeps hearing
            self.assertEqual(query(port, "#3QV"), query(port, "#3QV"))
            got = b""
            while got.count(b'"dir": "servo"') < 2:
                got += streams[0].recv(65536)
            self.assertIn(b'"raw": "#3QV\\r"', got)
            streams[0].close()
            self.assertEqual(query(port, "#3QID"), "*3QID3")
            port.close()
            self.assertEqual(d.stop(), 0)
            self.assertIn("sniff stream closed", d.log())

    def test_bad_values_exit_2_naming_the_option(self):
        for args, named in ((["--trace-rate", "0"], "--trace-rate = 0"),
                            (["--trace-rate", "fast"], "--trace-rate = fast"),
                            (["--sniff-format", "xml"], "--sniff-format = xml"),
                            (["--sniff", "/nonexistent-dir/s.jsonl", "--pty", "none", "--tcp", "127.0.0.1:0"],
                             "--sniff = /nonexistent-dir/s.jsonl"),
                            (["--trace", "/nonexistent-dir/t.csv", "--pty", "none", "--tcp", "127.0.0.1:0"],
                             "--trace = /nonexistent-dir/t.csv")):
            status, out, err = run_cli(*args)
            self.assertEqual(status, 2, (args, err))
            self.assertEqual(len(err.strip().splitlines()), 1, err)
            self.assertIn(named, err)
        status, out, err = run_cli("sniff", "/nonexistent-dir/s.jsonl")
        self.assertEqual(status, 2)
        self.assertIn("/nonexistent-dir/s.jsonl", err)


if __name__ == "__main__":
    unittest.main()
