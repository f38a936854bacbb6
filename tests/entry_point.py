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


def one_line_error(rc: int, stderr: str, *named) -> str:
    """The single stderr line of a refused command: exit code 2, one non-empty line starting
    ``phevsim: error:``, no traceback, naming every string of ``named``; returns the line. For a
    subprocess (``cli(...)``) and a CliRunner result (``r.exit_code, r.stderr``) alike."""
    assert rc == 2, (rc, stderr)
    assert "Traceback" not in stderr, stderr
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("phevsim: error:"), stderr
    for n in named:
        assert str(n) in lines[0], (n, lines[0])
    return lines[0]
