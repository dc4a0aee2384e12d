#!/usr/bin/python3
"""End to end: the dashboard's static page and the world API of a real lss-emu:
GET / and the embedded libraries, the READY line's "dashboard" and its log
line, GET /v1/world (bodies and geoms of the generated model) and
/v1/world/poses following a move written on the pty; kinematic physics has no
world."""
import json
import math
import os
import time
import unittest
import urllib.request

from lss_harness import ControlDaemon as Daemon, wait_until


def fetch(url):
    with urllib.request.urlopen(url, timeout=10) as r:
        return r.status, r.headers, r.read()


def angle_about_y(q):
    """The rotation angle of a unit quaternion w x y z about +y (the generated horn's axis)."""
    w, x, y, z = q
    return 2 * math.atan2(y, w)


class Dashboard(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = Daemon(servos="1-2")

    @classmethod
    def tearDownClass(cls):
        cls.d.close()

    def test_ready_and_log_name_the_dashboard(self):
        url = self.d.ready["dashboard"]
        self.assertEqual(url, self.d.ready["control"] + "/")
        wait_until(lambda: ("dashboard: " + url) in self.d.stderr(), 5.0, what="the dashboard log line")

    def test_page_and_libraries_are_served(self):
        status, headers, body = fetch(self.d.ready["dashboard"])
        self.assertEqual(status, 200)
        self.assertEqual(headers["Content-Type"], "text/html; charset=utf-8")
        self.assertIn(b"<html", body.lower())
        for name, path in (("three.min.js", "/usr/share/javascript/three/three.min.js"),
                           ("chart.min.js", "/usr/share/javascript/chart.js/chart.min.js")):
            status, headers, body = fetch(self.d.url + "/ui/lib/" + name)
            self.assertEqual(status, 200)
            self.assertTrue(headers["Content-Type"].startswith("text/javascript"))
            with open(path, "rb") as f:
                self.assertEqual(body, f.read())
        with self.assertRaises(urllib.error.HTTPError) as e:
            fetch(self.d.url + "/ui/no-such.js")
        self.assertEqual(e.exception.code, 404)

    def test_world_describes_the_generated_model(self):
        status, w = self.d.get("/v1/world")
        self.assertEqual(status, 200)
        self.assertEqual(w["physics"], "mujoco")
        names = [b["name"] for b in w["bodies"]]
        self.assertEqual(names[0], "world")
        self.assertIn("servo_1", names)
        self.assertIn("servo_2", names)
        for b in w["bodies"]:
            self.assertEqual(len(b["pos"]), 3)
            self.assertEqual(len(b["quat"]), 4)
        horn = [g for g in w["geoms"] if g["body"] == names.index("servo_1")]
        self.assertTrue(horn)
        self.assertEqual(horn[0]["type"], "cylinder")
        self.assertEqual(len(horn[0]["size"]), 3)
        self.assertEqual(len(horn[0]["rgba"]), 4)
        status, p = self.d.get("/v1/world/poses")
        self.assertEqual(status, 200)
        self.assertEqual(len(p["poses"]), len(w["bodies"]))
        self.assertEqual(len(p["poses"][0]), 7)
        self.assertEqual(self.d.http("POST", "/v1/world", {})[0], 405)

    def test_a_move_turns_its_body(self):
        status, w = self.d.get("/v1/world")
        body = [b["name"] for b in w["bodies"]].index("servo_2")

        def angle():
            return math.degrees(angle_about_y(self.d.get("/v1/world/poses")[1]["poses"][body][3:]))

        start = angle()
        self.d.send("#2D600\r")  # 60 degrees
        wait_until(lambda: abs(abs(angle() - start) - 60) < 5, 10.0, what="servo_2's body turned 60 degrees")


class KinematicHasNoWorld(unittest.TestCase):
    def test_empty_world(self):
        d = Daemon(servos="1", physics="kinematic")
        try:
            status, w = d.get("/v1/world")
            self.assertEqual(status, 200)
            self.assertEqual(w["physics"], "kinematic")
            self.assertEqual(w["bodies"], [])
            self.assertEqual(w["geoms"], [])
            self.assertEqual(d.get("/v1/world/poses")[1]["poses"], [])
        finally:
            d.close()


if __name__ == "__main__":
    unittest.main()
