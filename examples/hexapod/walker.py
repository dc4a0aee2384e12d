#!/usr/bin/python3
"""A host program for the hexapod of models/hexapod.xml: it stands the robot up and walks it
forward with a tripod gait, driving the bus the way Lynxmotion's ROS 2 control plugin does:
at activation EM0 (moves at full speed, the host streams the trajectory), MMD420 (duty capped
at 40 %) and one broadcast slot per servo; then every period (60 Hz) one broadcast state request, ``#254QD0QC0QS``,
answered by the 18 servos in slot order (54 replies), then one line of D moves for all 18
joints, computed by inverse kinematics from the leg geometry read from the MJCF. On exit,
also on Ctrl-C or SIGTERM, every servo goes limp. Python 3 with pyserial only.

    walker.py PORT [--baud 921600] [--mjcf models/hexapod.xml] [--walk-s 20] [--summary FILE]

Before it moves anything it repeats the activation until one state read is complete (servos
still booting miss it). It prints one line per phase (``phase stand``, ``phase walk``,
``phase stop``, ``phase limp``) and a summary: periods, periods whose state read missed a reply,
periods whose read took longer than a period, mean femur current while standing, the highest
current read. Exit status 0 done, 4 the servos never answered, 130 interrupted.
"""

import argparse
import json
import math
import os
import signal
import sys
import time
import xml.etree.ElementTree as ET

import serial

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_MJCF = os.path.join(HERE, "..", "..", "models", "hexapod.xml")
LEGS = range(1, 7)
TRIPOD_A = (1, 3, 5)
READ_TIMEOUT_S = 1.0  # a state read missing a reply after this long is incomplete (not just late)
ACTIVATE_TIMEOUT_S = 10.0  # how long the servos may take to answer at the start (boot silence)  # front left, rear left, middle right; 2, 4, 6 move half a cycle later


def servo_id(leg, joint):
    """Servo ID of joint 1 (coxa), 2 (femur) or 3 (tibia) of a leg: J<leg><joint> is servo <leg><joint>."""
    return 10 * leg + joint


SERVO_IDS = [servo_id(leg, j) for leg in LEGS for j in (1, 2, 3)]


# ---- the leg geometry, from the MJCF ----------------------------------------
class Leg:
    """One leg: mount point (m, torso frame) and yaw of its coxa at 0 rad, and its link lengths."""

    def __init__(self, number, mount, yaw, coxa, femur, tibia):
        self.number, self.mount, self.yaw = number, mount, yaw
        self.coxa, self.femur, self.tibia = coxa, femur, tibia

    def neutral_foot(self, reach, z):
        """A foot point `reach` beyond the femur axis, straight out of the mount, at height z."""
        r = self.coxa + reach
        return (self.mount[0] + r * math.cos(self.yaw), self.mount[1] + r * math.sin(self.yaw), z)

    def ik(self, foot):
        """Joint angles (coxa, femur, tibia), rad, putting the foot centre at `foot` (torso frame).
        Femur positive lifts the knee; tibia 0 is perpendicular to the femur, positive outward."""
        dx, dy, z = foot[0] - self.mount[0], foot[1] - self.mount[1], foot[2]
        c, s = math.cos(-self.yaw), math.sin(-self.yaw)
        x, y = c * dx - s * dy, s * dx + c * dy
        coxa = math.atan2(y, x)
        r = math.hypot(x, y) - self.coxa
        d = min(math.hypot(r, z), self.femur + self.tibia - 1e-6)
        knee = math.acos(max(-1.0, min(1.0, (self.femur ** 2 + self.tibia ** 2 - d * d) / (2 * self.femur * self.tibia))))
        hip = math.acos(max(-1.0, min(1.0, (self.femur ** 2 + d * d - self.tibia ** 2) / (2 * self.femur * d))))
        femur = math.atan2(z, r) + hip
        tibia = knee - math.pi / 2
        return coxa, femur, tibia


def _floats(text):
    return [float(v) for v in text.split()]


