"""The E&EC event's warm time at 100 Hz for several commits, measured interleaved on this machine.

    .venv/bin/python bench/compare_commits.py ac57f97 f37aa03^ HEAD [--rounds 2] [--repeats 7]

Each commit's ``src/`` is exported (``git archive``) into a temporary folder and imported from there,
in a fresh process with its own numba cache, so every commit is compiled from its own source. The
commits are measured in turn, round after round, so a drift of the machine spreads over all of
them: run-to-run noise on this virtual machine reaches a third (docs/performance.md). Prints, per
round and commit, the fastest of ``--repeats`` warm runs of ``phevsim.events.eec.run_eec("thesis")``.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TIMER = """
import sys, time
try:
    from phevsim.events.eec import run_eec
except ImportError:   # (a commit before the layout of subpackages)
    from phevsim.eec import run_eec
run_eec("thesis")
best = float("inf")
for _ in range(int(sys.argv[1])):
    t = time.perf_counter()
    run_eec("thesis")
    best = min(best, time.perf_counter() - t)
print(f"{best:.3f}")
"""


def export(commit: str, into: Path) -> Path:
    """The commit's src/ under ``into``; returns the folder to put on PYTHONPATH."""
    archive = into / "src.tar"
    with open(archive, "wb") as f:
        subprocess.run(["git", "-C", str(ROOT), "archive", commit, "src"], stdout=f, check=True)
    with tarfile.open(archive) as t:
        t.extractall(into, filter="data")
    return into / "src"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("commits", nargs="+")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=7)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        srcs = {}
        for c in a.commits:
            sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", c], capture_output=True,
                                 text=True, check=True).stdout.strip()
            d = Path(tmp) / sha
            d.mkdir(exist_ok=True)
            srcs[c] = (sha, export(c, d))
        for r in range(1, a.rounds + 1):
            for c, (sha, src) in srcs.items():
                env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(Path(tmp) / f"cache-{sha}"))
                env.pop("NUMBA_DISABLE_JIT", None)
                out = subprocess.run([sys.executable, "-c", TIMER, str(a.repeats)], env=env, capture_output=True,
                                     text=True)
                if out.returncode != 0:
                    print(f"round {r}  {c} ({sha}): failed: {out.stderr.strip().splitlines()[-1]}")
                    continue
                print(f"round {r}  {c:>10} ({sha})  E&EC warm, fastest of {a.repeats}: {out.stdout.strip()} s",
                      flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
