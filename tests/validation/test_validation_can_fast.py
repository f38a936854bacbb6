"""The vectorised ASC / candump reader (phevsim.validation.can, read_frames(fast=True)) gives python-can's
result exactly: on the synthetic drive logs, on hand-written logs with headers, comments, extended ids,
error, remote and CAN FD frames, and on malformed lines (same error). The import time of a 1-hour,
100 Hz log of 13 messages / 50 signals (4.7 M frames) is printed, not asserted."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import phevsim.validation.can as vcan
from phevsim import InputError
from phevsim import validation as v
from phevsim.validation.can import read_frames
from test_validation_synth import DATA, DBC, truth, write_can


def _same_frames(a, b):
    fa, ta, na = a
    fb, tb, nb = b
    assert (ta, na) == (tb, nb)
    assert fa.keys() == fb.keys()
    for k in fa:
        for x, y in zip(fa[k], fb[k]):
            assert x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y), k


def _both(path, kind, **kw):
    slow = read_frames(path, kind, fast=False, progress=False, **kw)
    fast = read_frames(path, kind, fast=True, progress=False, **kw)
    _same_frames(slow, fast)
    return fast


def _load_both(monkeypatch, *args, **kw):
    monkeypatch.setattr(vcan, "FAST_TEXT", False)
    slow = v.load_measured(*args, progress=False, **kw)
    monkeypatch.setattr(vcan, "FAST_TEXT", True)
    fast = v.load_measured(*args, progress=False, **kw)
    pd.testing.assert_frame_equal(slow, fast, check_exact=False, rtol=1e-12, atol=1e-12)
    assert slow.attrs == fast.attrs
    return fast


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("fastlogs")
    tr = truth()
    write_can(tr, d / "m.asc")
    write_can(tr, d / "m.log")
    return d


@pytest.mark.parametrize("name,kind", [("m.asc", "asc"), ("m.log", "candump")])
@pytest.mark.parametrize("channel", [None, "0", "can0", "1"])
def test_fast_reader_equals_python_can_on_the_drive_logs(logs, name, kind, channel):
    frames, t0, n = _both(logs / name, kind, channel=channel)
    assert n == 5 * len(truth())
    wanted = {(0x100, False), (0x18FEF100, True)}
    _both(logs / name, kind, wanted=wanted, channel=channel)


@pytest.mark.parametrize("name", ["m.asc", "m.log"])
def test_fast_import_equals_python_can_import(logs, monkeypatch, name):
    _load_both(monkeypatch, logs / name, DATA / "can_map.yaml")
    _load_both(monkeypatch, logs / name, dbc=DBC)
    _load_both(monkeypatch, logs / name, DATA / "can_map.yaml", rate_hz=25, interpolation="previous")


ASC = """date Mon Nov 13 22:13:20.000 2023
base hex  timestamps absolute
internal events logged
// version 9.0.0
Begin Triggerblock Mon Nov 13 22:13:20.000 2023
   0.000000 Start of measurement
   0.001000 1  Statistic: D 0 R 0 XD 0 XR 0 E 0 O 0 B 0.00%
// a comment line, Grüße
   0.005000 1  ErrorFrame
   0.010000 1  100             Rx   d 8 02 00 00 00 00 00 00 00  Length = 228000 BitCount = 118 ID = 256
   0.010000 1  18FEF100x       Rx   d 8 F4 01 01 00 00 00 00 00
   0.015000 2  200             Tx   r
   0.016000 2  200             Tx   r 8

   0.020000 1  200             Rx   d 8 3C 00 9E 84 84 03 00 00
