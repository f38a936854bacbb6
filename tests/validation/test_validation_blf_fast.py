"""The compiled BLF reader (phevsim.validation.can, read_frames(kind="blf", fast=True)) gives python-can's
result exactly: on the synthetic drive log, on BLFWriter logs with extended ids, several channels, remote
frames, short DLCs, text events, uncompressed and small containers, on hand-made object streams (10 us
and 1 ns time stamps, v2 object headers, padding, DLC > 8, objects cut across containers), and falls back
to python-can for error frames, CAN FD frames and truncated files. The import time of a 1-hour 100 Hz
BLF of 13 messages (4.7 M frames, written by BLFWriter) is printed, not asserted."""
from __future__ import annotations

import struct
import time
import zlib
from pathlib import Path

import can
import numpy as np
import pandas as pd
import pytest

import phevsim.validation.can as vcan
from phevsim import InputError
from phevsim import validation as v
from phevsim.validation.can import read_frames
from test_validation_can_fast import IDS, _big_dbc, _same_frames
from test_validation_synth import DATA, DBC, truth, write_can


def _fast_only(path, **kw):
    """The fast reader itself (raises vcan._Fallback where python-can would be used)."""
    return vcan._read_frames_blf(Path(path), kw.get("wanted"), kw.get("channel"), False)


def _both(path, expect_fast=True, **kw):
    slow = read_frames(path, "blf", fast=False, progress=False, **kw)
    if expect_fast:
        _same_frames(slow, _fast_only(path, **kw))
    else:
        with pytest.raises(vcan._Fallback):
            _fast_only(path, **kw)
    fast = read_frames(path, "blf", fast=True, progress=False, **kw)
    _same_frames(slow, fast)
    return fast


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    return write_can(truth(), tmp_path_factory.mktemp("blf") / "m.blf")


@pytest.mark.parametrize("channel", [None, "0", "1", 0])
def test_fast_blf_equals_python_can_on_the_drive_log(drive, channel):
    frames, t0, n = _both(drive, channel=channel)
    assert n > 1000 and (len(frames) > 0) == (str(channel) != "1")


def test_fast_blf_wanted_subset(drive):
    frames, _, _ = read_frames(drive, "blf", fast=False, progress=False)
    wanted = set(list(frames)[:2]) | {(0x7FF, False)}
    got, _, _ = _both(drive, wanted=wanted)
    assert set(got) == set(list(frames)[:2])


def test_fast_blf_import_equals_python_can_import(drive, monkeypatch):
    for args, kw in [((drive, DATA / "can_map.yaml"), {}), ((drive,), {"dbc": DBC}),
                     ((drive, DATA / "can_map.yaml"), {"rate_hz": 25, "interpolation": "previous"})]:
        monkeypatch.setattr(vcan, "FAST_BLF", False)
        slow = v.load_measured(*args, progress=False, **kw)
        monkeypatch.setattr(vcan, "FAST_BLF", True)
        fast = v.load_measured(*args, progress=False, **kw)
        pd.testing.assert_frame_equal(slow, fast, check_exact=True)
        assert slow.attrs == fast.attrs


def _writer_log(path, n=6000, error=False, fd=False, level=-1, container=128 * 1024):
    rng = np.random.default_rng(1)
    w = can.BLFWriter(str(path), compression_level=level, max_container_size=container)
    for i in range(n):
        ext = i % 3 == 0
        fid = int(rng.integers(0, 1 << 29)) if ext and i % 30 == 0 else (0x18FF0000 + i % 4 if ext else 0x100 + i % 7)
        dlc = 8 if i % 5 else int(rng.integers(0, 8))
        data = bytes(rng.integers(0, 256, dlc, dtype=np.uint8))
        w.on_message_received(can.Message(timestamp=1_700_000_000.0 + i * 0.000731 + 1e-7 * (i % 13),
                                          arbitration_id=fid, is_extended_id=ext, data=data, dlc=dlc,
                                          channel=i % 3, is_remote_frame=(i % 97 == 5), is_rx=bool(i % 2)))
        if i % 1000 == 7:
            w.log_event(f"event {i}", timestamp=1_700_000_000.0 + i * 0.000731)
        if error and i == n // 2:
            w.on_message_received(can.Message(timestamp=1_700_000_000.0 + i * 0.000731, is_error_frame=True,
                                              arbitration_id=0x123, channel=1))
        if fd and i == n // 2:
            w.on_message_received(can.Message(timestamp=1_700_000_000.0 + i * 0.000731, is_fd=True,
                                              arbitration_id=0x124, data=bytes(range(12)), channel=1))
    w.stop()
    return path