def load_legs(mjcf_path):
    """The six legs (and the foot radius) from models/hexapod.xml's bodies leg<n>, femur<n>,
    tibia<n> and geom foot<n> (see the comment at the top of that file)."""
    root = ET.parse(mjcf_path).getroot()
    bodies = {b.get("name"): b for b in root.iter("body")}
    geoms = {g.get("name"): g for g in root.iter("geom")}
    legs = {}
    for n in LEGS:
        mount = _floats(bodies["leg%d" % n].get("pos"))
        yaw = _floats(bodies["leg%d" % n].get("euler"))[2]
        coxa = _floats(bodies["femur%d" % n].get("pos"))[0]
        femur = _floats(bodies["tibia%d" % n].get("pos"))[0]
        tibia = -_floats(geoms["foot%d" % n].get("pos"))[2]
        legs[n] = Leg(n, mount[:2], yaw, coxa, femur, tibia)
    foot = root.find("./default/default[@class='foot']/geom")
    foot_radius = _floats(foot.get("size"))[0] if foot is not None else 0.0
    return legs, foot_radius


# ---- the gait ----------------------------------------------------------------
class Gait:
    """Foot targets (torso frame) of a tripod gait: each leg pushes back `step` m along x for half
    a `cycle_s` cycle (stance) and swings forward `lift` m high for the other half."""

    def __init__(self, legs, height, reach=0.06, step=0.05, lift=0.025, cycle_s=2.0, foot_radius=0.0):
        self.legs, self.reach, self.step, self.lift, self.cycle_s = legs, reach, step, lift, cycle_s
        self.stand_z = -(height - foot_radius)

    def neutral(self, leg, z=None):
        return self.legs[leg].neutral_foot(self.reach, self.stand_z if z is None else z)

    def feet(self, t, amplitude):
        """Every foot at `t` s into the walk; `amplitude` 0..1 scales the step (start and stop)."""
        out = {}
        for n in LEGS:
            phase = (t / self.cycle_s + (0.0 if n in TRIPOD_A else 0.5)) % 1.0
            x0, y0, z = self.neutral(n)
            half = 0.5 * self.step * amplitude
            if phase < 0.5:  # stance: the foot slides back under the body
                dx = half - 2 * half * (phase / 0.5)
            else:  # swing: up and forward
                u = (phase - 0.5) / 0.5
                dx = -half + 2 * half * (1 - math.cos(math.pi * u)) / 2
                z += self.lift * amplitude * math.sin(math.pi * u)
            out[n] = (x0 + dx, y0, z)
        return out

    def angles(self, feet):
        """{servo ID: angle in rad} for foot targets {leg: point}."""
        out = {}
        for n, p in feet.items():
            for j, a in zip((1, 2, 3), self.legs[n].ik(p)):
                out[servo_id(n, j)] = a
        return out


