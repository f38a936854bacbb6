"""How long a warm ``phevsim gui`` takes to show a UDDS result after Run is pressed.

    .venv/bin/python bench/gui_latency.py [--runs 7] [--vehicle thesis]

Starts the real server (``phevsim gui --port 0``) and headless Chromium (Debian's, through its
chromedriver, as the tests do), runs UDDS once to warm the workers, then presses Run ``--runs``
times. Each time is measured in the page itself (``performance.now()``): from the click to the run's
summary table in the page, and to its speed plot drawn. Prints every run and the median and maximum.
"""
from __future__ import annotations

import argparse
import json
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHROME_FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--no-first-run", "--window-size=1500,1000")

# click Run, then note when the new run's summary table and its drawn speed plot appear
MEASURE_JS = """
const done = arguments[arguments.length - 1];
const n = arguments[0];
const t0 = performance.now();
let tSummary = null;
const check = () => {
  const h = [...document.querySelectorAll('#view h3')].find(e => e.textContent.startsWith('#' + n + ' '));
  if (h && tSummary === null && document.querySelector('#summary-table td[data-key]')) { tSummary = performance.now(); }
  const plot = document.querySelector('#speed-graph .js-plotly-plot');
  const title = plot && plot._fullLayout && plot._fullLayout.title ? plot._fullLayout.title.text || '' : '';
  if (tSummary !== null && title.startsWith('#' + n + ' ') && plot.querySelector('.main-svg') && plot._fullData.length) {
    done({summary_ms: tSummary - t0, plot_ms: performance.now() - t0, status: document.getElementById('status').textContent});
    return true;
  }
  return false;
};
const obs = new MutationObserver(() => { if (check()) obs.disconnect(); });
obs.observe(document.body, {subtree: true, childList: true, characterData: true, attributes: true});
document.getElementById('run').click();
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--vehicle", default="thesis")
    args = ap.parse_args(argv)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    exe = str(Path(sys.executable).with_name("phevsim"))
    server = subprocess.Popen([exe, "gui", "--port", "0"], stdout=subprocess.PIPE, text=True)
    driver = profile = None
    try:
        url = re.search(r"(http://\S+/)", server.stdout.readline()).group(1)
        opts = webdriver.ChromeOptions()
        opts.binary_location = "/usr/bin/chromium"
        for a in CHROME_FLAGS:
            opts.add_argument(a)
        profile = tempfile.mkdtemp(prefix="phevsim-bench-chrome-")
        opts.add_argument(f"--user-data-dir={profile}")
        driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
        driver.set_script_timeout(300)
        driver.get(url)
        t0 = time.monotonic()
        while not (driver.find_elements(By.ID, "run") and driver.find_elements(By.ID, "vehicle-preset")) \
                and time.monotonic() - t0 < 60:
            time.sleep(0.1)
        if args.vehicle != driver.find_element(By.ID, "vehicle-preset").text.strip():
            driver.find_element(By.ID, "vehicle-preset").click()
            [o for o in driver.find_elements(By.CSS_SELECTOR, ".dash-dropdown-options [role=option]")
             if o.text.strip() == args.vehicle][0].click()
            time.sleep(1)
        times = []
        for k in range(args.runs + 1):          # the first run warms the workers (and may compile)
            r = driver.execute_async_script(MEASURE_JS, k + 1)
            label = "warm-up" if k == 0 else f"run {k}"
            print(f"{label}: summary shown {r['summary_ms'] / 1000:.3f} s, plot drawn {r['plot_ms'] / 1000:.3f} s "
                  f"after the click ({r['status']})", flush=True)
            if k:
                times.append(r)
            time.sleep(0.5)
        s = [r["summary_ms"] / 1000 for r in times]
        p = [r["plot_ms"] / 1000 for r in times]
        print(json.dumps({"vehicle": args.vehicle, "cycle": "udds", "runs": len(times),
                          "summary_median_s": round(statistics.median(s), 3), "summary_max_s": round(max(s), 3),
                          "plot_median_s": round(statistics.median(p), 3), "plot_max_s": round(max(p), 3)}))
        return 0
    finally:
        if driver is not None:
            driver.quit()
        server.terminate()
        server.wait(timeout=20)
        if profile is not None:
            shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
