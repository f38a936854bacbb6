"""Server-side state of the GUI: one :class:`Session` per browser page, its runs and its uploads.

A page gets a session id (kept in the page's ``dcc.Store``); everything else stays on the server:
the runs of that session (at most :data:`MAX_RUNS_PER_SESSION`, the oldest dropped first), its
uploaded files and its vehicle edits. At most :data:`MAX_SESSIONS` sessions are kept (the one
seen longest ago is dropped with its runs and files), and the time series of all kept runs
together stay under :data:`MAX_KEPT_BYTES` (the oldest runs of any session go first, never the
newest of a session).

Uploads are written only inside the server's temporary folder (one sub-folder per session, one per
upload, the file under its own base name with unsafe characters replaced), which is removed when
the server stops.
"""
from __future__ import annotations

import base64
import binascii
import itertools
import re
import shutil
import tempfile
import threading
import time
import uuid
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

MAX_RUNS_PER_SESSION = 8
MAX_SESSIONS = 16
MAX_KEPT_BYTES = 6 * 2**30
MAX_UPLOAD_BYTES = 100 * 10**6      # 100 MB, decimal as file managers show it


class UploadError(ValueError):
    """An upload that was refused: the one-line message names the file."""


@dataclass
class Run:
    """A finished run of a session: the worker's payload plus its number and label."""
    id: str
    n: int
    label: str
    kind: str
    params: dict
    payload: dict
    finished: float = field(default_factory=time.time)

    @property
    def nbytes(self) -> int:
        df = self.payload.get("timeseries")
        return int(df.memory_usage(index=False).sum()) if df is not None else 0

    @property
    def summary(self):
        return self.payload.get("summary")

    @property
    def timeseries(self):
        return self.payload.get("timeseries")


@dataclass
class Session:
    id: str
    folder: Path
    runs: "OrderedDict[str, Run]" = field(default_factory=OrderedDict)
    uploads: dict = field(default_factory=dict)     # token -> (path, original name)
    vehicle: dict = field(default_factory=dict)     # {"source": ..., "edits": {...}} (see app)
    validation_files: dict = field(default_factory=dict)   # "log" | "map" | "dbc" -> upload token
    job: dict | None = None                        # the page's job: its id, kind, label, purpose
    validation: dict | None = None                 # the last comparison with a measured log
    final: tuple | None = None                     # (job id, the page's outputs that finished it)
    seen: float = field(default_factory=time.monotonic)
    dropped: int = 0                               # runs dropped to stay within the limits
    _n: itertools.count = field(default_factory=lambda: itertools.count(1))

    def next_n(self) -> int:
        return next(self._n)


def safe_name(name: str) -> str:
    """The base name of an uploaded file, with anything but letters, digits, ``.-_`` replaced."""
    base = re.split(r"[\\/]", str(name or "upload"))[-1]
    base = re.sub(r"[^A-Za-z0-9._-]", "_", base).lstrip(".")
    return base[:120] or "upload"


def decode_upload(contents: str, filename: str, limit: int = MAX_UPLOAD_BYTES) -> bytes:
    """The bytes of a ``dcc.Upload`` data URL, refusing one over ``limit`` before decoding it."""
    if not contents or "," not in contents:
        raise UploadError(f"{filename}: the upload is empty or was not read")
    b64 = contents.split(",", 1)[1]
    size = len(b64) * 3 // 4
    if size > limit:
        raise UploadError(f"{filename}: {size / 1e6:.1f} MB, over the {limit / 1e6:.0f} MB upload limit; "
                          "nothing was uploaded")
    try:
        return base64.b64decode(b64, validate=True)
    except (binascii.Error, ValueError):
        raise UploadError(f"{filename}: the upload could not be decoded") from None


