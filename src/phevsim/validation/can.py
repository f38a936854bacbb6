"""CAN logs (.asc, .blf, candump .log) decoded with a DBC: python-can reads the frames, cantools
gives the signal definitions, and the signals are decoded vectorised per message (numpy), which is
checked against cantools' own decoder in the tests."""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ._progress import progress_bar

CAN_SUFFIXES = {".asc": "asc", ".blf": "blf", ".log": "candump", ".candump": "candump"}


def load_dbc(paths):
    """A cantools database from one or more DBC files (InputError naming the file if one is bad)."""
    import cantools

    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    paths = [Path(p) for p in paths]
    if not paths:
        raise InputError("a CAN log needs a DBC: give dbc= or 'dbc:' in the channel map")
    db = None
    for p in paths:
        if not p.is_file():
            raise InputError(f"{p}: DBC file not found")
        try:
            if db is None:
                db = cantools.database.load_file(str(p), database_format="dbc", strict=False)
            else:
                db.add_dbc_file(str(p))
        except Exception as e:  # cantools raises many kinds
            msg = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise InputError(f"{p}: not a valid DBC ({msg})") from None
    return db


@dataclass
class SignalRef:
    message: object   # cantools Message
    signal: object    # cantools Signal

    @property
    def key(self):
        return (self.message.frame_id, bool(self.message.is_extended_frame))


def find_signal(db, name: str, where: str) -> SignalRef:
    """A DBC signal by ``SIGNAL`` or ``MESSAGE.SIGNAL`` (InputError if missing or ambiguous)."""
    if "." in name:
        mname, sname = name.split(".", 1)
        try:
            msg = db.get_message_by_name(mname)
        except KeyError:
            raise InputError(f"{where}: no message '{mname}' in the DBC") from None
        for s in msg.signals:
            if s.name == sname:
                return SignalRef(msg, s)
        raise InputError(f"{where}: message '{mname}' has no signal '{sname}'")
    hits = [SignalRef(m, s) for m in db.messages for s in m.signals if s.name == name]
    if not hits:
        raise InputError(f"{where}: no signal '{name}' in the DBC")
    if len(hits) > 1:
        raise InputError(f"{where}: signal '{name}' is in several messages "
                         f"({', '.join(h.message.name for h in hits)}); write MESSAGE.SIGNAL")
    return hits[0]


class _CountingText:
    """Text file wrapper that counts the characters read (for the progress bar)."""

    def __init__(self, f):
        self._f, self.pos = f, 0

    def __iter__(self):
        return self

    def __next__(self):
        line = self._f.readline()
        if not line:
            raise StopIteration
        self.pos += len(line)
        return line

    def readline(self, *a):
        line = self._f.readline(*a)
        self.pos += len(line)
        return line

    def close(self):
        self._f.close()

    @property
    def closed(self):
        return self._f.closed


def _reader(path: Path, kind: str):
    import can

    if kind == "blf":
        f = open(path, "rb")
        try:
            return can.BLFReader(f), f, (lambda: f.tell())
        except Exception as e:
            f.close()
            raise InputError(f"{path}: not a BLF file ({e})") from None
    f = open(path, "r", encoding="utf-8", errors="replace")
    w = _CountingText(f)
    r = can.ASCReader(w) if kind == "asc" else can.CanutilsLogReader(w)
    return r, f, (lambda: w.pos)


def read_frames(path, kind: str, wanted: set | None = None, channel=None, progress=None):
    """Frames of a CAN log grouped by (frame id, extended): {key: (timestamps, data uint8[N, L], dlc[N])}.

    ``wanted``: keys to keep (others are skipped, but still count for the first timestamp);
    ``channel``: keep only frames of this bus channel (as python-can reports it). Also returns the
    timestamp of the first frame of any kind and the number of frames read.
    """
    path = Path(path)
    reader, fh, pos = _reader(path, kind)
    total = max(path.stat().st_size, 1)
    ts: dict = {}
    data: dict = {}
    t_first = None
    n = 0
    try:
        with progress_bar(f"reading {path.name}", total, progress) as bar:
            it = iter(reader)
            while True:
                try:
                    msg = next(it)
                except StopIteration:
                    break
                except Exception as e:  # a malformed line / object
                    raise InputError(f"{path}: cannot parse CAN frame after frame {n} ({type(e).__name__}: {e})") from None
                n += 1
                if t_first is None:
                    t_first = msg.timestamp
                if (n & 0x3FFF) == 0:
                    bar.update(completed=min(pos(), total))
                if msg.is_error_frame or msg.is_remote_frame:
                    continue
                if channel is not None and str(msg.channel) != str(channel):
                    continue
                key = (msg.arbitration_id, bool(msg.is_extended_id))
                if wanted is not None and key not in wanted:
                    continue
                lst = ts.get(key)
                if lst is None:
                    ts[key] = lst = []
                    data[key] = []
                lst.append(msg.timestamp)
                data[key].append(bytes(msg.data))
            bar.update(completed=total)
    finally:
        fh.close()
    out = {}
    for key, tl in ts.items():
        dl = data[key]
        dlc = np.fromiter((len(d) for d in dl), dtype=np.int64, count=len(dl))
        width = int(dlc.max()) if dlc.size else 0
        width = max(width, 8)
        if dlc.size and np.all(dlc == width):
            arr = np.frombuffer(b"".join(dl), dtype=np.uint8).reshape(-1, width)
        else:
            arr = np.zeros((len(dl), width), dtype=np.uint8)
            for i, d in enumerate(dl):
                arr[i, :len(d)] = np.frombuffer(d, dtype=np.uint8)
        out[key] = (np.asarray(tl, dtype=float), arr, dlc)
    return out, t_first, n


