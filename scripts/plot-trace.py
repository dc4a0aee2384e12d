#!/usr/bin/python3
"""Plots a state trace written by `lss-emu --trace FILE.csv`: one PNG per servo.

    scripts/plot-trace.py FILE.csv [--out DIR] [--servos 1,2] [--sniff FILE.jsonl]

Each PNG (DIR/trace-<bus>-<id>.png) stacks, against virtual time: the status
(Q, 0-10) as a strip of coloured bands, then position and target, velocity,
current, supply voltage, winding and case temperature. The legend below gives
each status shown its colour swatch. With --sniff (the same run's `--sniff
FILE`), the windows during which a fault was active on that servo (or the whole
bus) are hatched across every panel (hatching only: the status colours stay as
they are) and named in the legend. Needs Debian's python3-matplotlib
(scripts/setup.sh installs it).
"""
import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

COLUMNS = ["t_us", "bus", "id", "status", "position_ddeg", "target_ddeg", "velocity_ddeg_s", "duty_pct",
           "current_ma", "voltage_mv", "winding_dc", "case_dc", "safe_reason"]

# Q statuses (the protocol page, §23) and a colour for each band: greys at rest, greens in
# motion, blue holding, oranges to red for trouble; no two alike, none white.
STATUS = {
    0: ("unknown", "#9e9e9e"), 1: ("limp", "#d4d4d4"), 2: ("free moving", "#c6dbef"),
    3: ("accelerating", "#b2df8a"), 4: ("travelling", "#33a02c"), 5: ("decelerating", "#78c679"),
    6: ("holding", "#6baed6"), 7: ("outside limits", "#fdd0a2"), 8: ("stuck", "#fd8d3c"),
    9: ("blocked", "#e6550d"), 10: ("safe mode", "#de2d26"),
}
FONT = 10  # every label, tick and legend (points): readable at the README's width
# A fault's window: a faint violet wash with sparse hatching (no status band sits under the data
# panels, so nothing mixes into a darker band; on the status strip only the hatching is drawn).
FAULT_FILL = (0.45, 0.45, 1.0, 0.10)
FAULT_HATCH = dict(facecolor="none", edgecolor="#8c8cc8", hatch="/", lw=0)


def fail(msg):
    print("plot-trace.py: error: " + msg, file=sys.stderr)
    sys.exit(2)


def read_trace(path, wanted):
    """{(bus, id): {column: [values]}} from the CSV."""
    series = {}
    try:
        f = open(path, newline="")
    except OSError as e:
        fail("%s: %s" % (path, e.strerror))
    with f:
        reader = csv.DictReader(f)
        if reader.fieldnames != COLUMNS:
            fail("%s: not a trace (expected the columns %s)" % (path, ",".join(COLUMNS)))
        for row in reader:
            sid = int(row["id"])
            if wanted and sid not in wanted:
                continue
            s = series.setdefault((row["bus"], sid), {c: [] for c in COLUMNS})
            for c in COLUMNS:
                v = row[c]
                if c == "bus":
                    s[c].append(v)
                elif c == "duty_pct":
                    s[c].append(float(v))
                else:
                    s[c].append(int(v) if v != "" else None)
    return series


def read_fault_windows(path):
    """[(bus, id or None, fault, kind, start_s, end_s or None)] from a sniffer file."""
    open_faults, windows = {}, []
    try:
        f = open(path)
    except OSError as e:
        fail("%s: %s" % (path, e.strerror))
    with f:
        for line in f:
            try:
                e = json.loads(line)
            except ValueError:
                continue
            ev = e.get("event", "")
            key = (e.get("bus"), e.get("fault"))
            if ev == "fault_added":
                open_faults[key] = (e.get("id"), e.get("kind"), e["t_us"] / 1e6)
            elif ev in ("fault_expired", "fault_removed") and key in open_faults:
                sid, kind, start = open_faults.pop(key)
                windows.append((key[0], sid, key[1], kind, start, e["t_us"] / 1e6))
    for (bus, fid), (sid, kind, start) in open_faults.items():
        windows.append((bus, sid, fid, kind, start, None))
    return windows


def status_bands(ax, t, status):
    """Coloured spans where the status stays the same."""
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or status[i] != status[start]:
            end = t[i] if i < len(t) else t[-1]
            colour = STATUS.get(status[start], ("?", "#eeeeee"))[1]
            ax.axvspan(t[start], end, color=colour, zorder=0, lw=0)
            start = i


