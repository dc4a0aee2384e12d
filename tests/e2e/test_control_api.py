#!/usr/bin/python3
"""End to end: the control API of a real lss-emu (HTTP on the READY line's
control address): servo state, power, environment, the fault list, bus
counters, errors (400 naming the field, 404, 405), and the ctl client."""
import json
import os
import shutil
import socket
import subprocess
import tempfile
import unittest

from lss_harness import ControlDaemon as Daemon, binary, run_cli, wait_until


class ControlApi(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = Daemon(servos="1-3", physics="kinematic")

    @classmethod
    def tearDownClass(cls):
        cls.d.close()

    def tearDown(self):
        self.d.http("DELETE", "/v1/faults")

    def test_ready_line_names_a_loopback_control_url(self):
        self.assertRegex(self.d.ready["control"], r"^http://127\.0\.0\.1:\d+$")
        self.assertNotEqual(self.d.ready["control"], "http://127.0.0.1:0")

    def test_health(self):
        status, j = self.d.get("/v1/health")
        self.assertEqual(status, 200)
        self.assertEqual(j["status"], "ok")
        self.assertEqual(j["buses"], ["bus0"])

    def test_servos_have_the_documented_fields(self):
        status, servos = self.d.get("/v1/servos")
        self.assertEqual(status, 200)
        self.assertEqual([s["id"] for s in servos], [1, 2, 3])
        for s in servos:
            for k in ("id", "model", "powered", "mode", "status", "safe_mode_reason", "position_ddeg",
                      "target_ddeg", "velocity_ddeg_s", "current_ma", "voltage_mv", "temperature_dc",
                      "led", "session", "eeprom"):
                self.assertIn(k, s)
            self.assertEqual(s["model"], "LSS-ST1")
            self.assertIs(s["powered"], True)
            self.assertEqual(s["mode"], "serial")
        # The state follows what the host does on the wire.
        self.d.send("#2LED3\r")
        wait_until(lambda: self.d.servo(2)["led"] == 3, 2.0, what="LED 3 in GET /v1/servos/2")
        self.assertEqual(self.d.value(2, "QLED"), 3)

    def test_unknown_servo_is_404(self):
        status, j = self.d.get("/v1/servos/9")
        self.assertEqual(status, 404)
        self.assertIn("9", j["error"])
        self.assertEqual(self.d.http("POST", "/v1/servos/9/power", {"action": "off"})[0], 404)
        status, j = self.d.http("POST", "/v1/faults", {"kind": "block", "servo": 9})
        self.assertEqual(status, 404)
        self.assertIn("servo", j["error"])

    def test_bad_bodies_are_400_naming_the_field(self):
        cases = [
            ({"kind": "warp"}, "kind"),
            ({}, "kind"),
            ({"kind": "delay_reply"}, "delay_ms"),
            ({"kind": "drop_reply", "probability": 2}, "probability"),
            ({"kind": "drop_reply", "dleay_ms": 3}, "dleay_ms"),
            ({"kind": "corrupt_reply", "bit_flips": "many"}, "bit_flips"),
            ({"kind": "duplicate_id", "as": 2}, "servo"),
        ]
        for body, field in cases:
            status, j = self.d.http("POST", "/v1/faults", body)
            self.assertEqual(status, 400, body)
            self.assertIn("'%s'" % field, j["error"], body)
        for raw in (b"", b"{", b"[1,2]", b"\xff\xfe", b"[" * 5000):
            status, j = self.d.http("POST", "/v1/faults", raw=raw)
            self.assertEqual(status, 400, raw[:10])
            self.assertIn("error", j)
        status, j = self.d.http("PUT", "/v1/environment", {"supply": 5})
        self.assertEqual(status, 400)
        self.assertIn("'supply'", j["error"])
        status, j = self.d.http("POST", "/v1/servos/1/power", {"action": "reboot"})
        self.assertEqual(status, 400)
        self.assertIn("'action'", j["error"])
        self.assertEqual(self.d.get("/v1/faults")[1], [])

    def test_wrong_method_is_405_and_unknown_path_404(self):
        self.assertEqual(self.d.http("PUT", "/v1/faults", {})[0], 405)
        self.assertEqual(self.d.http("POST", "/v1/servos", {})[0], 405)
        self.assertEqual(self.d.get("/v1/nothing")[0], 404)
        self.assertEqual(self.d.get("/nothing")[0], 404)  # GET / is the dashboard (test_control_world.py)

    def test_oversized_and_garbage_requests_do_not_hurt(self):
        status, _ = self.d.http("POST", "/v1/faults", raw=b" " * (200 * 1024))
        self.assertEqual(status, 413)
        host, port = self.d.url[len("http://"):].rsplit(":", 1)
        for junk in (b"\x00\x01\x02garbage\r\n\r\n", b"GET / HTTP/1.1\r\nContent-Length: -5\r\n\r\n"):
            with socket.create_connection((host, int(port)), timeout=5) as s:
                s.sendall(junk)
                s.recv(4096)
        # A client that connects and says nothing does not block the API or the bus.
        idle = socket.create_connection((host, int(port)), timeout=5)
        try:
            self.assertEqual(self.d.get("/v1/health")[0], 200)
            self.assertIsNotNone(self.d.value(1, "QID"))
        finally:
            idle.close()

    def test_fault_lifecycle(self):
        status, f = self.d.http("POST", "/v1/faults", {"kind": "delay_reply", "servo": 2, "delay_ms": 5,
                                                      "probability": 0.5, "duration_ms": 60000})
        self.assertEqual(status, 201)
        self.assertRegex(f["id"], r"^f\d+$")
        self.assertEqual((f["kind"], f["servo"], f["delay_ms"], f["probability"], f["duration_ms"]),
                         ("delay_reply", 2, 5, 0.5, 60000))
        g = self.d.add_fault(kind="noise", bytes_per_s=1)
        listed = self.d.get("/v1/faults")[1]
        self.assertEqual([x["id"] for x in listed], [f["id"], g])
        self.assertIsNone(listed[1]["servo"])
        self.assertEqual(self.d.get("/v1/faults/" + g)[1]["kind"], "noise")
        self.d.remove_fault(f["id"])
        self.assertEqual(self.d.http("DELETE", "/v1/faults/" + f["id"])[0], 404)
        status, j = self.d.http("DELETE", "/v1/faults")
        self.assertEqual((status, j["removed"]), (200, 1))
        self.assertEqual(self.d.get("/v1/faults")[1], [])
        log = self.d.stderr()
        self.assertIn("fault %s added" % f["id"], log)
        self.assertIn("fault %s removed" % f["id"], log)

    def test_fault_with_duration_expires(self):
        fid = self.d.add_fault(kind="drop_reply", servo=1, duration_ms=300)
        self.assertIn(fid, [x["id"] for x in self.d.get("/v1/faults")[1]])
        wait_until(lambda: fid not in [x["id"] for x in self.d.get("/v1/faults")[1]], 3.0, what="expiry")
        wait_until(lambda: ("fault %s expired" % fid) in self.d.stderr(), 2.0, what="expiry logged")

    def test_rc_mode_and_back_through_the_stored_mode(self):
        # CRC1 + RESET: RC mode, deaf to serial even after a power cycle.
        self.d.send("#3CRC1\r#3RESET\r")
        wait_until(lambda: self.d.servo(3)["power_state"] == "rc", 3.0, what="RC mode after the reset")
        self.assertEqual(self.d.servo(3)["mode"], "rc_position")  # CRC1, in the words POST .../mode takes
        self.assertIsNone(self.d.value(3, "QID", timeout_s=0.2))
        status, _ = self.d.http("POST", "/v1/servos/3/power", {"action": "cycle"})
        self.assertEqual(status, 200)
        wait_until(lambda: self.d.servo(3)["power_state"] == "rc", 3.0, what="still RC after a power cycle")
        self.assertIsNone(self.d.value(3, "QID", timeout_s=0.2))
        # The button menu's choice, then a power cycle: serial again.
        status, j = self.d.http("POST", "/v1/servos/3/mode", {"mode": "serial"})
        self.assertEqual(status, 200, j)
        self.assertEqual(self.d.http("POST", "/v1/servos/3/power", {"action": "cycle"})[0], 200)
        wait_until(lambda: self.d.value(3, "QID", timeout_s=0.2) == 3, 5.0, what="serial answers after the cycle")
        status, j = self.d.http("POST", "/v1/servos/3/mode", {"mode": "smart"})
        self.assertEqual(status, 400)
        self.assertIn("'mode'", j["error"])

    def test_environment(self):
        status, j = self.d.http("PUT", "/v1/environment", {"supply_mv": 7400})
        self.assertEqual((status, j["supply_mv"]), (200, 7400))
        status, j = self.d.http("PUT", "/v1/environment", {"ambient_dc": 300})
        self.assertEqual((j["supply_mv"], j["ambient_dc"]), (7400, 300))
        self.assertEqual(self.d.get("/v1/environment")[1]["supply_mv"], 7400)
        self.d.http("PUT", "/v1/environment", {"supply_mv": 11100, "ambient_dc": 250})

    def test_bus_counters(self):
        before = self.d.get("/v1/bus")[1]
        self.assertEqual(before["baud"], 115200)
        for k in ("frames_in", "replies_out", "replies_dropped", "replies_corrupted", "collisions", "garbage_bytes"):
            self.assertIn(k, before["counters"])
        self.assertIsNotNone(self.d.value(1, "QID"))
        after = self.d.get("/v1/bus")[1]
        self.assertGreater(after["counters"]["frames_in"], before["counters"]["frames_in"])
        self.assertGreater(after["counters"]["replies_out"], before["counters"]["replies_out"])

    def test_ctl_client(self):
        def ctl(*args):
            return run_cli("ctl", "--control", self.d.url, *args, timeout=20)
        rc, out, _ = ctl("servos")
        self.assertEqual(rc, 0)
        self.assertIn("CURRENT_MA", out)
        self.assertEqual(len(out.strip().splitlines()), 4)
        rc, out, _ = ctl("--json", "servo", "3")
        self.assertEqual((rc, json.loads(out)["id"]), (0, 3))
        rc, out, _ = ctl("fault", "add", "delay_reply", "--servo", "2", "--param", "delay_ms=7")
        self.assertEqual(rc, 0)
        self.assertIn("delay_ms=7", out)
        rc, out, _ = ctl("--json", "fault", "list")
        faults = json.loads(out)
        self.assertEqual([f["delay_ms"] for f in faults], [7])
        rc, out, _ = ctl("fault", "rm", faults[0]["id"])
        self.assertEqual(rc, 0)
        rc, _, err = ctl("fault", "add", "warp")
        self.assertEqual(rc, 1)
        self.assertIn("kind", err)
        rc, _, _ = ctl("power", "sideways", "1")
        self.assertEqual(rc, 2)
        rc, out, _ = ctl("bus")
        self.assertEqual(rc, 0)
        self.assertIn("frames_in", out)
        rc, _, _ = ctl("env", "--supply-mv", "11000")
        self.assertEqual(rc, 0)
        self.assertEqual(self.d.get("/v1/environment")[1]["supply_mv"], 11000)
        rc, out, _ = ctl("fault", "clear")
        self.assertEqual(rc, 0)


class ControlListen(unittest.TestCase):
    def test_non_loopback_refused_without_allow_remote(self):
        tmp = tempfile.mkdtemp(prefix="lss-e2e-ctl-")
        try:
            p = subprocess.run([binary(), "--pty", os.path.join(tmp, "tty"), "--control", "0.0.0.0:0",
                                "--state-dir", tmp, "--physics", "kinematic"],
                               capture_output=True, text=True, timeout=20)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        self.assertEqual(p.returncode, 2)
        self.assertNotIn("READY", p.stdout)
        self.assertIn("allow-remote", p.stderr)


if __name__ == "__main__":
    unittest.main()