def _combine(data: np.ndarray, b0: int, nb: int, big: bool) -> np.ndarray:
    """nb (<= 8) bytes from byte b0 as an unsigned integer, little- or big-endian."""
    word = np.zeros(data.shape[0], dtype=np.uint64)
    for j in range(nb):
        byte = data[:, b0 + j].astype(np.uint64)
        sh = (nb - 1 - j) if big else j
        word |= byte << np.uint64(8 * sh)
    return word


def raw_values(sig, data: np.ndarray, dlc: np.ndarray):
    """Raw (unscaled) values of a cantools signal for every frame, vectorised; NaN where the frame is
    too short to hold the signal. Returns a float array, or None if the layout needs the slow path."""
    n = int(sig.length)
    if sig.byte_order == "little_endian":
        lsb = int(sig.start)
        b0, b1 = lsb // 8, (lsb + n - 1) // 8
        nb = b1 - b0 + 1
        if nb > 8 or b1 >= data.shape[1]:
            return None
        word = _combine(data, b0, nb, big=False) >> np.uint64(lsb % 8)
        last_byte = b1
    else:
        msb_lin = (sig.start // 8) * 8 + (7 - sig.start % 8)
        lsb_lin = msb_lin + n - 1
        b0, b1 = msb_lin // 8, lsb_lin // 8
        nb = b1 - b0 + 1
        if nb > 8 or b1 >= data.shape[1]:
            return None
        word = _combine(data, b0, nb, big=True) >> np.uint64(7 - lsb_lin % 8)
        last_byte = b1
    if n < 64:
        word &= np.uint64((1 << n) - 1)
    if sig.is_float:
        if n == 32:
            vals = word.astype(np.uint32).view(np.float32).astype(float)
        elif n == 64:
            vals = word.view(np.float64).copy()
        else:
            return None
    elif sig.is_signed:
        if n == 64:
            vals = word.view(np.int64).astype(float)
        else:
            sw = word.astype(np.int64)
            sw = np.where(sw >= (1 << (n - 1)), sw - (1 << n), sw)
            vals = sw.astype(float)
    else:
        vals = word.astype(float)
    short = dlc <= last_byte
    if short.any():
        vals = vals.copy()
        vals[short] = np.nan
    return vals


def _slow_values(db_msg, sig, data, dlc):
    out = np.full(data.shape[0], np.nan)
    for i in range(data.shape[0]):
        try:
            d = db_msg.decode(bytes(data[i, :dlc[i]]), decode_choices=False, scaling=False, allow_truncated=True)
        except Exception:
            continue
        v = d.get(sig.name)
        if v is not None:
            out[i] = float(v)
    return out


def decode_signal(ref: SignalRef, frames) -> tuple[np.ndarray, np.ndarray]:
    """(timestamps, physical values) of one DBC signal from the frames of its message.

    Physical = raw * factor + offset (the DBC's). Multiplexed signals keep only the frames whose
    multiplexer selects them.
    """
    t, data, dlc = frames
    sig, msg = ref.signal, ref.message
    raw = raw_values(sig, data, dlc)
    if raw is None:
        raw = _slow_values(msg, sig, data, dlc)
    keep = np.isfinite(raw)
    if sig.multiplexer_ids:
        mux = next(s for s in msg.signals if s.name == sig.multiplexer_signal)
        sel = raw_values(mux, data, dlc)
        if sel is None:
            sel = _slow_values(msg, mux, data, dlc)
        keep &= np.isin(sel, np.asarray(sig.multiplexer_ids, dtype=float))
    phys = raw * float(sig.scale) + float(sig.offset)
    return t[keep], phys[keep]