\t0.021000\t1\t200\trx\tD 8 3c 0 9e 84 84 3 0 0
   0.022000 1  200             Rx   d 4 3C 00 9E 84
   0.023000 1  200             Rx   d 2
   0.025000 CANFD   1 Rx        300                                   1 0 8  8 00 00 00 00 41 00 00 00
   0.026000 CANFD   1 Rx        300                                   1 0 9 12 00 10 00 20 42 00 00 00 01 02 03 04
   0.027000 1  300             Rx   d 8 00 11 00 21 43 00 00 00
   0.030000 1  400             Rx   d 8 00 46 00 00 00 00 00 00
   0.030500 2  400             Rx   d 8 01 47 00 00 00 00 00 00
   0.040000 1  18FEF100x       Rx   d 8 F5 01 01 00 00 00 00 00
   0.050000 1  1fef100X        Rx   d 8 F6 01 01 00 00 00 00 00
   0.060000 1  100             Rx   d F 03 00 00 00 00 00 00 00 00 00
   0.070000 1  100             Rx   d 8 04 00 00 00 00 00 00 00
End TriggerBlock
"""

CANDUMP = """(1700000000.000000) can0 100#0200000000000000
(1700000000.001000) can0 20000080#0000000000000000
(1700000000.002000) can0 18FEF100#F401010000000000 R
(1700000000.003000) can1 0200#3C009E8484030000 T

(1700000000.004000) can0 200#R
(1700000000.004500) can0 200#R8
(1700000000.005000) can0 300##10000000041000000
(1700000000.006000) can0 400#0046
(1700000000.007000) 1 400#0146000000000000
\t(1700000000.008000)\tcan0\t200#3c009e8484030000
(1700000000.009000) can0 100#02000000000000000000000000000000
(1700000000.010000) can0 100#020
(1700000000.011000) 01 400#0047000000000000
(1700000000.012000) can0 18FEF100#F501010000000000 r
(1700000000.013000) can0 20000100#0300000000000000
(1700000000.014000) can0 100#
(1700000000.020000) can0 100#0300000000000000 R"""


@pytest.mark.parametrize("kind,text", [("asc", ASC), ("candump", CANDUMP)])
def test_fast_reader_on_headers_comments_extended_error_remote_and_fd_frames(tmp_path, monkeypatch, kind, text):
    p = tmp_path / ("x.asc" if kind == "asc" else "x.log")
    p.write_text(text, encoding="utf-8")
    for channel in (None, "0", "1", "can0", "can1", "01"):
        frames, t0, n = _both(p, kind, channel=channel)
    frames, t0, n = _both(p, kind)
    assert (0x18FEF100, True) in frames and (0x300, False) in frames
    if kind == "asc":
        assert frames[(0x300, False)][1].shape[1] == 12          # the 12-byte CAN FD frame
        _load_both(monkeypatch, p, dbc=DBC)
    else:
        assert (0x200, True) in frames                           # "0200": extended, as python-can says
        _load_both(monkeypatch, p, dbc=DBC)
    # the same files with CRLF line ends
    q = tmp_path / ("crlf" + p.suffix)
    q.write_bytes(text.replace("\n", "\r\n").encode("utf-8"))
    _both(q, kind)


def test_asc_without_header_and_in_decimal_base(tmp_path):
    p = tmp_path / "nohead.asc"
    p.write_text("   0.010000 1  100             Rx   d 8 02 00 00 00 00 00 00 00\n"
                 "   0.020000 1  100             Rx   d 8 03 00 00 00 00 00 00 00\n"
                 "   0.030000 1  100             Rx   d 8 04 00 00 00 00 00 00 00")
    frames, t0, n = _both(p, "asc")          # python-can takes the first line for the header's end
    assert n == 2
    p = tmp_path / "dec.asc"
    p.write_text("base dec timestamps absolute\nno internal events logged\n"
                 "   0.010000 1  256             Rx   d 8 2 0 0 0 0 0 0 0\n")
    frames, t0, n = _both(p, "asc")
    assert (256, False) in frames


