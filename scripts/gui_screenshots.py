"""Write the screenshots of docs/gui.md (docs/img/gui_*.png) from the GUI's browser tests.

    .venv/bin/python scripts/gui_screenshots.py [--out docs/img]

Runs tests/gui/test_gui_e2e.py (headless Chromium, as in CI) with PHEVSIM_GUI_SCREENSHOTS set, so
every picture is of a page the tests have just checked; then says which ones were written.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VIEWS = ("vehicle", "field_error", "summary", "timeseries", "maps", "soc", "audit", "event_performance",
         "event_eec", "event_four_cycle", "compare", "validation", "downloads", "running", "trace_miss")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "img"), help="folder for gui_*.png (default docs/img)")
    args = ap.parse_args(argv)
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PHEVSIM_GUI_SCREENSHOTS=str(out))
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:xdist", "-p", "no:cacheprovider",
                        str(ROOT / "tests" / "gui" / "test_gui_e2e.py")], cwd=ROOT, env=env)
    missing = [v for v in VIEWS if not (out / f"gui_{v}.png").exists()]
    for v in VIEWS:
        if v not in missing:
            print(f"wrote {out / f'gui_{v}.png'}")
    if missing:
        print(f"missing: {', '.join(missing)}", file=sys.stderr)
    return r.returncode or (1 if missing else 0)


if __name__ == "__main__":
    sys.exit(main())
