"""bench/dashboard/plots.py: which plot library keeps the servo panel smooth
(10 Hz x 4 charts x 60 s). Opens plots.html in headless Chromium and prints the
cost of one update (a point on every series of the 4 charts, redrawn) for
Chart.js 3.9 and dygraphs, measured alternately in one run, and their ratio.
Run: /usr/bin/python3 bench/dashboard/plots.py [updates]."""

import json
import os
import sys
import tempfile

from selenium import webdriver
from selenium.webdriver.chrome.service import Service

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--allow-file-access-from-files", "--window-size=1280,800"]


def main():
    updates = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    opts = webdriver.ChromeOptions()
    for f in FLAGS:
        opts.add_argument(f)
    opts.add_argument("--user-data-dir=" + tempfile.mkdtemp(prefix="lss-plotbench-"))
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        d.get("file://" + os.path.join(os.path.dirname(os.path.abspath(__file__)), "plots.html") +
              "?updates=%d" % updates)
        d.set_script_timeout(600)
        d.execute_script("window.run()")
        r = d.execute_script("return window.result")
    finally:
        d.quit()
    print(json.dumps(r, indent=1))
    print("dygraphs/chartjs median ratio: %.2f" % (r["dygraphs"]["median_ms"] / r["chartjs"]["median_ms"]))


if __name__ == "__main__":
    main()
