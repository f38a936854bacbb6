"""End-to-end tests of ``phevsim gui`` in headless Chromium, driven by selenium.

The server is the real command (``phevsim gui --port 0``) in its own process; the browser is
Debian's ``/usr/bin/chromium`` through ``/usr/bin/chromedriver`` (given explicitly, so Selenium
Manager, which needs the network, is never used). With ``PHEVSIM_GUI_SCREENSHOTS=DIR`` the tests
also write the screenshots of docs/gui.md into DIR (``scripts/gui_screenshots.py`` does that).
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
CHROME_FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--no-first-run", "--window-size=1500,1000")
# the first start of a worker on a fresh machine compiles the simulation (about 30 s on 2 busy cores)
RUN_TIMEOUT_S = 240
# how long a view may take to appear after its job finished (a loaded 2-core machine renders a 100 Hz
# E&EC's figures in tens of seconds; a view that never appears still fails)
VIEW_TIMEOUT_S = 90
SCREENSHOTS = os.environ.get("PHEVSIM_GUI_SCREENSHOTS")


def phevsim_exe() -> str:
    return str(Path(sys.executable).with_name("phevsim"))


@pytest.fixture(scope="session")
def gui_url():
    """A running ``phevsim gui`` on a free port; its address."""
    if not (Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()):
        pytest.fail(f"{CHROMIUM} and {CHROMEDRIVER} are needed (Debian packages chromium, chromium-driver; "
                    ".ci/run installs them)")
    proc = subprocess.Popen([phevsim_exe(), "gui", "--port", "0", "--workers", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    m = re.search(r"(http://127\.0\.0\.1:\d+/)", line)
    if not m:
        proc.kill()
        pytest.fail(f"phevsim gui did not print its address: {line!r} {proc.stderr.read()[-2000:]}")
    yield m.group(1)
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


class Page:
    """A browser page of the GUI with the few actions the tests need."""

    def __init__(self, driver, download_dir: Path):
        self.d = driver
        self.download_dir = download_dir

    # ---- finding and waiting
    def by_id(self, id_, timeout=20):
        """The element ``id_`` (waiting for it: some components load on demand)."""
        from selenium.webdriver.common.by import By
        hits = self.d.find_elements(By.ID, id_)
        return hits[0] if hits else self.wait(lambda: self.d.find_elements(By.ID, id_), timeout, f"#{id_}")[0]

    def css(self, sel):
        from selenium.webdriver.common.by import By
        return self.d.find_elements(By.CSS_SELECTOR, sel)

    def wait(self, predicate, timeout=VIEW_TIMEOUT_S, what="condition"):
        t0 = time.monotonic()
        last = None
        while time.monotonic() - t0 < timeout:
            try:
                v = predicate()
                if v:
                    return v
            except Exception as e:   # noqa: BLE001 - an element not there yet
                last = e
            time.sleep(0.05)
        raise AssertionError(f"timed out after {timeout} s waiting for {what} (last: {last!r})")

    def text(self, id_):
        return self.by_id(id_).text

    def wait_text(self, id_, pattern, timeout=VIEW_TIMEOUT_S):
        return self.wait(lambda: re.search(pattern, self.text(id_)), timeout, f"#{id_} to show {pattern!r}")

    # ---- actions
    def type_into(self, element, text):
        """Types ``text`` over the field's content, then Enter. A number field the page re-renders between
        keystrokes (its callback answering "0." while "0.8" is typed, on a loaded machine) can lose the
        first ones: the field is read back and typed again, up to three times, until it holds the text."""
        from selenium.webdriver.common.keys import Keys
        for _ in range(3):
            element.click()
            element.send_keys(Keys.CONTROL, "a")
            element.send_keys(Keys.DELETE)
            element.send_keys(str(text))
            if element.get_attribute("value") == str(text):
                break
            time.sleep(0.5)
        element.send_keys(Keys.ENTER)

    def set(self, id_, text):
        self.type_into(self.by_id(id_), text)

    def param(self, path):
        """The editor's field ``path`` (its section is opened first when it is not shown)."""
        sel = f'[id*=\'"path":"{path}"\'][id*=\'"type":"param"\']'
        if not self.css(sel):
            section = path.split(".", 1)[0] if "." in path else "general"
            opened = self.by_id("editor-section").text.split(" (")[0]
            if opened != section:
                label = [o for o in self.section_labels() if o.split(" (")[0] == section][0]
                self.choose("editor-section", label)
        return self.wait(lambda: self.css(sel), 20, f"the field {path}")[0]

    def section_labels(self):
        self.by_id("editor-section").click()
        labels = [o.text.strip() for o in self.wait(lambda: self.css(".dash-dropdown-options [role=option]"), 10,
                                                      "the sections")]
        from selenium.webdriver.common.keys import Keys
        self.d.find_element("css selector", "body").send_keys(Keys.ESCAPE)
        return labels

    def param_error(self, path):
        return self.css(f'[id*=\'"path":"{path}"\'][id*=\'"type":"param-error"\']')[0]

    def choose(self, id_, label):
        """Pick ``label`` in the dropdown ``id_``."""
        self.by_id(id_).click()
        search = self.css(".dash-dropdown-search")
        if search:
            search[0].send_keys(label)
        opt = self.wait(lambda: [o for o in self.css(".dash-dropdown-options [role=option]")
                                 if o.text.strip() == label], 10, f"option {label!r} of #{id_}")[0]
        self.d.execute_script("arguments[0].scrollIntoView({block: 'center'}); arguments[0].click();", opt)
        self.wait(lambda: label in self.by_id(id_).text, 10, f"#{id_} to show {label!r}")

    def radio(self, name, value):
        el = self.css(f'input[name="{name}"][value="{value}"]')[0]
        self.d.execute_script("arguments[0].closest('label').click()", el)

    def tab(self, label):
        from selenium.webdriver.common.by import By
        t = [e for e in self.d.find_elements(By.CSS_SELECTOR, "#tabs .tab") if e.text.strip() == label]
        if not t:
            t = [e for e in self.d.find_elements(By.CSS_SELECTOR, "#tabs > div") if e.text.strip() == label]
        t[0].click()

    def upload(self, box_id, path):
        """Give a file to the dcc.Upload ``box_id`` (its hidden file input)."""
        inp = self.wait(lambda: self.css(f"#{box_id} input[type=file]"), VIEW_TIMEOUT_S, f"the upload box {box_id}")[0]
        inp.send_keys(str(path))

    def run_and_wait(self, button="run", timeout=RUN_TIMEOUT_S):
        """Press Run (or ``button``) and wait until the job has finished; returns the status line."""
        old = self.text("status")
        self.by_id(button).click()
        done = re.compile(r"done in|failed|cancelled")
        self.wait(lambda: (self.text("status") != old and done.search(self.text("status")))
                  or self.text("run-error") or self.text("val-msg"), timeout, "the job to finish")
        return self.text("status")

    def run_summary(self, timeout=VIEW_TIMEOUT_S) -> dict:
        """Run, wait for the run's own summary (its title is the run's label) and return it."""
        status = self.run_and_wait()
        assert "done in" in status, (status, self.text("run-error"))
        label = status.split(": done in")[0]
        self.wait(lambda: any(h.text == label for h in self.css("#view h3")) and self.summary(), timeout,
                  f"the summary of {label}")
        return self.summary()

    def n_runs(self) -> int:
        m = re.match(r"(\d+) of at most", self.text("runs-info"))
        return int(m.group(1)) if m else 0

    def cells(self, table_id) -> list[tuple]:
        """[(data-run, data-key, text)] of the cells of a table that carry a key, read in one go (a
        table the page redraws meanwhile cannot leave stale elements)."""
        return [tuple(c) for c in self.d.execute_script(
            "return [...document.querySelectorAll(arguments[0])].map("
            "c => [c.getAttribute('data-run'), c.getAttribute('data-key'), c.innerText.trim()]);",
            f"#{table_id} td[data-key]")]

    def summary(self) -> dict:
        """{key: text shown} of the summary table."""
        return {k: t for _, k, t in self.cells("summary-table")}

    def shot(self, name):
        if SCREENSHOTS:
            Path(SCREENSHOTS).mkdir(parents=True, exist_ok=True)
            time.sleep(0.4)      # let plotly finish drawing
            self.d.save_screenshot(str(Path(SCREENSHOTS) / f"gui_{name}.png"))


@pytest.fixture(scope="session")
def browser_factory():
    """make() -> a fresh headless Chromium Page (each with its own profile and download folder)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    drivers, profiles = [], []

    def make(url):
        prof = Path(tempfile.mkdtemp(prefix="phevsim-gui-chrome-"))
        profiles.append(prof)
        downloads = prof / "downloads"
        downloads.mkdir()
        opts = webdriver.ChromeOptions()
        opts.binary_location = CHROMIUM
        for a in CHROME_FLAGS:
            opts.add_argument(a)
        opts.add_argument(f"--user-data-dir={prof / 'profile'}")
        opts.add_experimental_option("prefs", {"download.default_directory": str(downloads),
                                               "download.prompt_for_download": False})
        d = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
        d.execute_cdp_cmd("Page.setDownloadBehavior", {"behavior": "allow", "downloadPath": str(downloads)})
        drivers.append(d)
        d.get(url)
        page = Page(d, downloads)
        page.wait(lambda: page.css("#run") and page.css('[id*=\'"type":"param"\']'), 60, "the page to load")
        return page

    yield make
    for d in drivers:
        d.quit()
    for prof in profiles:
        shutil.rmtree(prof, ignore_errors=True)
