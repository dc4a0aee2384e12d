"""Groups a callgrind profile of lss-emu (callgrind.sh) into instructions per physics tick:
MuJoCo's mj_step, the motor/thermal model around it (MujocoPlant), the servo firmware (the control
law every tick, the firmware tick when due), the hand-off to the physics thread, and the rest (the
bus event loop, the real-time driver, asio, I/O).
  python3 callgrind_table.py INCLUSIVE.txt CALLER_TREE.txt"""

import re
import sys

LINE = re.compile(r"^\s*([\d,]+) \([\s\d.]+%\)\s+(.*)$")


def inclusive(lines, pattern):
    """The largest inclusive count of a function whose name matches (a function appears once per
    inlined header too; its own entry is the largest)."""
    best = 0
    for count, name in lines:
        if re.search(pattern, name):
            best = max(best, count)
    return best


def main():
    lines = []
    for text in open(sys.argv[1]):
        m = LINE.match(text)
        if m:
            lines.append((int(m.group(1).replace(",", "")), m.group(2)))
    total = next(c for c, n in lines if n.startswith("PROGRAM TOTALS"))
    tree = open(sys.argv[2]).read()
    ticks = int(re.search(r"MujocoPlant::step\(\) \(([\d,]+)x\).*\n.*\*\s+\?\?\?:mj_step ", tree).group(1).replace(",", ""))
    mj = inclusive(lines, r":mj_step \[")
    plant_step = inclusive(lines, r"MujocoPlant::step\(\) \[")
    command = inclusive(lines, r"MujocoPlant::command\(")
    run = inclusive(lines, r"ThreadedPlant::run\(\) \[")
    # The step runs under ThreadedPlant::step() on the I/O thread while the host is quiet and under
    # the worker's run() otherwise: between them they hold every MujocoPlant::step. When
    # instrumentation started inside run(), callgrind has no inclusive count for it and its own few
    # instructions fall into the rest.
    tstep = inclusive(lines, r"ThreadedPlant::step\(\) \[")
    inside = tstep + run
    sync = inclusive(lines, r"ThreadedPlant::wait_idle\(\) const") + (inside - plant_step if inside >= plant_step
                                                                       else tstep)
    firmware = inclusive(lines, r"Servo::control\(") + inclusive(lines, r"Servo::tick\(long\)")
    motor = plant_step - mj + command
    rest = total - mj - motor - firmware - sync
    rows = [("MuJoCo mj_step", mj), ("motor/thermal model (MujocoPlant::step, command)", motor),
            ("servo firmware (control law, firmware tick)", firmware),
            ("hand-off to the physics thread (ThreadedPlant, user space)", sync),
            ("bus event loop, real-time driver, asio, I/O", rest)]
    print("callgrind: %d physics ticks, %d instructions per tick in all (%.3f x mj_step)" % (
        ticks, total // ticks, total / mj))
    print("| part | instructions per tick | share |")
    print("|---|---:|---:|")
    for name, count in rows:
        print("| %s | %d | %.1f %% |" % (name, count // ticks, 100.0 * count / total))
    print("| total | %d | 100 %% |" % (total // ticks))


if __name__ == "__main__":
    sys.exit(main())