# ---- the bus -----------------------------------------------------------------
class Bus:
    """The LSS bus, as the plugin drives it: slots at activation, one broadcast state read a period."""

    QUERIES = ("QD", "QC", "QS")

    def __init__(self, port, ids, slots=True):
        self.port = port
        self.ids = list(ids)
        self.slots = slots
        self.buffer = b""
        query = "".join("%s0" % q for q in self.QUERIES)
        # Without slots (older firmware): the same queries chained per servo in one group line.
        self.request = "#254QD0QC0QS\r" if slots else "".join("#%d%s" % (i, query) for i in self.ids) + "\r"

    def write(self, text):
        self.port.write(text.encode())

    def activate(self):
        """Full-speed moves (the host streams the trajectory), the motor duty capped at 40 %, and
        slot k for the k-th servo. The cap: EM0 drives at full duty until about 1 degree from
        each new target, so a stream of targets draws current in pulses; at full duty the legs'
        RMS current while walking reached the 0.9 A continuous limit (safe mode after ~20 s),
        at 40 % it stays near 0.5 A, and 40 % still gives 0.7 N m and 3.7 rad/s."""
        self.write("#254EM0\r")
        self.write("#254MMD420\r")
        if self.slots:
            self.write("#254SLOTCOUNT%d\r" % len(self.ids))
            for k, i in enumerate(self.ids):
                self.write("#%dSLOT%d\r" % (i, k))
        self.port.flush()

    def activate_until_answered(self, timeout_s=None):
        """Activates and reads the state until every servo answered (servos just powered on are
        deaf for their boot time and miss the activation): True once one read is complete."""
        deadline = time.monotonic() + (ACTIVATE_TIMEOUT_S if timeout_s is None else timeout_s)
        while time.monotonic() < deadline:
            self.activate()
            state = self.read_state(timeout_s=0.1)
            if all(len(state.get(i, {})) == len(self.QUERIES) for i in self.ids):
                return True
            time.sleep(0.2)
        return False

    def read_state(self, timeout_s):
        """Sends #254QD0QC0QS (or the group line) and reads the replies until every servo gave all three or the timeout.
        Returns {id: {"QD": ddeg, "QC": mA, "QS": 0.1 deg/s}}, complete or not."""
        self.port.reset_input_buffer()
        self.buffer = b""
        self.write(self.request)
        want = len(self.ids) * len(self.QUERIES)
        state, got = {}, 0
        deadline = time.monotonic() + timeout_s
        while got < want:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            self.port.timeout = left
            chunk = self.port.read(max(1, self.port.in_waiting))
            if not chunk:
                break
            self.buffer += chunk
            while b"\r" in self.buffer:
                line, self.buffer = self.buffer.split(b"\r", 1)
                parsed = parse_reply(line)
                if parsed and parsed[0] in self.ids:
                    sid, letters, value = parsed
                    if letters not in state.setdefault(sid, {}):
                        state[sid][letters] = value
                        got += 1
        return state

    def move_all(self, angles_rad):
        """One line of D moves, one per servo (0.1 degree)."""
        self.write("".join("#%dD%d" % (i, round(math.degrees(a) * 10)) for i, a in sorted(angles_rad.items())) + "\r")

    def limp(self):
        """Every servo limp (the leading CR ends a line an interrupt may have cut short)."""
        self.write("\r#254L\r")
        self.port.flush()


def parse_reply(line):
    """b'*11QD-123' -> (11, 'QD', -123); None for anything else."""
    text = line.decode(errors="replace")
    at = text.rfind("*")
    if at < 0:
        return None
    text = text[at + 1:]
    i = 0
    while i < len(text) and text[i].isdigit():
        i += 1
    j = i
    while j < len(text) and text[j].isalpha():
        j += 1
    if i == 0 or j == i:
        return None
    try:
        return int(text[:i]), text[i:j], int(text[j:])
    except ValueError:
        return None


