#!/usr/bin/python3
"""The dashboard (GET / on the control port, issue 25) in a real browser:
headless Chromium (Debian's chromium + chromium-driver, python3-selenium)
against real daemons started with the harness. One daemon (the 4-DOF arm,
servos 1-4) and one browser serve most cases, in order; a second daemon
checks the token. The heat fault is added early (test 2) and its safe mode
checked late (test 8), in a 60 °C room (HOT_ROOM_DC: the servos start at the
ambient): the ~10 s a 100 W fault takes from there to 85 °C pass while the
other cases run (from a 25 °C room it took ~25 s, 15 s of them waiting).

With LSS_DASHBOARD_SCREENSHOTS=DIR it also writes the README's screenshots
(1280x800): dashboard-table.png, dashboard-panel.png, dashboard-world.png,
in a 25 °C room (the README's figures)."""

import io
import json
import os
import shutil
import socket
import tempfile
import time
import unittest

from PIL import Image
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By

from lss_harness import ControlDaemon, Daemon, room_config, wait_until

HERE = os.path.dirname(os.path.abspath(__file__))
ARM = os.path.join(HERE, "..", "..", "models", "arm-4dof.xml")
TOKEN = "dash-e2e-0123456789abcdef"
BOOT_S = 1.5
HOT_ROOM_DC = 600
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--window-size=1280,800", "--hide-scrollbars"]


def browser(workdir):
    opts = webdriver.ChromeOptions()
    for f in FLAGS:
        opts.add_argument(f)
    opts.add_argument("--user-data-dir=" + os.path.join(workdir, "profile"))
    opts.add_experimental_option("prefs", {"download.default_directory": os.path.join(workdir, "downloads"),
                                           "download.prompt_for_download": False})
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    d.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {"width": 1280, "height": 800, "deviceScaleFactor": 1,
                                                             "mobile": False})
    d.execute_cdp_cmd("Browser.setDownloadBehavior", {"behavior": "allow",
                                                      "downloadPath": os.path.join(workdir, "downloads")})
    return d


def errors(driver):
    """The browser console's errors since the last call."""
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


