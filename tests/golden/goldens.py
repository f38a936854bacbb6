"""Golden outputs: what every preset computes on the standard events, stored so that a change of the
code's structure can be shown to leave the results alone.

A case is (preset, event, dt): the presets, on the 505, UDDS, HWFET and US06 cycles (from the default
initial SOC), the performance cycle in its three modes (hybrid, motor, engine; the motor mode only for a
car with a motor) and the E&EC event, at steps of 0.01 and 0.1 s. Each case stores

* its accounts, by name (the kernel's energy books, in J, and its counters);
* its summary, flattened to ``key/sub/...`` paths (the summary of ``phevsim run``, the figures of
  ``phevsim performance``, the metrics of ``phevsim eec``);
* its time series at a 1 s output, by channel.

Regenerate (only in a commit of its own that lists each difference and its cause)::

    .venv/bin/python tests/golden/goldens.py            # writes tests/golden/data/goldens.bin.xz
    .venv/bin/python tests/golden/goldens.py --diff     # compares without writing; lists the differences

Storage: one LZMA-compressed file; the accounts and the summaries exact (JSON, shortest round-trip
floats), the time series quantised per channel to 1e-8 of the channel's largest magnitude (an integer
per sample, stored as first or second differences, bytes shuffled by significance), so that a stored
sample is within half of 1e-8 of that magnitude of the computed one.
"""
from __future__ import annotations

import argparse
import json
import lzma
import math
import sys
import zlib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE / "data" / "goldens.bin.xz"

PRESETS = ("pttr", "thesis", "original", "stock", "series")
CYCLES = ("505", "udds", "hwfet", "us06")
MODES = ("hybrid", "motor", "engine")
DTS = (0.01, 0.1)
OUTPUT_DT_S = 1.0
QUANTUM = 1e-8          # of a channel's largest magnitude
# the channels that take whole values: compared for equality
DISCRETE = ("gear", "mode", "key", "engine_on")


def cases(presets=PRESETS):
    import phevsim
    out = []
    for p in presets:
        veh = phevsim.load_vehicle(p)
        has_motor = veh.controller.motor_enabled
        series = veh.generator.enabled   # (its engine never drives the wheels: no engine-only launch)
        for dt in DTS:
            out += [(p, f"cycle:{c}", dt) for c in CYCLES]
            out += [(p, f"performance:{m}", dt) for m in MODES
                    if (m != "motor" or has_motor) and (m != "engine" or not series)]
            out.append((p, "eec", dt))
    return out


def case_id(case) -> str:
    p, ev, dt = case
    return f"{p}|{ev}|{dt:g}"


def _flatten(obj, prefix="", out=None):
    out = {} if out is None else out
    if isinstance(obj, dict):
        for k, v in obj.items():
            _flatten(v, f"{prefix}{k}/", out)
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            _flatten(v, f"{prefix}{i}/", out)
    else:
        key = prefix[:-1]
        if isinstance(obj, (bool, np.bool_)) or obj is None or isinstance(obj, str):
            out[key] = obj if not isinstance(obj, np.bool_) else bool(obj)
        elif isinstance(obj, (int, float, np.integer, np.floating)):
            out[key] = float(obj)
        else:
            out[key] = str(obj)
    return out


def _every_second(res):
    ts = res.timeseries
    t = ts["time_s"].to_numpy()
    keep = np.isclose(t / OUTPUT_DT_S, np.round(t / OUTPUT_DT_S), rtol=0.0, atol=1e-6)
    return ts[keep].reset_index(drop=True)


def run_case(case) -> dict:
    """{"accounts": {name: value}, "summary": {path: value}, "timeseries": {channel: array}} of a case."""
    import phevsim
    from phevsim.core import accounts as ac
    from phevsim.events.eec import run_eec
    from phevsim.events.performance import run_performance
    p, ev, dt = case
    veh = phevsim.load_vehicle(p)
    if ev.startswith("cycle:"):
        res = phevsim.simulate(veh, ev.split(":", 1)[1], dt_s=dt, output_dt_s=_out_dt(dt))
        summary = res.summary
    elif ev.startswith("performance:"):
        summary, res = run_performance(veh, ev.split(":", 1)[1], dt_s=dt)
    else:
        summary, res = run_eec(veh, dt_s=dt)
    accounts = {name: float(res.accounts[i]) for name, i in ac.A.items()}
    ts = _every_second(res)
    return {"accounts": accounts, "summary": _flatten(summary),
            "timeseries": {c: ts[c].to_numpy(dtype=float) for c in ts.columns}}


def _out_dt(dt):
    """The largest output interval of at most 1 s that is a whole multiple of dt (1 s for both steps)."""
    n = max(1, int(round(OUTPUT_DT_S / dt)))
    return n * dt


# ------------------------------------------------------------------------------------------- storage
def _quantise(x: np.ndarray, scale: float, order: int) -> np.ndarray:
    v = np.round(x / (scale * QUANTUM)).astype(np.int64)
    for _ in range(order):
        v = np.diff(v, prepend=0)
    return v


def _encode_series(x: np.ndarray) -> tuple[float, int, bytes]:
    """(scale, difference order, bytes): the channel quantised to QUANTUM x scale, as first or second
    differences (whichever compresses better), its int64 bytes shuffled by significance."""
    scale = float(np.max(np.abs(x))) if len(x) else 0.0
    if not math.isfinite(scale):
        raise ValueError("non-finite channel")
    if scale == 0.0:
        return 0.0, 0, b""
    best = min(((o, _quantise(x, scale, o)) for o in (1, 2)), key=lambda c: len(zlib.compress(c[1].tobytes(), 6)))
    shuffled = np.frombuffer(best[1].tobytes(), np.uint8).reshape(-1, 8).T.copy().tobytes()
    return scale, best[0], shuffled


