"""bench/dashboard/wire.py: is the dashboard smooth under a full-speed host?
Starts lss-emu (18 servos at 921600 baud, the 4-DOF arm's physics off: the
generated horns), opens the dashboard in headless Chromium, and records the
page's animation-frame intervals and the wire monitor's lines for N seconds
three times in one run: with the bus idle; with a host loop querying #<id>QD
round robin as fast as the replies come; and the same host with the monitor
paused (the machine's load without the monitor's drawing). Prints all three.
Run: /usr/bin/python3 bench/dashboard/wire.py [seconds] (LSS_EMU or build/lss-emu)."""

import json
import os
import subprocess
import sys
import tempfile
import threading
import time

import serial
from selenium import webdriver
from selenium.webdriver.chrome.service import Service

HERE = os.path.dirname(os.path.abspath(__file__))
BIN = os.environ.get("LSS_EMU", os.path.join(HERE, "..", "..", "build", "lss-emu"))
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--window-size=1280,800"]

# Records rAF intervals and wire-monitor lines added, for arguments[0] ms, then calls back.
MEASURE = """
const done = arguments[arguments.length - 1], ms = arguments[0];
const lines = document.querySelector('[data-pane="wire"] [data-lines]');
let added = 0;
const mo = new MutationObserver((rs) => { for (const r of rs) added += r.addedNodes.length; });
mo.observe(lines, { childList: true });
const iv = []; let last = performance.now(); const end = last + ms;
function f(now) {
  iv.push(now - last); last = now;
  if (now < end) requestAnimationFrame(f);
  else { mo.disconnect(); iv.sort((a, b) => a - b);
         done({ frames: iv.length, p50_ms: iv[Math.floor(iv.length / 2)], p99_ms: iv[Math.floor(iv.length * 0.99)],
                max_ms: iv[iv.length - 1], long_frames: iv.filter((x) => x > 50).length, lines_per_s: added / (ms / 1000),
                held: lines.childElementCount }); }
}
requestAnimationFrame(f);
"""


def host_loop(path, stop, counter):
    port = serial.Serial(path, 921600, timeout=0.05)
    k = 0
    while not stop.is_set():
        sid = 1 + k % 18
        k += 1
        port.write(b"#%dQD\r" % sid)
        port.read_until(b"\r")
        counter[0] += 1
    port.close()


def main():
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 10
    work = tempfile.mkdtemp(prefix="lss-wirebench-")
    pty = os.path.join(work, "tty")
    d = subprocess.Popen([BIN, "--pty", pty, "--servos", "1-18", "--baud", "921600", "--control", "127.0.0.1:0",
                          "--state-dir", os.path.join(work, "state"), "--boot-delay", "0.3"],
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    ready = json.loads(d.stdout.readline().decode()[len("READY "):])
    opts = webdriver.ChromeOptions()
    for f in FLAGS:
        opts.add_argument(f)
    opts.add_argument("--user-data-dir=" + os.path.join(work, "profile"))
    b = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        b.get(ready["control"] + "/")
        time.sleep(3)
        b.set_script_timeout(seconds + 30)
        idle = b.execute_async_script(MEASURE, seconds * 1000)
        stop, counter = threading.Event(), [0]
        t = threading.Thread(target=host_loop, args=(pty, stop, counter))
        t.start()
        time.sleep(1)
        c0 = counter[0]
        busy = b.execute_async_script(MEASURE, seconds * 1000)
        busy["host_round_trips_per_s"] = (counter[0] - c0) / seconds
        # The same host with the monitor paused: what the machine's load costs without the page's drawing.
        b.execute_script('document.querySelector(\'[data-pane="wire"] [data-action="pause"]\').click()')
        c0 = counter[0]
        paused = b.execute_async_script(MEASURE, seconds * 1000)
        paused["host_round_trips_per_s"] = (counter[0] - c0) / seconds
        stop.set()
        t.join()
    finally:
        b.quit()
        d.terminate()
        d.wait()
    print(json.dumps({"idle": idle, "full_speed_host": busy, "full_speed_host_monitor_paused": paused}, indent=1))
    print("frame interval p99 busy/idle: %.2f, busy/paused: %.2f" % (busy["p99_ms"] / idle["p99_ms"],
                                                                  busy["p99_ms"] / paused["p99_ms"]))


if __name__ == "__main__":
    main()