@pytest.mark.parametrize("kind,line", [
    ("asc", "   0.020000 1  12G             Rx   d 8 02 00 00 00 00 00 00 00\n"),
    ("asc", "   0.020000 1  100             Rx   d 8 02 00 XY 00 00 00 00 00\n"),
    ("candump", "(1700000000.020000) can0 10G#0200000000000000\n"),
    ("candump", "# a comment\n"),
])
def test_a_line_python_can_rejects_gives_its_error(tmp_path, kind, line):
    good = ("   0.010000 1  100             Rx   d 8 02 00 00 00 00 00 00 00\n" if kind == "asc" else
            "(1700000000.010000) can0 100#0200000000000000\n")
    head = "base hex timestamps absolute\ninternal events logged\n" if kind == "asc" else ""
    p = tmp_path / ("bad.asc" if kind == "asc" else "bad.log")
    p.write_text(head + good * 3 + line + good)
    errs = []
    for fast in (False, True):
        with pytest.raises(InputError) as e:
            read_frames(p, kind, fast=fast, progress=False)
        errs.append(str(e.value))
    assert errs[0] == errs[1] and "after frame 3" in errs[0]


def test_chunked_parse_equals_python_can(logs, monkeypatch):
    monkeypatch.setattr(vcan, "_CHUNK", 4099)          # many chunks, cut mid-line
    _both(logs / "m.asc", "asc")
    _both(logs / "m.log", "candump")


# ---------------------------------------------------------------------------------- 1 h x 100 Hz
N = 360_000            # 1 h at 100 Hz
IDS = [0x100 + 0x10 * j for j in range(10)] + [0x18FF0000 + j for j in range(3)]   # 10 standard, 3 extended
HEXCH = np.frombuffer(b"0123456789ABCDEF", np.uint8)


def _big_dbc(path: Path):
    lines = ['VERSION ""', "", "NS_ :", "", "BS_:", "", "BU_: ECU", ""]
    k = 0
    for j, fid in enumerate(IDS):
        ext = fid > 0x7FF
        lines.append(f"BO_ {fid | (0x80000000 if ext else 0)} Msg{j:02d}: 8 ECU")
        for s in range(4 if j < 11 else 3):
            sign = "-" if s % 2 else "+"
            lines.append(f' SG_ Sig{k:02d} : {16 * s}|16@1{sign} (0.01,{s}) [-1000|1000] "A" ECU')
            k += 1
        lines.append("")
    assert k == 50
    path.write_text("\n".join(lines) + "\n")
    return path


