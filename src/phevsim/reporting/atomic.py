"""Atomic file writes: nothing a user had is lost to a half-written file.

Every file phevsim writes goes first to a temporary name in the same folder
(``.NAME.partial-PID.SUFFIX``, the suffix kept so that writers that read it still know the format),
and is renamed over the target with :func:`os.replace` only once it is complete. ``os.replace`` is
atomic on one file system, so a reader sees either the earlier file, byte for byte, or the new one;
an interrupted or failed write (Ctrl-C, a full disk, an error in the writer) removes the temporary
file and leaves the earlier one as it was.
"""
from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path


def partial_name(path: Path) -> Path:
    return path.with_name(f".{path.stem}.partial-{os.getpid()}{path.suffix}")


@contextmanager
def atomic_path(path):
    """``with atomic_path(p) as tmp: write(tmp)``: the file appears at ``p`` only when the block ends
    without an exception (KeyboardInterrupt included: then ``p`` is left untouched)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = partial_name(path)
    try:
        yield tmp
        if tmp.exists():
            os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise


def write_text(path, text: str, encoding: str = "utf-8") -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding=encoding)
    return Path(path)


def write_bytes(path, data: bytes) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_frame(df, path) -> Path:
    """A DataFrame as .parquet (by the suffix) or CSV, atomically."""
    path = Path(path)
    with atomic_path(path) as tmp:
        if path.suffix.lower() == ".parquet":
            df.to_parquet(tmp)
        else:
            df.to_csv(tmp, index=False)
    return path
