#!/usr/bin/python3
"""A small host program for a bus of Lynxmotion Smart Servos, the kind of code
lss-emu is for testing: it reads every servo's position, moves one, and copes
with the two things real buses do to it — a reply that never comes (retried,
then reported, never a hang) and a servo that goes to safe mode (the move stops,
the reason is read with Q1 and reported). Only pyserial.

    host.py PORT [--baud N] [--servos 1,2] [--move ID:DDEG]

Exit status: 0 done, 3 a servo is in safe mode, 4 a servo did not answer.
"""

import argparse
import sys
import time

import serial

SAFE_MODE_STATUS = 10
SAFE_MODE_REASONS = {1: "current limit", 2: "input voltage out of range", 3: "temperature limit"}


class NoReply(Exception):
    """A servo did not answer a query, even after the retries."""

    def __init__(self, servo_id, command):
        super().__init__("servo %d did not answer %s" % (servo_id, command))
        self.servo_id = servo_id


class SafeMode(Exception):
    """A servo is in safe mode (Q answers 10); `reason` is its Q1 (1 current, 2 voltage, 3 temperature)."""

    def __init__(self, servo_id, reason):
        super().__init__("servo %d is in safe mode: %s" % (servo_id, SAFE_MODE_REASONS.get(reason, reason)))
        self.servo_id = servo_id
        self.reason = reason


class Bus:
    """LSS over an open pyserial port: one query at a time, `timeout_s` per try."""

    def __init__(self, port, timeout_s=0.05, retries=2):
        self.port = port
        self.timeout_s = timeout_s
        self.retries = retries

    def query(self, servo_id, command):
        """`#<id><command>` → its integer value; NoReply after 1 + retries silent tries."""
        expect = "*%d%s" % (servo_id, command.rstrip("0123456789"))  # a reply drops the modifier: Q1 -> *5Q3
        for _ in range(1 + self.retries):
            self.port.reset_input_buffer()
            self.port.write(("#%d%s\r" % (servo_id, command)).encode())
            self.port.timeout = self.timeout_s
            reply = self.port.read_until(b"\r").decode(errors="replace")
            if reply.startswith(expect) and reply.endswith("\r"):
                try:
                    return int(reply[len(expect):-1])
                except ValueError:
                    pass  # a corrupted reply: ask again
        raise NoReply(servo_id, command)

    def send(self, servo_id, command):
        self.port.write(("#%d%s\r" % (servo_id, command)).encode())

    def positions(self, ids):
        """{id: position in 0.1°, or None for a servo that did not answer}."""
        out = {}
        for i in ids:
            try:
                out[i] = self.query(i, "QD")
            except NoReply:
                out[i] = None
        return out

    def check(self, servo_id):
        """Raises SafeMode (with the Q1 reason) when the servo is in safe mode; returns its status."""
        status = self.query(servo_id, "Q")
        if status == SAFE_MODE_STATUS:
            raise SafeMode(servo_id, self.query(servo_id, "Q1"))
        return status

    def move(self, servo_id, target_ddeg, timeout_s=5.0, tolerance_ddeg=20):
        """Moves and waits until within `tolerance_ddeg`; stops on safe mode. Returns the position."""
        self.check(servo_id)
        self.send(servo_id, "D%d" % target_ddeg)
        deadline = time.monotonic() + timeout_s
        while True:
            self.check(servo_id)
            pos = self.query(servo_id, "QD")
            if abs(pos - target_ddeg) <= tolerance_ddeg:
                return pos
            if time.monotonic() > deadline:
                raise TimeoutError("servo %d at %d, not at %d after %.1f s" % (servo_id, pos, target_ddeg, timeout_s))
            time.sleep(0.02)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("port")
    ap.add_argument("--baud", type=int, default=115200)
    ap.add_argument("--servos", default="1,2", help="IDs to read, comma-separated")
    ap.add_argument("--move", help="ID:DDEG, e.g. 1:450 (45.0°)")
    args = ap.parse_args(argv)
    ids = [int(i) for i in args.servos.split(",")]
    with serial.Serial(args.port, args.baud) as port:
        bus = Bus(port)
        for i, pos in bus.positions(ids).items():
            print("servo %d: %s" % (i, "no reply" if pos is None else "%.1f deg" % (pos / 10)))
        if not args.move:
            return 0
        sid, target = (int(v) for v in args.move.split(":"))
        try:
            pos = bus.move(sid, target)
        except SafeMode as e:
            print(e)
            return 3
        except NoReply as e:
            print(e)
            return 4
        print("servo %d moved to %.1f deg" % (sid, pos / 10))
        return 0


if __name__ == "__main__":
    sys.exit(main())