class SessionStore:
    """All sessions of one server (thread-safe)."""

    def __init__(self, root: Path | None = None, max_sessions: int = MAX_SESSIONS,
                 max_runs: int = MAX_RUNS_PER_SESSION, max_bytes: int = MAX_KEPT_BYTES, on_drop=None):
        self.root = Path(root) if root is not None else Path(tempfile.mkdtemp(prefix="phevsim-gui-"))
        self.max_sessions, self.max_runs, self.max_bytes = max_sessions, max_runs, max_bytes
        self.on_drop = on_drop          # called with a session's id when it is dropped
        self.lock = threading.RLock()
        self.sessions: "OrderedDict[str, Session]" = OrderedDict()
        self._uploads = itertools.count(1)
        self._runs = itertools.count(1)

    @staticmethod
    def new_id() -> str:
        return uuid.uuid4().hex

    def get(self, sid: str) -> Session:
        """The session ``sid`` (created when first seen); marks it as the most recently seen."""
        if not isinstance(sid, str) or not re.fullmatch(r"[0-9a-f]{32}", sid):
            raise KeyError("not a session id")
        with self.lock:
            s = self.sessions.get(sid)
            if s is None:
                folder = self.root / f"s-{sid}"
                s = Session(sid, folder)
                self.sessions[sid] = s
                while len(self.sessions) > self.max_sessions:
                    old_id, _ = next(iter(self.sessions.items()))
                    self.drop(old_id)
            self.sessions.move_to_end(sid)
            s.seen = time.monotonic()
            return s

    def drop(self, sid: str):
        with self.lock:
            s = self.sessions.pop(sid, None)
        if s is None:
            return
        if self.on_drop is not None:
            self.on_drop(sid)
        shutil.rmtree(s.folder, ignore_errors=True)

    def save_upload(self, sid: str, contents: str, filename: str, kind: str,
                    limit: int = MAX_UPLOAD_BYTES) -> tuple[str, Path]:
        """Write an upload into the session's folder for ``kind`` (vehicles, cycles, validation: files of
        one kind sit together, so a vehicle's ``base:`` or a channel map's ``dbc:`` finds a file uploaded
        beside it); returns (token, path). A later upload of the same name replaces the earlier one."""
        if not re.fullmatch(r"[a-z]+", kind):
            raise ValueError(f"bad upload kind {kind!r}")
        data = decode_upload(contents, filename, limit)
        s = self.get(sid)
        with self.lock:
            token = f"u{next(self._uploads)}"
        folder = s.folder / kind
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / safe_name(filename)
        path.write_bytes(data)
        with self.lock:
            s.uploads[token] = (path, str(filename))
        return token, path

    def upload_path(self, sid: str, token) -> Path | None:
        s = self.get(sid)
        hit = s.uploads.get(token) if isinstance(token, str) else None
        return hit[0] if hit else None

    def add_run(self, sid: str, kind: str, label: str, params: dict, payload: dict) -> Run:
        s = self.get(sid)
        with self.lock:
            n = s.next_n()
            run = Run(f"r{next(self._runs)}", n, f"#{n} {label}", kind, params, payload)
            s.runs[run.id] = run
            while len(s.runs) > self.max_runs:
                s.runs.popitem(last=False)
                s.dropped += 1
            self._trim_bytes(keep=run)
            return run

    def _trim_bytes(self, keep: Run):
        """Drop the oldest runs of all sessions until the kept time series fit in ``max_bytes``."""
        def total():
            return sum(r.nbytes for s in self.sessions.values() for r in s.runs.values())
        while total() > self.max_bytes:
            cands = [(r.finished, s, r) for s in self.sessions.values() for r in s.runs.values()
                     if r is not keep and r is not next(reversed(s.runs.values()))]
            if not cands:
                return
            _, s, r = min(cands, key=lambda c: c[0])
            del s.runs[r.id]
            s.dropped += 1

    def cleanup(self):
        with self.lock:
            self.sessions.clear()
        shutil.rmtree(self.root, ignore_errors=True)
