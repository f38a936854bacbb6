"""A rich progress bar on stderr that is a no-op when disabled (default: only on a terminal)."""
from __future__ import annotations

import sys
from contextlib import contextmanager


class _Null:
    def advance(self, n=1):
        pass

    def update(self, completed=None, total=None):
        pass


class _Task:
    def __init__(self, prog, task):
        self._p, self._t = prog, task

    def advance(self, n=1):
        self._p.advance(self._t, n)

    def update(self, completed=None, total=None):
        kw = {}
        if completed is not None:
            kw["completed"] = completed
        if total is not None:
            kw["total"] = total
        self._p.update(self._t, **kw)


@contextmanager
def progress_bar(description: str, total: float | None, enabled=None):
    """Context manager yielding an object with advance(n) and update(completed=, total=).

    ``enabled``: True/False, None (= only when stderr is a terminal), or a rich Console to draw on.
    """
    console = None
    if enabled is not None and not isinstance(enabled, bool):
        console, enabled = enabled, True
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        yield _Null()
        return
    from rich.console import Console
    from rich.progress import BarColumn, DownloadColumn, Progress, TextColumn, TimeRemainingColumn

    console = console or Console(stderr=True)
    cols = [TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
            TimeRemainingColumn()]
    if description.startswith("reading"):
        cols.insert(3, DownloadColumn())
    with Progress(*cols, console=console, transient=True) as p:
        yield _Task(p, p.add_task(description, total=total))