def _digits(mat, col, value, ndig):
    """Write the decimal digits of int64 value (ndig of them, zero-padded) into mat[:, col:col+ndig]."""
    for p in range(ndig):
        mat[:, col + ndig - 1 - p] = 48 + (value // 10 ** p) % 10


def _big_logs(d: Path):
    nm = len(IDS)
    nf = N * nm
    rng = np.random.default_rng(0)
    data = rng.integers(0, 256, size=(nf, 8), dtype=np.uint8)
    k = np.repeat(np.arange(N, dtype=np.int64), nm)
    mi = np.tile(np.arange(nm), N)
    ids = np.asarray(IDS, dtype=np.int64)[mi]
    ext = ids > 0x7FF
    # candump: "(1700000000.000000) can0 " + id right-aligned in 8 (space-padded) + "#" + 16 hex + "\n"
    w = 19 + 1 + 4 + 1 + 8 + 1 + 16 + 1
    m = np.full((nf, w), 32, np.uint8)
    us = 1_700_000_000_000_000 + k * 10_000
    m[:, 0] = ord("(")
    _digits(m, 1, us // 1_000_000, 10)
    m[:, 11] = ord(".")
    _digits(m, 12, us % 1_000_000, 6)
    m[:, 18] = ord(")")
    m[:, 20:24] = np.frombuffer(b"can0", np.uint8)
    for p in range(8):                                     # id hex digits, right-aligned at column 32
        nib = (ids >> (4 * p)) & 15
        show = ext | (p < 3)
        m[:, 32 - p] = np.where(show, HEXCH[nib], 32)
    m[:, 33] = ord("#")
    m[:, 34:50:2] = HEXCH[data >> 4]
    m[:, 35:50:2] = HEXCH[data & 15]
    m[:, 50] = 10
    (d / "big.log").write_bytes(m.tobytes())
    del m
    # ASC: "%11.6f 1  <id padded to 15> Rx   d 8 xx xx ... xx\n"
    head = b"date Mon Nov 13 22:13:20.000 2023\nbase hex  timestamps absolute\ninternal events logged\n" \
           b"Begin Triggerblock Mon Nov 13 22:13:20.000 2023\n   0.000000 Start of measurement\n"
    w = 11 + 4 + 15 + 1 + 4 + 1 + 4 + 8 * 3
    m = np.full((nf, w), 32, np.uint8)
    _digits(m, 0, k // 100, 4)                             # seconds (0..3599), zero-padded is fine for float()
    m[:, 4] = ord(".")
    _digits(m, 5, (k % 100) * 10_000, 6)
    m[:, 12] = ord("1")
    for p in range(8):
        nib = (ids >> (4 * (7 - p))) & 15
        m[:, 15 + p] = np.where(ext, HEXCH[nib], 32)
    m[:, 23] = np.where(ext, ord("x"), 32)
    for p in range(3):                                     # standard ids: 3 digits, left-aligned
        nib = (ids >> (4 * (2 - p))) & 15
        m[:, 15 + p] = np.where(ext, m[:, 15 + p], HEXCH[nib])
    m[:, 31:33] = np.frombuffer(b"Rx", np.uint8)
    m[:, 36] = ord("d")
    m[:, 38] = ord("8")
    for j in range(8):
        m[:, 40 + 3 * j] = HEXCH[data[:, j] >> 4]
        m[:, 41 + 3 * j] = HEXCH[data[:, j] & 15]
    m[:, -1] = 10
    (d / "big.asc").write_bytes(head + m.tobytes() + b"End TriggerBlock\n")
    return data


@pytest.fixture(scope="module")
def big(tmp_path_factory):
    d = tmp_path_factory.mktemp("bigcan")
    t0 = time.perf_counter()
    data = _big_logs(d)
    dbc = _big_dbc(d / "big.dbc")
    print(f"\n[validation] built the 1 h CAN logs in {time.perf_counter() - t0:.1f} s")
    return d, data, dbc


@pytest.mark.parametrize("name", ["big.log", "big.asc"])
def test_one_hour_100hz_13_message_50_signal_can_log(big, capsys, name):
    d, data, dbc = big
    t0 = time.perf_counter()
    df = v.load_measured(d / name, dbc=dbc, progress=False, interpolation="nearest")
    dt = time.perf_counter() - t0
    src = df.attrs["source"]
    with capsys.disabled():
        print(f"\n[validation] 1 h x 100 Hz, 13 messages / 50 signals, {src['frames'] / 1e6:.2f} M frames, "
              f"{name} ({(d / name).stat().st_size / 1e6:.0f} MB): imported in {dt:.2f} s")
    assert src["frames"] == N * len(IDS)
    assert df.shape == (N, 51)
    assert np.allclose(df["time_s"].to_numpy(), np.arange(N) / 100.0)
    # (nearest: epoch stamps are 0.01 s apart only to ~1e-7 s) Sig00: bytes 0-1 of Msg00, unsigned, x0.01;
    # Sig49: bytes 4-5 of Msg12, unsigned, offset 2; Sig21: bytes 2-3 of Msg05, signed, offset 1
    raw0 = data[0::len(IDS), 0].astype(float) + 256.0 * data[0::len(IDS), 1]
    assert np.allclose(df["Sig00"].to_numpy(), 0.01 * raw0)
    r = data[12::len(IDS), 4].astype(np.int64) + 256 * data[12::len(IDS), 5].astype(np.int64)
    assert np.allclose(df["Sig49"].to_numpy(), 0.01 * r + 2)
    r = data[5::len(IDS), 2].astype(np.int64) + 256 * data[5::len(IDS), 3].astype(np.int64)
    r = np.where(r >= 32768, r - 65536, r)
    assert np.allclose(df["Sig21"].to_numpy(), 0.01 * r + 1)
