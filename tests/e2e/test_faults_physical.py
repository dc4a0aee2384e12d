#!/usr/bin/python3
"""End to end: physical faults with the MuJoCo plant, through the real control
port and the real pty. block → status 8/9 and rising QC; heat → QT rising and
safe mode 3; brownout (supply low) → QV low and safe mode 2; power cycle →
silence for the boot delay, then answers with the session lost; external
torque → a limp joint moves. Removing the cause (and a RESET for a latched
safe mode) restores normal behaviour."""
import shutil
import tempfile
import time
import unittest

from lss_harness import ControlDaemon as Daemon, room_config, wait_until

BOOT_S = 1.0
# The heat case's room: the servos start at the ambient (their case at 70 °C), so 100 W into
# the case's 40 J/K (models/servo-models.toml) has 15 K to climb to the 85 °C limit, about
# 6 s, where a 25 °C room takes 60 K and 25 s of waiting.
HOT_ROOM_DC = 700


class PhysicalFaults(unittest.TestCase):
    def setUp(self):
        self.d = Daemon(servos="1-2", boot_delay=BOOT_S)

    def tearDown(self):
        self.d.close()

    def reset_and_wait(self, sid):
        """RESET, then wait for the boot it starts to end (on the daemon's clock, which a loaded
        machine may run late): a command sent before that would be lost in the boot silence."""
        self.d.send("#%dRESET\r" % sid)
        wait_until(lambda: self.d.servo(sid)["power_state"] == "booting", 2.0, interval_s=0.02, what="RESET booting")
        wait_until(lambda: self.d.servo(sid)["power_state"] != "booting", BOOT_S + 10.0, interval_s=0.02,
                   what="booted after RESET")

    def test_block_stalls_with_rising_current(self):
        self.d.send("#1D0\r")
        wait_until(lambda: self.d.value(1, "Q") == 6, 5.0, what="holding (Q 6)")
        idle_ma = self.d.value(1, "QC")
        fid = self.d.add_fault(kind="block", servo=1)
        self.d.send("#1D900\r")
        statuses = []

        def stuck():
            q = self.d.value(1, "Q")
            statuses.append(q)
            return q in (8, 9)
        wait_until(stuck, 5.0, what="status 8 (blocked) or 9 (stuck); seen %r" % statuses)
        qc = wait_until(lambda: (lambda c: c if c is not None and c > idle_ma + 100 else None)(self.d.value(1, "QC")),
                        3.0, what="QC above %d + 100 mA" % idle_ma)
        self.assertGreater(qc, idle_ma + 100)
        self.assertLess(abs(self.d.value(1, "QD")), 100)  # the joint did not move
        self.d.remove_fault(fid)
        if self.d.value(1, "Q") == 10:
            self.reset_and_wait(1)
        self.d.send("#1D900\r")
        wait_until(lambda: (lambda p: p is not None and abs(p - 900) < 30)(self.d.value(1, "QD")), 5.0,
                   what="reaches 90.0 deg once unblocked")

    def test_brownout_lowers_qv_and_trips_safe_mode_2(self):
        self.assertGreater(self.d.value(1, "QV"), 6000)
        status, _ = self.d.http("PUT", "/v1/environment", {"supply_mv": 4000})
        self.assertEqual(status, 200)
        vt = self.d.value(1, "QVT")  # the servo's low-voltage threshold
        self.assertIsNotNone(vt)
        wait_until(lambda: (lambda v: v is not None and v < vt)(self.d.value(1, "QV")), 2.0,
                   what="QV below the threshold %s mV" % vt)
        wait_until(lambda: self.d.value(1, "Q1") == 2, 3.0, what="safe mode reason 2")
        self.assertEqual(self.d.value(1, "Q"), 10)
        self.d.http("PUT", "/v1/environment", {"supply_mv": 11100})
        self.reset_and_wait(1)
        wait_until(lambda: self.d.value(1, "Q1") == 0, 3.0, what="safe mode cleared by RESET at normal supply")
        self.assertGreater(self.d.value(1, "QV"), 6000)

    def test_power_cycle_is_silent_for_the_boot_delay_and_loses_the_session(self):
        self.d.send("#1LED5\r")
        wait_until(lambda: self.d.value(1, "QLED") == 5, 1.0, what="session LED 5")
        status, j = self.d.http("POST", "/v1/servos/1/power", {"action": "cycle"})
        self.assertEqual(status, 200)
        t_cycle = time.monotonic()
        answered_at = None
        while time.monotonic() - t_cycle < BOOT_S + 2.0:
            if self.d.query("#1QID\r", 0.05)[1] is not None:
                answered_at = time.monotonic() - t_cycle
                break
        self.assertIsNotNone(answered_at, "never answered after the power cycle")
        self.assertGreater(answered_at, BOOT_S - 0.1)
        self.assertLess(answered_at, BOOT_S + 1.0)  # generous: CI machines schedule us late
        self.assertEqual(self.d.value(1, "QLED"), 0)  # session LED lost; EEPROM default back
        # power off → silent until on
        self.d.http("POST", "/v1/servos/1/power", {"action": "off"})
        self.assertIs(self.d.servo(1)["powered"], False)
        self.assertIsNone(self.d.query("#1QID\r", 0.3)[1])
        self.d.http("POST", "/v1/servos/1/power", {"action": "on"})
        wait_until(lambda: self.d.query("#1QID\r", 0.05)[1] is not None, BOOT_S + 1.5, what="answers after on")

    def test_external_torque_moves_a_limp_joint(self):
        self.d.send("#1L\r")
        wait_until(lambda: self.d.value(1, "Q") == 1, 3.0, what="limp (Q 1)")
        p0 = self.d.value(1, "QD")
        self.assertIsNotNone(p0)
        fid = self.d.add_fault(kind="external_torque", servo=1, torque_mnm=300)
        wait_until(lambda: (lambda p: p is not None and abs(p - p0) > 100)(self.d.value(1, "QD")), 5.0,
                   what="limp joint pushed away from %d" % p0)
        self.d.remove_fault(fid)


class Heat(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="lss-e2e-heat-")
        self.d = Daemon(servos="1-2", boot_delay=BOOT_S, extra=["--config", room_config(self.tmp, HOT_ROOM_DC)])

    def tearDown(self):
        self.d.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_heat_raises_qt_until_safe_mode_3(self):
        t0 = self.d.value(1, "QT")
        self.assertIsNotNone(t0)
        self.assertGreaterEqual(t0, HOT_ROOM_DC - 20)  # the case starts at the room's temperature
        self.assertLess(t0, 850)  # below the limit before the fault: the safe mode below is the heat's
        self.assertEqual(self.d.value(1, "Q1"), 0)
        fid = self.d.add_fault(kind="heat", servo=1, watts=100)
        wait_until(lambda: (lambda t: t is not None and t > t0 + 20)(self.d.value(1, "QT")), 10.0,
                   what="QT rising above %d" % t0)
        wait_until(lambda: self.d.value(1, "Q1") == 3, 120.0, interval_s=0.5, what="safe mode reason 3")
        self.assertEqual(self.d.value(1, "Q"), 10)
        self.assertGreaterEqual(self.d.servo(1)["temperature_dc"], 850)
        self.assertEqual(self.d.servo(1)["safe_mode_reason"], 3)
        self.assertEqual(self.d.value(2, "Q1"), 0)  # the other servo, in the same room, is fine
        self.d.remove_fault(fid)


if __name__ == "__main__":
    unittest.main()
