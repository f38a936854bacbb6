"""CAN logs (.asc, .blf, candump .log) decoded with a DBC: python-can reads the frames (BLF; ASC
and candump through a vectorised numpy parser that gives python-can's result, see read_frames),
cantools gives the signal definitions, and the signals are decoded vectorised per message (numpy), which is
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


def _frame_key(msg, channel, wanted):
    """(arbitration id, extended) of a data frame to keep, or None (error/remote frame, other
    channel, or an id nobody asked for)."""
    if msg.is_error_frame or msg.is_remote_frame:
        return None
    if channel is not None and str(msg.channel) != str(channel):
        return None
    key = (msg.arbitration_id, bool(msg.is_extended_id))
    if wanted is not None and key not in wanted:
        return None
    return key


def read_frames(path, kind: str, wanted: set | None = None, channel=None, progress=None, fast=None):
    """Frames of a CAN log grouped by (frame id, extended): {key: (timestamps, data uint8[N, L], dlc[N])}.

    ``wanted``: keys to keep (others are skipped, but still count for the first timestamp);
    ``channel``: keep only frames of this bus channel (as python-can reports it). Also returns the
    timestamp of the first frame of any kind and the number of frames read.

    ``fast`` (default: the module's ``FAST_TEXT`` for ASC / candump and ``FAST_BLF`` for BLF, both
    True): ASC and candump logs are parsed by a vectorised numpy reader, chunk by chunk, and BLF logs
    by a compiled (numba) object scanner, instead of python-can's per-frame readers. Both give
    python-can's result exactly. ASC and candump:

    - the lines it parses itself are plain classic data frames: ASC ``<t> <ch> <id>[x] Rx|Tx d <dlc>
      <bytes>...`` (anything after the DLC's bytes ignored, as python-can does) and candump
      ``(<t>) <iface> <id>#<hex data>[ R|T]``, time stamps ``digits.digits`` (read exactly as
      ``float()`` does), ASCII only;
    - every other non-blank line (ASC header/comment/statistics/trigger-block lines, error frames,
      remote frames, CAN FD frames, candump error-flag ids, odd spacing or digits) is handed, one at
      a time and in its place, to python-can's own reader: skipped, counted or kept as python-can
      does (error and remote frames count as frames but are dropped; CAN FD data frames are kept);
    - the whole file is read by python-can instead if python-can rejects one of those lines (so its
      error is the one raised), if an ASC header says ``base dec`` or is longer than 64 KiB, or if a
      lone CR (a line end for python-can's text mode) appears.

    BLF: the file header and the top-level objects are read in Python, the LOG_CONTAINERs
    (uncompressed or zlib) decompressed one call each and their payloads scanned, batch by batch,
    as one object stream, the way python-can walks it (objects cut across containers, up to 4
    padding bytes before an object, a cut object at the very end dropped). Time stamps are python-can's:
    header flag 1 = units of 10 us, anything else 1 ns, plus the header's start time (UTC). Only
    CAN_MESSAGE (1) and CAN_MESSAGE2 (86) objects are read; other objects python-can ignores too are
    skipped. The whole file is read by python-can instead if it holds an error frame (CAN_ERROR_EXT)
    or a CAN FD object, an unknown compression method or object header version, an object too
    small for its headers, a malformed, truncated or corrupt structure, or a time stamp >= 2**53 units.
    """
    path = Path(path)
    if kind in ("asc", "candump") and (FAST_TEXT if fast is None else fast):
        try:
            return _read_frames_fast(path, kind, wanted, channel, progress)
        except _Fallback:
            pass
    if kind == "blf" and (FAST_BLF if fast is None else fast):
        try:
            return _read_frames_blf(path, wanted, channel, progress)
        except _Fallback:
            pass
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
                key = _frame_key(msg, channel, wanted)
                if key is None:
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


# ------------------------------------------------------------------------ fast text path (ASC, candump)
#: Use the vectorised parser for ASC and candump logs (``read_frames(fast=None)``). False: python-can only.
FAST_TEXT = True
_CHUNK = 32 << 20          # bytes per parsing chunk (cut at a line end)
_WS = np.zeros(256, bool)
_WS[[9, 10, 13, 32]] = True
_BAD = np.zeros(256, bool)  # bytes that make a line "unusual" (handed to python-can)
_BAD[:32] = True
_BAD[[9, 10, 13]] = False
_BAD[127:] = True
_HEX = np.full(256, -1, np.int16)
for _i, _c in enumerate(b"0123456789"):
    _HEX[_c] = _i
for _i, _c in enumerate(b"abcdef"):
    _HEX[_c] = 10 + _i
    _HEX[_c - 32] = 10 + _i
_POW10 = 10.0 ** np.arange(23)


class _Fallback(Exception):
    """The fast parser gives up: the file is read by python-can instead."""


def _gather(b, s, L, W):
    """Characters of substrings (start s, length L) as a uint8 matrix [n, W] and the mask of those inside."""
    ar = np.arange(W)
    idx = np.minimum(s[:, None] + ar, b.size - 1)
    return b[idx], ar < L[:, None]


def _hexnum(b, s, L, W):
    """Hex integers (1..W digits) of substrings; (int64 values, ok)."""
    m, valid = _gather(b, s, L, W)
    h = _HEX[m]
    ok = (L >= 1) & (L <= W) & np.all((h >= 0) | ~valid, axis=1)
    val = np.zeros(s.size, np.int64)
    for j in range(W):
        val = np.where(valid[:, j], (val << 4) | np.maximum(h[:, j], 0), val)
    return val, ok


def _decnum(b, s, L, W=24):
    """Decimal numbers ``digits.digits`` of substrings, exactly as float() reads them; (values, ok)."""
    m, valid = _gather(b, s, L, W)
    dig = (m >= 48) & (m <= 57) & valid
    dot = (m == 46) & valid
    ok = (L >= 3) & (L <= W) & np.all(dig | dot | ~valid, axis=1) & (dot.sum(axis=1) == 1) & dig[:, 0]
    ok &= dig[np.arange(s.size), np.clip(L - 1, 0, W - 1)]
    ok &= dig.sum(axis=1) <= 17
    mant = np.zeros(s.size, np.int64)
    for j in range(W):
        mant = np.where(dig[:, j], mant * 10 + (m[:, j].astype(np.int64) - 48), mant)
    ok &= mant < (1 << 53)                    # exact in a double: mant / 10**k is then float(text)
    nfrac = L - 1 - np.argmax(dot, axis=1)
    val = mant / _POW10[np.clip(nfrac, 0, 22)]
    return val, ok


class _LineFeed:
    """Iterable of (index, text) lines for a python-can reader; remembers the index being parsed."""

    def __init__(self, head, lines):
        self.head, self.lines, self.idx = head, lines, -1

    def __iter__(self):
        for h in self.head:
            yield h
        for i, line in self.lines:
            self.idx = i
            yield line

    def close(self):
        pass


def _asc_header(raw: bytes):
    """python-can's ASC header logic: (byte offset of the body, base). The first line that is not a
    header line is consumed without being read as a frame, as python-can does."""
    import re

    pos, base = 0, "hex"
    while pos < len(raw):
        end = raw.find(b"\n", pos)
        end = len(raw) if end < 0 else end + 1
        line = raw[pos:end].decode("utf-8", errors="replace").strip()
        pos = end
        if re.match(r"date\s+\w+\s+(?P<datetime_string>.+)", line, re.IGNORECASE):
            continue
        bm = re.match(r"base\s+(?P<base>hex|dec)(?:\s+timestamps\s+(?P<timestamp_format>absolute|relative))?",
                      line, re.IGNORECASE)
        if bm:
            base = bm.group("base")
            continue
        if re.match(r"//.*", line):
            continue
        break
    return pos, base


def _parse_chunk(b, kind, line0):
    """Vectorised parse of the plain classic data-frame lines of a chunk (ends with a newline).

    Returns (line index, timestamp, id, extended, channel key, data[n, 8], dlc) of those lines, and
    the (index, bytes) of every other non-blank line."""
    counts = np.bincount(b, minlength=256)
    if counts[13] and counts[13] != bytes(b).count(b"\r\n"):
        raise _Fallback                                   # a lone CR is a line end for python-can
    nlmask = b == 10
    nl = np.flatnonzero(nlmask)
    nlines = nl.size
    anybad = bool(counts[_BAD].any())
    wsp = np.empty(b.size + 1, bool)
    wsp[0] = True
    if anybad:
        wsp[1:] = _WS[b]
    else:
        np.less_equal(b, 32, out=wsp[1:])                 # only tab, LF, CR, space are <= 32 here
    edges = np.flatnonzero(np.diff(wsp.view(np.int8)))    # token starts and ends, alternating
    ts_, te_ = edges[0::2], edges[1::2]
    lstart = np.concatenate([[0], nl[:-1] + 1])
    first = np.searchsorted(ts_, lstart)                  # first token of each line
    ntok = np.diff(first, append=ts_.size)
    bad = np.zeros(nlines, bool)
    if anybad:
        bad[np.searchsorted(nl, np.flatnonzero(_BAD[b]))] = True

    def tok(lines, k):
        i = first[lines] + k
        return ts_[i], te_[i] - ts_[i]

    if kind == "candump":
        c3 = ntok == 3
        c4 = ntok == 4
        if c4.any():
            l4 = np.flatnonzero(c4 & ~bad)
            s3, L3 = tok(l4, 3)
            ch = b[s3] | 32
            okt = (L3 == 1) & ((ch == ord("r")) | (ch == ord("t"))) & (b[s3 - 1] == 32)
            c4[:] = False
            c4[l4[okt]] = True
        lines = np.flatnonzero((c3 | c4) & ~bad)
        s0, L0 = tok(lines, 0)
        t, ok = _decnum(b, s0 + 1, L0 - 2)
        s1, L1 = tok(lines, 1)
        s2, L2 = tok(lines, 2)
        m, valid = _gather(b, s2, L2, 26)
        hashm = m == 35
        ok &= (L2 <= 26) & (hashm.sum(axis=1) == 1)
        hp = np.argmax(hashm, axis=1)                     # position of '#'
        fid, okid = _hexnum(b, s2, hp, 8)
        ok &= okid & ((fid & 0x20000000) == 0)            # error-flag ids: python-can decides
        ext = hp > 3
        fid = fid & 0x1FFFFFFF
        nd = L2 - hp - 1
        ok &= (nd % 2 == 0) & (nd <= 16)
        dlc = nd // 2
        data = np.zeros((lines.size, 8), np.uint8)
        for j in range(8):
            has = dlc > j
            p = s2 + hp + 1 + 2 * j
            p = np.where(has, p, 0)
            hi, lo = _HEX[b[p]], _HEX[b[np.minimum(p + 1, b.size - 1)]]
            ok &= ~has | ((hi >= 0) & (lo >= 0))
            data[:, j] = np.where(has, (hi << 4) | np.maximum(lo, 0), 0)
        # channel: python-can gives int(text) for digits, else the text; compare as str()
        chm, chv = _gather(b, s1, L1, 16)
        chm = np.where(chv, chm, np.uint8(0))              # zero-padded for the S16 view
        ok &= L1 <= 16
        isd = np.all(((chm >= 48) & (chm <= 57)) | ~chv, axis=1)
        ok &= ~isd | (chm[:, 0] != 48) | (L1 == 1)       # leading zeros: python-can decides
        chan = chm.view("S16").ravel()
    else:
        lines = np.flatnonzero((ntok >= 6) & ~bad)
        s0, L0 = tok(lines, 0)
        t, ok = _decnum(b, s0, L0)
        s1, L1 = tok(lines, 1)
        cm, cvalid = _gather(b, s1, L1, 9)
        ok &= (L1 <= 9) & np.all(((cm >= 48) & (cm <= 57)) | ~cvalid, axis=1)
        cn = np.zeros(lines.size, np.int64)
        for j in range(9):
            cn = np.where(cvalid[:, j], cn * 10 + (cm[:, j].astype(np.int64) - 48), cn)
        chan = cn - 1                                     # python-can: channel = int(text) - 1
        s2, L2 = tok(lines, 2)
        last = b[s2 + L2 - 1] | 32
        ext = last == ord("x")
        fid, okid = _hexnum(b, s2, L2 - ext.astype(np.int64), 8)
        ok &= okid
        s3, L3 = tok(lines, 3)
        d0, d1 = b[s3] | 32, b[np.minimum(s3 + 1, b.size - 1)] | 32
        ok &= (L3 == 2) & ((d0 == ord("r")) | (d0 == ord("t"))) & (d1 == ord("x"))
        s4, L4 = tok(lines, 4)
        ok &= (L4 == 1) & ((b[s4] | 32) == ord("d"))
        s5, L5 = tok(lines, 5)
        code = _HEX[b[s5]]
        ok &= (L5 == 1) & (code >= 0)
        nb = np.minimum(np.maximum(code, 0), 8)           # dlc2len(code) >= 8 from code 8 on
        dlc = np.minimum(nb, ntok[lines] - 6)
        data = np.zeros((lines.size, 8), np.uint8)
        for j in range(8):
            has = dlc > j
            i = np.where(has, first[lines] + 6 + j, 0)
            s, L = ts_[i], te_[i] - ts_[i]
            hi, lo = _HEX[b[s]], _HEX[b[np.minimum(s + 1, b.size - 1)]]
            one = L == 1
            ok &= ~has | ((L <= 2) & (hi >= 0) & (one | (lo >= 0)))
            data[:, j] = np.where(has, np.where(one, hi, (hi << 4) | np.maximum(lo, 0)), 0)
    good = np.zeros(nlines, bool)
    good[lines[ok]] = True
    other = np.flatnonzero(~good & (ntok > 0))
    odd = [(int(line0 + i), bytes(b[lstart[i]:nl[i] + 1])) for i in other]
    return (lines[ok] + line0, t[ok], fid[ok], ext[ok], chan[ok], data[ok], dlc[ok]), odd, nlines


def _read_frames_fast(path: Path, kind: str, wanted, channel, progress):
    """Vectorised ASC / candump reader; raises _Fallback where python-can must read the file."""
    import can

    size = path.stat().st_size
    total = max(size, 1)
    parts, odd = [], []
    with open(path, "rb") as f, progress_bar(f"reading {path.name}", total, progress) as bar:
        head = f.read(min(size, 1 << 16))
        if kind == "asc":
            body0, base = _asc_header(head)
            if base != "hex" or (body0 >= len(head) and len(head) < size):   # dec, or a header > 64 KiB
                raise _Fallback
            f.seek(body0)
        else:
            f.seek(0)
        line0, carry = 0, b""
        while True:
            block = f.read(_CHUNK)
            buf = carry + block
            if not block:
                if not buf:
                    break
                if not buf.endswith(b"\n"):
                    buf += b"\n"
                carry = b""
            else:
                cut = buf.rfind(b"\n") + 1
                if cut == 0:
                    carry = buf
                    continue
                buf, carry = buf[:cut], buf[cut:]
            arr = np.frombuffer(buf, np.uint8)
            res, o, nlines = _parse_chunk(arr, kind, line0)
            parts.append(res)
            odd.extend(o)
            line0 += nlines
            bar.update(completed=min(f.tell(), total))
            if not block:
                break
        bar.update(completed=total)
    cols = [np.concatenate([p[k] for p in parts]) if parts else np.zeros(0) for k in range(7)]
    lidx, t, fid, ext, chan, data, dlc = cols
    n = lidx.size
    first_line, t_first = (int(lidx[0]), float(t[0])) if n else (None, None)
    # every other line goes through python-can's own reader, one at a time
    extra: dict = {}
    if odd:
        feed = _LineFeed(["base hex  timestamps absolute\n", "internal events logged\n"] if kind == "asc" else [],
                         ((i, ln.decode("utf-8", errors="replace")) for i, ln in odd))
        reader = can.ASCReader(feed) if kind == "asc" else can.CanutilsLogReader(feed)
        try:
            for msg in reader:
                i = feed.idx
                n += 1
                if first_line is None or i < first_line:
                    first_line, t_first = i, msg.timestamp
                key = _frame_key(msg, channel, wanted)
                if key is None:
                    continue
                extra.setdefault(key, []).append((i, msg.timestamp, bytes(msg.data)))
        except Exception:
            raise _Fallback from None
    if n == 0:
        return {}, None, 0
    # channel filter and grouping by (id, extended)
    sel = np.ones(lidx.size, bool)
    if channel is not None:
        c = str(channel)
        if kind == "asc":
            try:
                ok = str(int(c)) == c
            except ValueError:
                ok = False
            sel = (chan == int(c)) if ok else np.zeros(lidx.size, bool)
        else:
            sel = chan == c.encode("utf-8", errors="replace")[:16] if len(c.encode()) <= 16 else np.zeros(lidx.size, bool)
    code = fid.astype(np.int64) | (ext.astype(np.int64) << 32)
    keys = set() if not code.size else {(int(k) & 0xFFFFFFFF, bool(k >> 32)) for k in np.unique(code[sel])}
    keys |= set(extra)
    if wanted is not None:
        keys &= set(wanted)
    out = {}
    for key in keys:
        m = sel & (code == (key[0] | (int(key[1]) << 32)))
        tk, dk, lk, ik = t[m], data[m], dlc[m], lidx[m]
        if key in extra:
            ex = extra[key]
            w = max(8, max(len(d) for _, _, d in ex))
            dx = np.zeros((len(ex), w), np.uint8)
            for r, (_, _, d) in enumerate(ex):
                dx[r, :len(d)] = np.frombuffer(d, np.uint8)
            if w > 8:
                dk = np.pad(dk, ((0, 0), (0, w - 8)))
            order = np.argsort(np.concatenate([ik, [i for i, _, _ in ex]]), kind="stable")
            tk = np.concatenate([tk, [x for _, x, _ in ex]])[order]
            dk = np.concatenate([dk, dx])[order]
            lk = np.concatenate([lk, [len(d) for _, _, d in ex]])[order]
        out[key] = (np.asarray(tk, dtype=float), np.ascontiguousarray(dk), lk.astype(np.int64))
    return out, t_first, n


# ------------------------------------------------------------------------------- fast BLF path
#: Use the compiled BLF scanner (``read_frames(kind="blf", fast=None)``). False: python-can only.
FAST_BLF = True
_BLF_BATCH = 32 << 20      # decompressed bytes scanned per call (whole containers, plus the carried tail)
_BLF_SKIP = (73, 100, 101)  # CAN_ERROR_EXT, CAN_FD_MESSAGE(_64): python-can yields them -> whole-file fallback
_scan_blf_jit = None


def _blf_scanner():
    """The numba-compiled object-stream scanner (compiled, or loaded from numba's cache, on first use)."""
    global _scan_blf_jit
    if _scan_blf_jit is not None:
        return _scan_blf_jit
    from numba import njit

    @njit(cache=True, nogil=True)
    def scan(b, ts, tu, ch, fl, dl, cid, data):
        """Walk the objects of a decompressed stream as python-can's BLF reader does.

        Returns (status, stop, count): status 0 = ok, 1 = unsupported / odd object (caller falls
        back to python-can); stop = where the unparsed tail (an object cut by the batch end) starts."""
        n = b.size
        pos = 0
        k = 0
        while True:
            # python-can: data.index(b"LOBJ", pos, pos + 8); the object may start up to 4 bytes on
            end = min(pos + 8, n)
            found = -1
            for q in range(pos, end - 3):
                if b[q] == 76 and b[q + 1] == 79 and b[q + 2] == 66 and b[q + 3] == 74:
                    found = q
                    break
            if found < 0:
                if pos + 8 > n:
                    return 0, pos, k          # not enough data: tail
                return 1, pos, k              # python-can raises "Could not find next object"
            p = found
            if p + 16 > n:
                return 0, pos, k              # base header cut: tail
            hver = np.int64(b[p + 6]) | (np.int64(b[p + 7]) << 8)
            osz = np.int64(b[p + 8]) | (np.int64(b[p + 9]) << 8) | (np.int64(b[p + 10]) << 16) | (np.int64(b[p + 11]) << 24)
            otype = np.int64(b[p + 12]) | (np.int64(b[p + 13]) << 8) | (np.int64(b[p + 14]) << 16) | (np.int64(b[p + 15]) << 24)
            nxt = p + osz
            if nxt > n:
                return 0, pos, k              # object continues in the next container: tail
            if hver == 1:
                hl = 16
            elif hver == 2:
                hl = 24
            else:
                return 1, pos, k              # python-can warns and skips: not handled here
            body = p + 16 + hl
            iscan = otype == 1 or otype == 86
            if body + (16 if iscan else 0) > nxt:
                return 1, pos, k              # headers / message reach past the object: odd
            if iscan:
                h = p + 16
                f = np.int64(b[h]) | (np.int64(b[h + 1]) << 8) | (np.int64(b[h + 2]) << 16) | (np.int64(b[h + 3]) << 24)
                t = np.uint64(0)
                for j in range(8):
                    t |= np.uint64(b[h + 8 + j]) << np.uint64(8 * j)
                ts[k] = t
                tu[k] = 1 if f == 1 else 0
                ch[k] = np.int64(b[body]) | (np.int64(b[body + 1]) << 8)
                fl[k] = b[body + 2]
                dl[k] = b[body + 3]
                cid[k] = np.uint32(np.int64(b[body + 4]) | (np.int64(b[body + 5]) << 8) | (np.int64(b[body + 6]) << 16)
                                   | (np.int64(b[body + 7]) << 24))
                for j in range(8):
                    data[k, j] = b[body + 8 + j]
                k += 1
            elif otype == 73 or otype == 100 or otype == 101:
                return 1, pos, k              # error frame / CAN FD: python-can yields those
            pos = nxt                        # any other object type: ignored, as python-can does

    _scan_blf_jit = scan
    return scan


def _blf_start(header: tuple) -> float:
    """The file's start time as python-can computes it (SYSTEMTIME as UTC; 0 if invalid)."""
    import datetime

    y, mo, _dow, d, h, mi, s, ms = header[14:22]
    try:
        return datetime.datetime(y, mo, d, h, mi, s, ms * 1000, tzinfo=datetime.timezone.utc).timestamp()
    except ValueError:
        return 0.0


def _read_frames_blf(path: Path, wanted, channel, progress):
    """Compiled BLF reader for files of classic CAN_MESSAGE / CAN_MESSAGE2 objects; raises _Fallback
    where python-can must read the file."""
    import struct
    import zlib

    fhs = struct.Struct("<4sLBBBBBBBBQQLL8H8H")
    size = path.stat().st_size
    total = max(size, 1)
    scan = _blf_scanner()
    cols = []
    with open(path, "rb") as f, progress_bar(f"reading {path.name}", total, progress) as bar:
        raw = f.read(fhs.size)
        if len(raw) < fhs.size:
            raise _Fallback
        header = fhs.unpack(raw)
        if header[0] != b"LOGG" or header[1] < fhs.size:
            raise _Fallback
        start = _blf_start(header)
        f.seek(header[1])
        carry = b""
        pending, npend = [], 0

        def run(final):
            nonlocal carry, pending, npend
            buf = b"".join([carry] + pending) if pending else carry
            pending, npend = [], 0
            b = np.frombuffer(buf, np.uint8)
            cap = b.size // 48 + 1
            out = (np.empty(cap, np.uint64), np.empty(cap, np.uint8), np.empty(cap, np.uint16),
                   np.empty(cap, np.uint8), np.empty(cap, np.uint8), np.empty(cap, np.uint32),
                   np.empty((cap, 8), np.uint8))
            status, stop, k = scan(b, *out)
            if status:
                raise _Fallback
            cols.append(tuple(a[:k] for a in out))
            carry = b"" if final else buf[stop:]

        while True:
            base = f.read(16)
            if not base:
                break
            if len(base) < 16:
                raise _Fallback
            sig, _, _, osz, otype = struct.unpack("<4sHHLL", base)
            if sig != b"LOBJ" or osz < 16:
                raise _Fallback
            body = f.read(osz - 16)
            if len(body) != osz - 16:
                raise _Fallback
            f.read(osz % 4)
            if otype != 10:
                continue                     # python-can ignores top-level objects other than containers
            if len(body) < 16:
                raise _Fallback
            method = struct.unpack_from("<H", body)[0]
            if method == 0:
                chunk = body[16:]
            elif method == 2:
                z = zlib.decompressobj()
                try:
                    chunk = z.decompress(body[16:])
                except zlib.error:
                    raise _Fallback from None
            else:
                raise _Fallback              # python-can warns and skips the container
            pending.append(chunk)
            npend += len(chunk)
            if npend >= _BLF_BATCH:
                run(False)
                bar.update(completed=min(f.tell(), total))
        run(True)
        bar.update(completed=total)
    ts, tu, ch, fl, dl, cid, data = (np.concatenate([c[j] for c in cols]) for j in range(7))
    n = int(ts.size)
    if n == 0:
        return {}, None, 0
    if ts.size and int(ts.max()) >= 1 << 53:
        raise _Fallback                      # x / 1e5 (1e9) in float64 would no longer be exactly rounded
    # float(Decimal(ts) * 1e-5) is ts / 1e5 correctly rounded: so is an IEEE division of exact operands
    tf = ts.astype(np.float64)
    t = np.where(tu == 1, tf / 1e5, tf / 1e9) + start
    dlc = np.minimum(dl, 8).astype(np.int64)      # python-can keeps data[:dlc] of the 8 bytes
    data[np.arange(8)[None, :] >= dlc[:, None]] = 0
    fid = (cid & 0x1FFFFFFF).astype(np.int64)
    ext = (cid >> 31).astype(np.int64)
    sel = (fl & 0x80) == 0                         # remote frames count as frames but are dropped
    if channel is not None:
        c = str(channel)
        keep = {int(u) for u in np.unique(ch) if str(int(u) - 1) == c}
        sel &= np.isin(ch, np.fromiter(keep, np.int64, len(keep)))
    code = fid | (ext << 32)
    idx = np.flatnonzero(sel)
    out = {}
    if idx.size:
        cs = code[idx]
        order = np.argsort(cs, kind="stable")
        u, first, cnt = np.unique(cs[order], return_index=True, return_counts=True)
        for j in np.argsort(order[first], kind="stable"):      # keys in order of first appearance
            key = (int(u[j]) & 0xFFFFFFFF, bool(u[j] >> 32))
            if wanted is not None and key not in wanted:
                continue
            r = idx[order[first[j]:first[j] + cnt[j]]]
            out[key] = (t[r], np.ascontiguousarray(data[r]), dlc[r])
    return out, float(t[0]), n