def plot_servo(bus, sid, s, windows, out_dir):
    t = [x / 1e6 for x in s["t_us"]]
    panels = [
        ("position (°)", [("position", [p / 10 for p in s["position_ddeg"]], "-"),
                          ("target", [None if p is None else p / 10 for p in s["target_ddeg"]], "--")]),
        ("velocity (°/s)", [("velocity", [v / 10 for v in s["velocity_ddeg_s"]], "-")]),
        ("current (mA)", [("current", s["current_ma"], "-")]),
        ("supply (V)", [("voltage", [v / 1000 for v in s["voltage_mv"]], "-")]),
        ("temperature (°C)", [("winding", [v / 10 for v in s["winding_dc"]], "-"),
                              ("case", [v / 10 for v in s["case_dc"]], "-")]),
    ]
    mine = [w for w in windows if w[0] == bus and (w[1] is None or w[1] == sid)]
    fig, axes = plt.subplots(len(panels) + 1, 1, sharex=True, figsize=(9, 11), dpi=80,
                             gridspec_kw={"height_ratios": [0.35] + [1] * len(panels)})
    strip = axes[0]
    status_bands(strip, t, s["status"])
    strip.set_yticks([])
    strip.set_ylabel("status", fontsize=FONT, rotation=0, ha="right", va="center")
    for ax, (label, lines) in zip(axes[1:], panels):
        for name, ys, style in lines:
            ax.plot(t, [float("nan") if y is None else y for y in ys], style, label=name, lw=1.5)
        ax.set_ylabel(label, fontsize=FONT)
        ax.grid(True, color="#e4e4e4", lw=0.6)
        if len(lines) > 1:
            ax.legend(fontsize=FONT, loc="upper left")
    for ax in axes:
        ax.tick_params(labelsize=FONT)
        for (_, _, fid, kind, start, end) in mine:
            end = end if end is not None else t[-1]
            if ax is not strip:
                ax.axvspan(start, end, facecolor=FAULT_FILL, lw=0, zorder=0)
            ax.axvspan(start, end, zorder=3 if ax is strip else 0.5, **FAULT_HATCH)
    for (_, _, fid, kind, start, end) in mine:
        strip.annotate("%s %s" % (fid, kind), (start, 1.0), xycoords=("data", "axes fraction"),
                       fontsize=FONT, va="bottom")
    axes[-1].set_xlabel("virtual time (s)", fontsize=FONT)
    handles = [Patch(color=STATUS.get(k, ("?", "#eeeeee"))[1], label="%d %s" % (k, STATUS.get(k, ("?",))[0]))
               for k in sorted(set(s["status"]))]
    handles += [Patch(label="%s %s active" % (fid, kind), facecolor=FAULT_FILL, edgecolor=FAULT_HATCH["edgecolor"],
                      hatch="//", lw=0) for (_, _, fid, kind, _, _) in mine]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=FONT, frameon=False,
               title="status bands (Q)" + (" and fault windows" if mine else ""), title_fontsize=FONT)
    fig.suptitle("%s servo %d" % (bus, sid), fontsize=FONT + 2)
    rows = (len(handles) + 3) // 4
    fig.tight_layout(rect=(0, 0.022 * (rows + 1) + 0.01, 1, 1))
    path = os.path.join(out_dir, "trace-%s-%d.png" % (bus, sid))
    fig.savefig(path)
    plt.close(fig)
    return path


def main():
    p = argparse.ArgumentParser(description="Plot an lss-emu --trace CSV: one PNG per servo.")
    p.add_argument("trace", metavar="FILE.csv")
    p.add_argument("--out", metavar="DIR", default=".", help="where the PNGs go (default: .)")
    p.add_argument("--servos", metavar="1,2", default="", help="only these IDs (default: every servo)")
    p.add_argument("--sniff", metavar="FILE.jsonl", help="the run's sniffer file: shade fault windows")
    a = p.parse_args()
    try:
        wanted = {int(x) for x in a.servos.split(",") if x.strip()}
    except ValueError:
        fail("--servos = %s: expected IDs such as 1,2" % a.servos)
    series = read_trace(a.trace, wanted)
    if not series:
        fail("%s: no rows%s" % (a.trace, " for servos " + a.servos if wanted else ""))
    windows = read_fault_windows(a.sniff) if a.sniff else []
    try:
        os.makedirs(a.out, exist_ok=True)
    except OSError as e:
        fail("--out = %s: %s" % (a.out, e.strerror))
    for (bus, sid), s in sorted(series.items()):
        print(plot_servo(bus, sid, s, windows, a.out))


if __name__ == "__main__":
    main()