@pytest.mark.parametrize("level,container", [(-1, 128 * 1024), (0, 128 * 1024), (6, 1000), (0, 77)])
@pytest.mark.parametrize("channel", [None, "1", 2, "-1"])
def test_fast_blf_on_writer_logs(tmp_path, monkeypatch, level, container, channel):
    p = _writer_log(tmp_path / "w.blf", level=level, container=container)
    frames, _, n = _both(p, channel=channel)
    assert n == 6000
    monkeypatch.setattr(vcan, "_BLF_BATCH", 4096)          # batches cut objects: the carried tail
    _both(p, channel=channel)
    if channel is None:
        assert any(k[1] for k in frames) and any(not k[1] for k in frames)


@pytest.mark.parametrize("kw", [{"error": True}, {"fd": True}])
def test_error_and_fd_frames_fall_back_to_python_can(tmp_path, kw):
    p = _writer_log(tmp_path / "e.blf", n=2000, **kw)
    _, _, n = _both(p, expect_fast=False)
    assert n == 2001


def _obj(otype, hver, flags, ts, body, pad=0):
    hdr = struct.pack("<LHHQ", flags, 0, 0, ts) if hver == 1 else struct.pack("<LBxHQ8x", flags, 0, 0, ts)
    size = 16 + len(hdr) + len(body)
    return struct.pack("<4sHHLL", b"LOBJ", 16 + len(hdr), hver, size, otype) + hdr + body + b"\0" * pad


def _can(ch, flags, dlc, cid, data):
    return struct.pack("<HBBL8s", ch, flags, dlc, cid, data)


def _hand_blf(path, objs, split=(), zlib_ok=True):
    """A BLF whose header comes from BLFWriter and whose object stream is `objs`, cut into containers at `split`."""
    w = can.BLFWriter(str(path))
    w.on_message_received(can.Message(timestamp=1_700_000_123.456, arbitration_id=1))
    w.stop()
    raw = path.read_bytes()
    hsize = struct.unpack_from("<L", raw, 4)[0]
    stream = b"".join(objs)
    cuts = [0, *split, len(stream)]
    out = [raw[:hsize]]
    for i, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
        part = stream[a:b]
        comp = zlib_ok and i % 2 == 0
        payload = zlib.compress(part) if comp else part
        size = 32 + len(payload)
        out.append(struct.pack("<4sHHLL", b"LOBJ", 16, 1, size, 10) + struct.pack("<H6xL4x", 2 if comp else 0, len(part))
                   + payload + b"\0" * (size % 4))
    path.write_bytes(b"".join(out))
    return path


