"""Run phevsim's installed entry point in a subprocess, as a user does (real exit code, real stderr)."""
import functools
import os
import subprocess
import sys
from pathlib import Path


def _entry_point():
    exe = Path(sys.executable).parent / "phevsim"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "phevsim.cli"]


@functools.lru_cache(maxsize=None)
def _cli(args: tuple, cwd: str | None = None):
    env = dict(os.environ)
    env["COLUMNS"] = "80"  # an ordinary terminal width, whatever the test runner's is
    env.pop("NUMBA_DISABLE_JIT", None)
    r = subprocess.run(_entry_point() + list(args), capture_output=True, text=True, timeout=600, env=env,
                       cwd=cwd)
    return r.returncode, r.stdout, r.stderr


def cli(*args, cwd=None):
    """(exit code, stdout, stderr) of ``phevsim ARGS``."""
    return _cli(tuple(str(a) for a in args), None if cwd is None else str(cwd))