def _decode_series(scale: float, order: int, n: int, raw: bytes) -> np.ndarray:
    if scale == 0.0:
        return np.zeros(n)
    v = np.frombuffer(np.frombuffer(raw, np.uint8).reshape(8, n).T.copy().tobytes(), np.int64)
    for _ in range(order):
        v = np.cumsum(v)
    return v.astype(float) * (scale * QUANTUM)


def save(results: dict, path: Path = DATA):
    """One LZMA stream: an 8-byte header length, the JSON header (accounts, summaries, channel scales and
    offsets), then the channels' bytes."""
    payload, meta = [], {"quantum": QUANTUM, "cases": {}}
    offset = 0
    for cid, r in results.items():
        chans = []
        for c, x in r["timeseries"].items():
            scale, order, raw = _encode_series(np.asarray(x, dtype=float))
            chans.append([c, scale, order, len(x), offset, len(raw)])
            payload.append(raw)
            offset += len(raw)
        meta["cases"][cid] = {"accounts": r["accounts"], "summary": r["summary"], "channels": chans}
    head = json.dumps(meta, allow_nan=True).encode("utf-8")
    blob = lzma.compress(len(head).to_bytes(8, "little") + head + b"".join(payload),
                         preset=9 | lzma.PRESET_EXTREME)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(blob)
    tmp.replace(path)


def load(path: Path = DATA) -> dict:
    """{case id: {"accounts", "summary", "timeseries", "scales"}} as stored."""
    raw = lzma.decompress(path.read_bytes())
    n_head = int.from_bytes(raw[:8], "little")
    meta = json.loads(raw[8:8 + n_head].decode("utf-8"))
    body = memoryview(raw)[8 + n_head:]
    out = {}
    for cid, m in meta["cases"].items():
        ts, scales = {}, {}
        for c, scale, order, n, off, size in m["channels"]:
            ts[c] = _decode_series(scale, order, n, bytes(body[off:off + size]))
            if c in DISCRETE:   # integer-valued: the quantum (far below 0.5) rounds back to the value
                ts[c] = np.round(ts[c])
            scales[c] = scale
        out[cid] = {"accounts": m["accounts"], "summary": m["summary"], "timeseries": ts, "scales": scales}
    return out


# ---------------------------------------------------------------------------------------- comparison
REL = 1e-9


def _close(a, b, rel=REL):
    if a is None or b is None or isinstance(a, (str, bool)) or isinstance(b, (str, bool)):
        return a == b
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= rel * max(abs(a), abs(b)) or abs(a - b) <= 1e-12


def differences(stored: dict, now: dict) -> list[str]:
    """Every difference of a case's outputs from the stored ones, one line each."""
    out = []
    for part in ("accounts", "summary"):
        s, n = stored[part], now[part]
        for k in sorted(set(s) | set(n)):
            if k not in n:
                out.append(f"{part} {k}: gone (was {s[k]!r})")
            elif k not in s:
                continue   # a figure added since the goldens were written changes nothing kept
            elif not _close(s[k], n[k]):
                out.append(f"{part} {k}: {s[k]!r} -> {n[k]!r}")
    s_ts, n_ts = stored["timeseries"], now["timeseries"]
    for c in sorted(set(s_ts) | set(n_ts)):
        if c not in s_ts:
            continue   # a new channel changes nothing kept
        if c not in n_ts:
            out.append(f"channel {c}: gone")
            continue
        a, b = s_ts[c], n_ts[c]
        if len(a) != len(b):
            out.append(f"channel {c}: {len(a)} samples -> {len(b)}")
            continue
        if c in DISCRETE:
            bad = np.flatnonzero(a != b)
        else:
            scale = stored.get("scales", {}).get(c, float(np.max(np.abs(a))) if len(a) else 0.0)
            tol = scale * QUANTUM + REL * np.maximum(np.abs(a), np.abs(b)) + 1e-12
            bad = np.flatnonzero(np.abs(a - b) > tol)
        if len(bad):
            i = bad[0]
            out.append(f"channel {c}: {len(bad)} samples differ, first at row {i}: {a[i]!r} -> {b[i]!r}")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--diff", action="store_true", help="compare with the stored goldens, write nothing")
    ap.add_argument("--only", default="", help="case ids containing this text")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(HERE.parents[1] / "src"))
    todo = [c for c in cases() if args.only in case_id(c)]
    results = {}
    for c in todo:
        results[case_id(c)] = run_case(c)
        print(case_id(c), flush=True)
    if args.diff:
        stored = load()
        n = 0
        for cid, r in results.items():
            d = differences(stored[cid], r) if cid in stored else ["not stored"]
            for line in d:
                print(f"{cid}: {line}")
            n += len(d)
        print(f"{n} differences in {len(results)} cases")
        return 1 if n else 0
    if args.only:
        stored = load() if DATA.exists() else {}
        stored = {k: {kk: v[kk] for kk in ("accounts", "summary", "timeseries")} for k, v in stored.items()}
        stored.update(results)
        results = stored
    save(results)
    print(f"wrote {DATA} ({DATA.stat().st_size / 1e6:.2f} MB, {len(results)} cases)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
