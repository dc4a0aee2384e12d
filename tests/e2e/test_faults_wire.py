#!/usr/bin/python3
"""End to end: wire and addressing faults through the real control port and the
real pty. Each kind changes what the host sees, and removing it restores normal
behaviour: drop → timeout, corrupt → malformed reply, delay → late reply,
truncate → no final \\r, noise → bytes nobody asked for, silent → commands
ignored, duplicate_id → collided replies, encoder_offset → QD off."""
import unittest

from lss_harness import ControlDaemon as Daemon, wait_until


class WireFaults(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = Daemon(servos="1-3", physics="kinematic")

    @classmethod
    def tearDownClass(cls):
        cls.d.close()

    def tearDown(self):
        self.d.http("DELETE", "/v1/faults")
        self.d.drain(0.05)

    # Waits are generous: on a loaded CI machine the daemon may be scheduled late by
    # 100 ms or more. A dropped or truncated reply never comes, however long we wait.
    ANSWER_S = 0.5    # a normal reply comes within this
    SILENCE_S = 0.3   # nothing within this counts as "no reply"

    def assertNormal(self, sid=1):
        reply, latency = self.d.query("#%dQID\r" % sid, self.ANSWER_S)
        self.assertEqual(reply, b"*%dQID%d\r" % (sid, sid))

    def counters(self):
        return self.d.get("/v1/bus")[1]["counters"]

    def test_drop_reply_times_out(self):
        self.assertNormal()
        fid = self.d.add_fault(kind="drop_reply", servo=1)
        before = self.counters()["replies_dropped"]
        reply, latency = self.d.query("#1QID\r", self.SILENCE_S)
        self.assertIsNone(latency)
        self.assertEqual(reply, b"")
        self.assertNormal(2)  # only servo 1 is affected
        self.assertGreater(self.counters()["replies_dropped"], before)
        self.d.remove_fault(fid)
        self.assertNormal()

    def test_drop_reply_whole_bus_and_probability_zero(self):
        fid = self.d.add_fault(kind="drop_reply")
        for sid in (1, 2, 3):
            self.assertIsNone(self.d.query("#%dQID\r" % sid, self.SILENCE_S)[1])
        self.d.remove_fault(fid)
        fid = self.d.add_fault(kind="drop_reply", servo=1, probability=0.0)
        for _ in range(5):
            self.assertNormal()

    def test_corrupt_reply_is_malformed(self):
        fid = self.d.add_fault(kind="corrupt_reply", servo=1, bit_flips=4)
        seen = self.d.query("#1QN\r", self.ANSWER_S)[0] + self.d.read_for(0.05)
        self.assertNotEqual(seen, b"")
        self.d.remove_fault(fid)
        clean_n = self.d.query("#1QN\r", self.ANSWER_S)[0]
        self.assertTrue(clean_n.startswith(b"*1QN") and clean_n.endswith(b"\r"), clean_n)
        self.assertNotEqual(seen, clean_n)
        self.assertGreater(self.counters()["replies_corrupted"], 0)

    def test_delay_reply_is_late(self):
        fid = self.d.add_fault(kind="delay_reply", servo=1, delay_ms=80)
        reply, latency = self.d.query("#1QID\r", 1.0)
        self.assertEqual(reply, b"*1QID1\r")
        self.assertGreaterEqual(latency, 0.075)
        self.d.remove_fault(fid)
        self.assertNormal()

    def test_truncate_reply_never_ends(self):
        fid = self.d.add_fault(kind="truncate_reply", servo=1)
        reply, latency = self.d.query("#1QN\r", self.SILENCE_S)
        self.assertIsNone(latency)
        self.assertTrue(reply.startswith(b"*"), reply)
        self.assertNotIn(b"\r", reply)
        self.d.remove_fault(fid)
        self.d.send("\r")  # the host resynchronises on the next frame
        self.d.drain(0.05)
        self.assertNormal()

    def test_noise_puts_bytes_on_the_line(self):
        self.d.drain(0.05)
        self.assertEqual(self.d.read_for(0.2), b"")
        fid = self.d.add_fault(kind="noise", bytes_per_s=500)
        junk = self.d.read_for(0.5)
        self.assertGreater(len(junk), 50)
        self.assertGreater(self.counters()["noise_bytes"], 0)
        self.d.remove_fault(fid)
        self.d.drain(0.2)  # noise already on the wire when the fault went still arrives; a late daemon spreads it
        self.assertEqual(self.d.read_for(0.2), b"")
        self.assertNormal()

    def test_silent_servo_hears_nothing(self):
        self.d.send("#1LED2\r")
        wait_until(lambda: self.d.value(1, "QLED") == 2, 1.0, what="LED 2")
        fid = self.d.add_fault(kind="silent", servo=1)
        self.assertIsNone(self.d.query("#1QID\r", self.SILENCE_S)[1])
        unheard = self.counters()["frames_unheard"]
        self.d.send("#1LED5\r")
        # The pty and the control port are two paths: wait until the frame was on the bus
        # (the silent servo missed it) before the fault goes, or a loaded machine reorders them.
        wait_until(lambda: self.counters()["frames_unheard"] > unheard, 2.0, what="the LED5 frame missed")
        self.d.remove_fault(fid)
        self.assertEqual(self.d.value(1, "QLED", self.ANSWER_S), 2)  # the LED5 never reached it
        self.assertEqual(self.d.servo(1)["led"], 2)

    def test_duplicate_id_collides(self):
        clean = self.d.query("#2QN\r", self.ANSWER_S)[0]
        self.assertTrue(clean.startswith(b"*2QN") and clean.endswith(b"\r"), clean)
        before = self.counters()["collisions"]
        fid = self.d.add_fault(kind="duplicate_id", servo=1, **{"as": 2})
        garbled = self.d.query("#2QN\r", self.ANSWER_S)[0] + self.d.read_for(0.05)
        self.assertNotEqual(garbled, clean)
        self.assertGreater(self.counters()["collisions"], before)
        self.d.remove_fault(fid)
        self.assertEqual(self.d.query("#2QN\r", self.ANSWER_S)[0], clean)

    def test_encoder_offset_shifts_position(self):
        base = self.d.value(3, "QD", self.ANSWER_S)
        self.assertIsNotNone(base)
        fid = self.d.add_fault(kind="encoder_offset", servo=3, offset_ddeg=150)
        shifted = wait_until(lambda: self.d.value(3, "QD", self.ANSWER_S), 2.0, what="QD")
        self.assertGreater(abs(shifted - base), 100)
        self.d.remove_fault(fid)
        wait_until(lambda: (lambda v: v is not None and abs(v - base) <= 20)(self.d.value(3, "QD", self.ANSWER_S)), 3.0,
                   what="QD back near %d" % base)

    def test_fault_with_duration_ends_by_itself(self):
        self.d.add_fault(kind="drop_reply", servo=1, duration_ms=1000)
        self.assertIsNone(self.d.query("#1QID\r", self.SILENCE_S)[1])
        wait_until(lambda: self.d.query("#1QID\r", 0.1)[1] is not None, 3.0, what="answers again")


class SeededFaults(unittest.TestCase):
    """The same --seed gives the same random choices: the same corrupted bytes."""

    def corrupted(self, seed):
        d = Daemon(servos="1", physics="kinematic", extra=["--seed", str(seed)])
        try:
            d.add_fault(kind="corrupt_reply", servo=1, bit_flips=6)
            return [d.query("#1QN\r", 0.5)[0] + d.read_for(0.05) for _ in range(3)]
        finally:
            d.close()

    def test_same_seed_same_corruption(self):
        a, b = self.corrupted(42), self.corrupted(42)
        self.assertEqual(a, b)
        self.assertNotEqual(a, self.corrupted(43))


if __name__ == "__main__":
    unittest.main()