def test_hand_made_object_streams(tmp_path):
    d8 = bytes(range(1, 9))
    objs = [
        _obj(1, 1, 1, 123_456_789, _can(1, 0, 8, 0x123, d8)),                    # 10 us units
        _obj(1, 1, 2, 1_234_567_891_234, _can(2, 0, 3, 0x80000000 | 0x1ABCDEF, d8), pad=4),  # ns, ext, padding
        _obj(86, 2, 1, 987_654_321, _can(1, 0, 12, 0x124, d8) + b"\0" * 8),       # v2 header, MESSAGE2, DLC > 8
        _obj(65, 1, 2, 5, b"some text object\0\0\0\0"),                         # ignored (app text)
        _obj(1, 1, 7, 3_333_333_333, _can(0, 0, 2, 0x125, d8), pad=2),           # other flags: ns; channel -1
        _obj(1, 1, 2, 4_000_000_000, _can(1, 0x80, 8, 0x126, d8)),               # remote: counted, dropped
        _obj(1, 1, 1, 2**40 + 17, _can(1, 0, 8, 0x123, d8[::-1])),
    ]
    for split in [(), (10,), (48, 100, 101, 200), tuple(range(7, 400, 13))]:
        p = _hand_blf(tmp_path / "h.blf", objs, split)
        frames, t0, n = _both(p)
        assert n == 6 and (0x123, False) in frames and (0x1ABCDEF, True) in frames
        assert frames[(0x124, False)][2].tolist() == [8]
        _both(p, channel="-1")
        _both(p, channel="0")
    # an object cut at the very end is dropped by both
    p = _hand_blf(tmp_path / "c.blf", objs + [_obj(1, 1, 2, 9, _can(1, 0, 8, 0x127, d8))[:30]], (50,))
    assert _both(p)[2] == 6
    # unknown object header version, garbage between objects: python-can for all
    for bad in [objs[:2] + [_obj(1, 3, 2, 9, _can(1, 0, 8, 0x127, d8))] + objs[2:],
                objs[:2] + [b"\0" * 12] + objs[2:]]:
        p = _hand_blf(tmp_path / "b.blf", bad, (40,))
        try:
            slow = read_frames(p, "blf", fast=False, progress=False)
        except InputError as e:
            with pytest.raises(InputError, match="cannot parse"):
                read_frames(p, "blf", fast=True, progress=False)
            assert "cannot parse" in str(e)
        else:
            _same_frames(slow, read_frames(p, "blf", fast=True, progress=False))
        with pytest.raises(vcan._Fallback):
            _fast_only(p)


@pytest.mark.parametrize("cut", [0.5, 0.999])
def test_truncated_blf(tmp_path, cut):
    p = _writer_log(tmp_path / "t.blf", n=4000)
    raw = p.read_bytes()
    p.write_bytes(raw[:int(len(raw) * cut)])
    try:
        slow = read_frames(p, "blf", fast=False, progress=False)
    except InputError:
        with pytest.raises(InputError):
            read_frames(p, "blf", fast=True, progress=False)
    else:
        _same_frames(slow, read_frames(p, "blf", fast=True, progress=False))


MINUTES = 60


def test_one_hour_100hz_13_message_blf(tmp_path, capsys):
    n = MINUTES * 60 * 100
    rng = np.random.default_rng(0)
    data = rng.integers(0, 256, size=(n * len(IDS), 8), dtype=np.uint8)
    p = tmp_path / "big.blf"
    t0 = time.perf_counter()
    w = can.BLFWriter(str(p))
    k = 0
    for i in range(n):
        ts = 1_700_000_000.0 + i / 100.0
        for fid in IDS:
            w.on_message_received(can.Message(timestamp=ts, arbitration_id=fid, is_extended_id=fid > 0x7FF,
                                              data=data[k].tobytes(), channel=0))
            k += 1
    w.stop()
    tw = time.perf_counter() - t0
    dbc = _big_dbc(tmp_path / "big.dbc")
    vcan._blf_scanner()                                    # compile / load from numba's cache first
    t0 = time.perf_counter()
    df = v.load_measured(p, dbc=dbc, progress=False, interpolation="nearest")
    dt = time.perf_counter() - t0
    t0 = time.perf_counter()
    fr, _, nf = read_frames(p, "blf", fast=True, progress=False)
    dr = time.perf_counter() - t0
    with capsys.disabled():
        print(f"\n[validation] BLF {MINUTES} min x 100 Hz, 13 messages / 50 signals, {nf / 1e6:.2f} M frames "
              f"({p.stat().st_size / 1e6:.0f} MB, written by BLFWriter in {tw:.1f} s): read_frames {dr:.2f} s, "
              f"imported in {dt:.2f} s")
    assert nf == n * len(IDS) and df.shape == (n, 51)
    raw0 = data[0::len(IDS), 0].astype(float) + 256.0 * data[0::len(IDS), 1]
    assert np.allclose(df["Sig00"].to_numpy(), 0.01 * raw0)