class Dashboard(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.t0 = time.monotonic()
        cls.work = tempfile.mkdtemp(prefix="lss-dash-")
        extra = ["--mjcf", ARM]
        if not os.environ.get("LSS_DASHBOARD_SCREENSHOTS"):
            extra += ["--config", room_config(cls.work, HOT_ROOM_DC)]
        cls.d = ControlDaemon(servos="1-4", boot_delay=BOOT_S, extra=extra)
        cls.api = cls.d.get
        try:
            cls.b = browser(cls.work)
            cls.b.get(cls.d.url + "/")
        except BaseException:
            cls.d.close()
            raise

    @classmethod
    def tearDownClass(cls):
        try:
            cls.b.quit()
        finally:
            cls.d.close()
            shutil.rmtree(cls.work, ignore_errors=True)
            print("\ntest_dashboard wall time: %.1f s" % (time.monotonic() - cls.t0))

    def setUp(self):
        self.started = time.monotonic()

    def tearDown(self):
        print("  %.1f s" % (time.monotonic() - self.started), end=" ", flush=True)

    # ---- helpers -------------------------------------------------------------
    def js(self, script, *args):
        return self.b.execute_script(script, *args)

    def cell(self, sid, field):
        """Text of a table cell, None while the row does not exist."""
        return self.js('const c = document.querySelector(\'[data-servo="%d"] [data-field="%s"]\');'
                       'return c ? c.textContent : null;' % (sid, field))

    def wire_text(self):
        return self.js('return document.querySelector(\'[data-pane="wire"] [data-lines]\').textContent')

    def q(self, css):
        return self.b.find_element(By.CSS_SELECTOR, css)

    def canvas_png(self):
        return Image.open(io.BytesIO(self.q('[data-pane="world"] canvas').screenshot_as_png)).convert("RGB")

    def shot(self, name, css):
        out = os.environ.get("LSS_DASHBOARD_SCREENSHOTS")
        if not out:
            return
        self.js("const e = document.querySelector(arguments[0]); window.scrollTo(0, e.offsetTop < 200 ? 0 : e.offsetTop - 8);", css)
        time.sleep(0.6)
        self.b.save_screenshot(os.path.join(out, name))

    # ---- the cases, in order on one daemon and one page ------------------------
    def test_1_loads_without_console_errors_and_matches_the_api(self):
        wait_until(lambda: all(self.cell(i, "status") for i in range(1, 5)), 20, what="the four rows")
        wait_until(lambda: self.js('return document.querySelector("#conn").dataset.state') == "live", 10,
                   what="the stream live")
        self.assertEqual(errors(self.b), [])
        # Each cell against GET /v1/servos read at the same moment: the page is at most one
        # refresh (100 ms) behind, so a joint holding against gravity may differ by its jitter.
        def near(text, want, tol):
            return text not in (None, "—") and abs(float(text) - want) <= tol
        for sid in range(1, 5):
            def same():
                s = self.d.servo(sid)
                return (self.js('return document.querySelector(\'[data-servo="%d"] [data-field="status"]\')'
                                '.dataset.value' % sid) == str(s["status"])
                        and self.cell(sid, "powered") == ("on" if s["powered"] else "off")
                        and near(self.cell(sid, "position_deg"), s["position_ddeg"] / 10, 0.5)
                        and near(self.cell(sid, "current_ma"), s["current_ma"], 30)
                        and near(self.cell(sid, "temperature_c"), s["temperature_dc"] / 10, 0.3))
            wait_until(same, 3.0, interval_s=0.1, what="row %d equal to GET /v1/servos/%d" % (sid, sid))
        self.shot("dashboard-table.png", '[data-pane="table"]')

    def test_2_fault_form_refuses_out_of_range_then_adds_heat(self):
        form = '[data-form="add-fault"]'
        self.js('const s = document.querySelector(arguments[0] + " select[name=kind]"); s.value = "heat";'
                's.dispatchEvent(new Event("change"));', form)
        self.q(form + ' [name="servo"]').send_keys("4")
        self.q(form + ' [name="watts"]').send_keys("1000")      # out of range: refused before sending
        self.q(form + ' [data-action="add-fault"]').click()
        msg = lambda: self.q(form + ' [data-field="fault-message"]').text
        wait_until(lambda: "watts" in msg() and "range" in msg(), 3, what="the out-of-range refusal")
        time.sleep(0.3)
        self.assertEqual(self.api("/v1/faults")[1], [])
        w = self.q(form + ' [name="watts"]')
        w.clear()
        w.send_keys("100")
        self.q(form + ' [data-action="add-fault"]').click()
        faults = wait_until(lambda: self.api("/v1/faults")[1], 5, what="the fault in GET /v1/faults")
        self.assertEqual([(f["kind"], f["servo"], f["watts"]) for f in faults], [("heat", 4, 100)])
        wait_until(lambda: self.js('return document.querySelector(\'[data-pane="faults"] [data-fault="%s"]\')'
                                   % faults[0]["id"]), 5, what="the fault in the page's list")
        # A refusal only the daemon can make (the form does not know it): its 400 message is shown.
        self.js('const s = document.querySelector(arguments[0] + " select[name=kind]"); s.value = "duplicate_id";'
                's.dispatchEvent(new Event("change"));', form)
        self.q(form + ' [name="servo"]').send_keys("1")
        self.q(form + ' [name="as"]').send_keys("1")
        self.q(form + ' [data-action="add-fault"]').click()
        wait_until(lambda: "refused by the daemon (400)" in msg(), 5, what="the daemon's 400 shown")
        self.assertEqual(len(self.api("/v1/faults")[1]), 1)
        # The browser logs the refused request itself; nothing else may be there.
        logged = errors(self.b)
        self.assertTrue(all("status of 400" in e["message"] for e in logged), logged)

    def test_3_a_move_on_the_pty_shows_in_the_cell_and_the_plot(self):
        self.q('[data-servo="1"] [data-field="model"]').click()
        wait_until(lambda: self.js('return document.querySelector(\'[data-pane="panel"]\').dataset.servo') == "1", 5,
                   what="the panel of servo 1")
        self.d.send("#1D450\r")
        wait_until(lambda: (lambda t: t not in (None, "—") and abs(float(t) - 45.0) < 1.5)(self.cell(1, "position_deg")),
                   10, what="position cell near 45.0")
        last = lambda: self.js('const p = document.querySelector(\'[data-pane="panel"] [data-plot="position_ddeg"]\');'
                               'return p ? p.dataset.last : null;')
        wait_until(lambda: (lambda v: v is not None and abs(float(v) - 45.0) < 1.5)(last()), 5,
                   what="the position plot's last point near 45")
        wait_until(lambda: self.js('return document.querySelectorAll(\'[data-pane="panel"] [data-param]\').length') > 10,
                   5, what="the parameter table")
        time.sleep(1.0)
        self.shot("dashboard-panel.png", '[data-pane="panel"]')

    def test_4_wire_monitor_shows_a_query_and_its_reply_and_downloads_json_lines(self):
        self.d.send("#1QD\r")
        wait_until(lambda: "#1QD" in self.wire_text() and "*1QD" in self.wire_text(), 5,
                   what="#1QD and *1QD... in the wire monitor")
        dl = os.path.join(self.work, "downloads")
        self.q('[data-pane="wire"] [data-action="download"]').click()
        path = wait_until(lambda: next((os.path.join(dl, f) for f in os.listdir(dl) if f.endswith(".jsonl"))
                                       if os.path.isdir(dl) else None, None), 10, what="the download")
        time.sleep(0.3)
        with open(path) as f:
            recs = [json.loads(line) for line in f if line.strip()]
        self.assertTrue(all("t_us" in r and "bus" in r and ("dir" in r or "event" in r) for r in recs), recs[:3])
        self.assertTrue(any(r.get("dir") == "host" and r.get("raw") == "#1QD\r" for r in recs))
        self.assertTrue(any(r.get("dir") == "servo" and r.get("cmd") == "QD" and r.get("id") == 1 for r in recs))

    def test_5_console_line_reaches_the_bus(self):
        self.d.drain()
        box = self.q('[data-form="console"] [data-field="console-line"]')
        box.send_keys("#3QID\n")
        got = self.d.read_for(1.0)
        self.assertIn(b"*3QID3\r", got)  # the reply reached the host's pty too
        wait_until(lambda: "*3QID3" in self.wire_text(), 5, what="the console's reply in the wire monitor")

    def test_6_power_cycle_from_the_page(self):
        self.q('[data-servo="3"] [data-action="power-cycle"]').click()
        wait_until(lambda: self.d.servo(3)["power_state"] == "booting", 3, interval_s=0.02, what="servo 3 booting")
        self.assertIsNone(self.d.value(3, "QID", timeout_s=0.2))   # silent during the boot delay
        wait_until(lambda: self.d.value(3, "QID", timeout_s=0.2) == 3, BOOT_S + 5, what="servo 3 answering again")
        wait_until(lambda: "boot" in self.wire_text(), 5, what="the boot event in the wire monitor")

    def test_7_world_canvas_drawn_and_changes_when_a_joint_moves(self):
        self.js('document.querySelector(\'[data-pane="world"]\').scrollIntoView()')
        time.sleep(1.0)
        before = self.canvas_png()
        colours = before.getcolors(1 << 20)
        self.assertGreater(len(colours or []), 20, "the world canvas looks blank")
        self.d.send("#2D-600\r#1D-450\r")
        def changed():
            after = self.canvas_png()
            diff = sum(1 for a, b in zip(before.getdata(), after.getdata()) if a != b)
            return diff if diff > 200 else None
        wait_until(changed, 10, interval_s=0.3, what="the canvas changing as joints 1 and 2 move")
        time.sleep(1.5)
        self.shot("dashboard-world.png", '[data-pane="world"]')

    def test_8_heat_reaches_safe_mode_and_remove_clears_it(self):
        faults = self.api("/v1/faults")[1]
        self.assertEqual([f["kind"] for f in faults], ["heat"])
        wait_until(lambda: self.js('return document.querySelector(\'[data-servo="4"] [data-field="status"]\')'
                                   '.dataset.value') == "10", 60, interval_s=0.2, what="servo 4 in safe mode (Q 10)")
        self.assertEqual(self.d.servo(4)["safe_mode_reason"], 3)
        self.q('[data-pane="faults"] [data-fault="%s"] [data-action="remove-fault"]' % faults[0]["id"]).click()
        wait_until(lambda: self.api("/v1/faults")[1] == [], 5, what="the fault removed")
        wait_until(lambda: not self.js('return document.querySelector(\'[data-pane="faults"] [data-fault]\')'), 5,
                   what="the fault list empty")

    def test_8a_environment_controls(self):
        self.q('[data-env="supply_v"]').send_keys("7.4")
        self.q('[data-env="ambient_c"]').send_keys("30")
        self.q('[data-action="set-environment"]').click()
        wait_until(lambda: self.api("/v1/environment")[1] == {"supply_mv": 7400, "ambient_dc": 300}, 5,
                   what="the environment set from the page")
        wait_until(lambda: "7.40 V" in self.q('[data-field="environment"]').text, 5, what="the page showing it")

    def test_8b_no_console_errors_after_all_that(self):
        self.assertEqual(errors(self.b), [])

    def test_9_token_protected_daemon(self):
        token_file = os.path.join(self.work, "token")
        with open(token_file, "w") as f:
            f.write(TOKEN + "\n")
        with Daemon("--control", "127.0.0.1:0", "--control-token-file", token_file, "--servos", "7",
                    "--physics", "kinematic", "--timing", "fast", boot_delay=0, tcp=False) as d:
            url = d.ready["control"]
            errors(self.b)
            self.b.get(url + "/#token=" + TOKEN)
            wait_until(lambda: self.cell(7, "status"), 10, what="servo 7's row with the token from the fragment")
            self.assertNotIn(TOKEN, self.b.current_url)
            self.assertEqual(errors(self.b), [])
            self.assertIn("no world", self.q('[data-pane="world"] [data-field="world-note"]').text)
            # A fresh tab state without the token: refused, the page asks for it.
            self.js("sessionStorage.clear()")
            self.b.get(url + "/")
            wait_until(lambda: self.q('[data-pane="token"]').is_displayed(), 10, what="the token prompt")
            self.assertIsNone(self.cell(7, "status"))
            self.assertEqual(self.js('return document.querySelector("#conn").dataset.state'), "auth")
            self.q('[data-pane="token"] input').send_keys(TOKEN + "\n")
            wait_until(lambda: self.cell(7, "status"), 10, what="servo 7's row once the token is given")
            d.stop()
            self.assertNotIn(TOKEN, d.log())

    def test_9b_disconnected_then_recovers_when_the_daemon_restarts(self):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        s.close()
        args = ("--control", "127.0.0.1:%d" % port, "--servos", "5", "--physics", "kinematic", "--timing", "fast")
        state = os.path.join(self.work, "restart-state")
        conn = lambda: self.js('return document.querySelector("#conn").textContent')
        with Daemon(*args, boot_delay=0, tcp=False, state_dir=state) as d:
            self.b.get(d.ready["control"] + "/")
            wait_until(lambda: self.cell(5, "status"), 10, what="servo 5's row")
            d.stop()
        wait_until(lambda: conn() == "disconnected, retrying", 10, what="the page saying it is disconnected")
        errors(self.b)  # the refused reconnections are logged by the browser
        with Daemon(*args, boot_delay=0, tcp=False, state_dir=state) as d:
            wait_until(lambda: conn() == "live", 15, what="the page live again by itself")
            wait_until(lambda: self.cell(5, "powered") == "on", 5, what="servo 5's row again")


if __name__ == "__main__":
    unittest.main(verbosity=2)