# ---- the program -------------------------------------------------------------
class Walker:
    """Runs the phases at `hz` periods a second and counts what the state reads returned."""

    def __init__(self, bus, gait, hz=60.0, log=print):
        self.bus, self.gait, self.period_s, self.log = bus, gait, 1.0 / hz, log
        self.periods = self.incomplete = self.late = 0
        self.state = {}
        self.femur_samples = []
        self.max_current_ma = 0
        self._next = None

    def tick(self, angles):
        """One period: the state read, the moves, then the wait for the next period."""
        if self._next is None:
            self._next = time.monotonic()
        # A late reply (a loaded machine) is waited for, so the next request's replies never
        # collide with it; such a period is counted late, and the schedule does not catch up.
        started = time.monotonic()
        self.state = self.bus.read_state(timeout_s=READ_TIMEOUT_S)
        if time.monotonic() - started > self.period_s:
            self.late += 1
        self.periods += 1
        if any(len(self.state.get(i, {})) < len(Bus.QUERIES) for i in self.bus.ids):
            self.incomplete += 1
        for s in self.state.values():
            self.max_current_ma = max(self.max_current_ma, s.get("QC", 0))
        if angles is not None:
            self.bus.move_all(angles)
        self._next += self.period_s
        delay = self._next - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        else:
            self._next = time.monotonic()  # late (a loaded machine): do not try to catch up

    def positions_rad(self):
        return {i: math.radians(s["QD"] / 10) for i, s in self.state.items() if "QD" in s}

    def stand(self, rise_s=2.0, hold_s=1.0):
        """From wherever the legs are (limp, body on the floor): feet to the neutral points at
        floor level, then the body up to the standing height, then a hold."""
        self.log("phase stand")
        self.tick(None)
        start = self.positions_rad()
        low_z = self.gait.stand_z * 0.35
        sit = self.gait.angles({n: self.gait.neutral(n, low_z) for n in LEGS})
        n_sit = max(1, int(1.0 / self.period_s))
        for k in range(1, n_sit + 1):
            f = 0.5 - 0.5 * math.cos(math.pi * k / n_sit)
            self.tick({i: start.get(i, sit[i]) + f * (sit[i] - start.get(i, sit[i])) for i in sit})
        n_rise = max(1, int(rise_s / self.period_s))
        for k in range(1, n_rise + 1):
            f = 0.5 - 0.5 * math.cos(math.pi * k / n_rise)
            z = low_z + f * (self.gait.stand_z - low_z)
            self.tick(self.gait.angles({n: self.gait.neutral(n, z) for n in LEGS}))
        hold = self.gait.angles({n: self.gait.neutral(n) for n in LEGS})
        n_hold = max(1, int(hold_s / self.period_s))
        for k in range(n_hold):
            self.tick(hold)
            if k >= n_hold // 2:  # the second half: settled
                self.femur_samples += [self.state[i]["QC"] for i in self.state if i % 10 == 2 and "QC" in self.state[i]]
        return hold

    def walk(self, walk_s):
        """Tripod gait for walk_s seconds; the step grows over the first cycle and shrinks over the last."""
        self.log("phase walk")
        ramp = self.gait.cycle_s
        n = max(1, int(walk_s / self.period_s))
        for k in range(n):
            t = k * self.period_s
            amplitude = min(1.0, t / ramp, (walk_s - t) / ramp)
            self.tick(self.gait.angles(self.gait.feet(t, max(0.0, amplitude))))
        self.log("phase stop")
        hold = self.gait.angles({n: self.gait.neutral(n) for n in LEGS})
        for _ in range(int(0.5 / self.period_s)):
            self.tick(hold)

    def summary(self):
        femur = self.femur_samples
        return {"periods": self.periods, "incomplete_periods": self.incomplete, "late_periods": self.late,
                "stand_femur_ma": sum(femur) / len(femur) if femur else None,
                "max_current_ma": self.max_current_ma}


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("port", help="the bus: a pty path or a pyserial URL (socket://HOST:PORT)")
    ap.add_argument("--baud", type=int, default=921600)
    ap.add_argument("--mjcf", default=DEFAULT_MJCF, help="the model the leg geometry is read from")
    ap.add_argument("--height", type=float, default=0.10, help="standing height of the torso centre, m")
    ap.add_argument("--walk-s", type=float, default=20.0, help="seconds of walking (0: stand only)")
    ap.add_argument("--hold-s", type=float, default=1.0, help="seconds of standing before the walk")
    ap.add_argument("--hz", type=float, default=60.0, help="control periods a second")
    ap.add_argument("--read", choices=("slots", "group"), default="slots",
                    help="state read: broadcast slots, or a group line per servo (firmware without slots)")
    ap.add_argument("--summary", help="write the summary as JSON to this file too")
    args = ap.parse_args(argv)
    legs, foot_radius = load_legs(args.mjcf)
    gait = Gait(legs, args.height, foot_radius=foot_radius)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    signal.signal(signal.SIGINT, _raise_interrupt)
    status = 0
    with serial.serial_for_url(args.port, args.baud, timeout=0.1) as port:
        bus = Bus(port, SERVO_IDS, slots=args.read == "slots")
        walker = Walker(bus, gait, hz=args.hz, log=lambda s: print(s, flush=True))
        try:
            if not bus.activate_until_answered():
                print("no complete answer from the 18 servos after %.0f s" % ACTIVATE_TIMEOUT_S, flush=True)
                return 4
            walker.stand(hold_s=args.hold_s)
            if args.walk_s > 0:
                walker.walk(args.walk_s)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            status = 130
        finally:
            bus.limp()
            print("phase limp", flush=True)
    summary = walker.summary()
    print("summary " + json.dumps(summary), flush=True)
    if args.summary:
        with open(args.summary, "w") as f:
            json.dump(summary, f)
    return status


if __name__ == "__main__":
    sys.exit(main())
