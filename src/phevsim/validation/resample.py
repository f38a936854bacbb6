"""Putting signals on one time base: uniform grids, interpolation and resampling."""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import pandas as pd

from ..errors import InputError

METHODS = ("linear", "previous", "nearest", "mean")
# integer-valued state columns of the simulator: held, never interpolated, under method "auto"
STATE_COLUMNS = {"mode", "key", "gear", "engine_on", "fan_state", "sport_mode", "motor_available",
                 "regen_enabled", "segment"}
MAX_GRID_SAMPLES = 100_000_000   # a longer grid (800 MB per column) is taken as a mistaken rate_hz


def nice_rate(rate_hz: float) -> float:
    """A sample rate rounded to 3 significant figures (10.0003 Hz -> 10 Hz)."""
    if not np.isfinite(rate_hz) or rate_hz <= 0:
        raise InputError(f"cannot infer a sample rate ({rate_hz})")
    digits = 2 - int(math.floor(math.log10(rate_hz)))
    return float(round(rate_hz, digits))


def sample_rate(t) -> float:
    """Native sample rate [Hz] of a time vector: 1 / median step, rounded to 3 significant figures."""
    t = np.asarray(t, float)
    d = np.diff(t)
    d = d[d > 0]
    if d.size == 0:
        return float("nan")
    return nice_rate(1.0 / float(np.median(d)))


def grid(start_s: float, end_s: float, rate_hz: float) -> np.ndarray:
    """Uniform times k / rate_hz for every integer k with start_s <= k/rate_hz <= end_s."""
    if not rate_hz or rate_hz <= 0 or not np.isfinite(rate_hz):
        raise InputError(f"rate_hz must be a positive number, got {rate_hz}")
    n = (end_s - start_s) * rate_hz
    if not (math.isfinite(start_s * rate_hz) and math.isfinite(end_s * rate_hz)) or n > MAX_GRID_SAMPLES:
        raise InputError(f"rate_hz {rate_hz:g} over {end_s - start_s:g} s would give {n:.3g} samples "
                         f"(more than {MAX_GRID_SAMPLES:.0e}); choose a lower rate_hz")
    k0 = math.ceil(start_s * rate_hz - 1e-6)
    k1 = math.floor(end_s * rate_hz + 1e-6)
    if k1 < k0:
        return np.empty(0)
    return np.arange(k0, k1 + 1, dtype=float) / rate_hz


def _method_for(column: str, method) -> str:
    if isinstance(method, Mapping):
        m = method.get(column, method.get("*", "auto"))
    else:
        m = method
    if m == "auto":
        m = "previous" if column in STATE_COLUMNS else "linear"
    if m not in METHODS:
        raise InputError(f"interpolation '{m}' for '{column}' is not one of auto, {', '.join(METHODS)}")
    return m


def interpolate(t, v, tq, method: str = "linear", max_gap_s: float | None = None, rate_hz: float | None = None):
    """Values of the samples (t, v) at the times tq.

    ``linear``: straight line between the neighbours; ``previous``: last sample at or before tq
    (zero-order hold, what a CAN receiver knows); ``nearest``; ``mean``: average of the samples in
    the bin [tq - 1/(2 rate), tq + 1/(2 rate)) (for down-sampling; needs ``rate_hz``; empty bins fall
    back to linear). Outside [t[0], t[-1]] the result is NaN (no extrapolation); so is any point
    inside a gap between samples longer than ``max_gap_s``. NaN samples are ignored.
    """
    t = np.asarray(t, float)
    v = np.asarray(v, float)
    tq = np.asarray(tq, float)
    ok = np.isfinite(v) & np.isfinite(t)
    if not ok.all():
        t, v = t[ok], v[ok]
    out = np.full(tq.shape, np.nan)
    if t.size == 0:
        return out
    eps = 1e-9 * max(1.0, float(np.max(np.abs(t))))
    inside = (tq >= t[0] - eps) & (tq <= t[-1] + eps)
    if t.size == 1:
        out[inside] = v[0]
        return out
    if method == "linear" or method == "mean":
        out[inside] = np.interp(tq[inside], t, v)
    elif method == "previous":
        j = np.searchsorted(t, tq[inside] + eps, side="right") - 1
        out[inside] = v[np.clip(j, 0, t.size - 1)]
    elif method == "nearest":
        j = np.clip(np.searchsorted(t, tq[inside]), 1, t.size - 1)
        left = tq[inside] - t[j - 1] <= t[j] - tq[inside]
        out[inside] = np.where(left, v[j - 1], v[j])
    else:
        raise InputError(f"interpolation '{method}' is not one of {', '.join(METHODS)}")
    if method == "mean":
        if not rate_hz:
            raise InputError("interpolation 'mean' needs a rate")
        k0 = round(tq[0] * rate_hz) if tq.size else 0
        idx = np.floor(t * rate_hz + 0.5).astype(np.int64) - k0   # bin [k - 1/2, k + 1/2)
        keep = (idx >= 0) & (idx < tq.size)
        cnt = np.bincount(idx[keep], minlength=tq.size)
        s = np.bincount(idx[keep], weights=v[keep], minlength=tq.size)
        has = cnt > 0
        out[has] = s[has] / cnt[has]
    if max_gap_s is not None and t.size > 1:
        j = np.clip(np.searchsorted(t, tq, side="right"), 1, t.size - 1)
        gap = (t[j] - t[j - 1]) > max_gap_s
        exact = np.isclose(tq, t[j - 1], rtol=0, atol=eps) | np.isclose(tq, t[j], rtol=0, atol=eps)
        out[gap & ~exact] = np.nan
    return out


def assemble(series: Mapping[str, tuple], rate_hz: float | None = None, method="auto",
             max_gap_s: float | None = None, force_grid: bool = False) -> tuple[pd.DataFrame, float | None]:
    """One DataFrame (``time_s`` first) from per-channel samples ``{column: (t, v)}``.

    If every channel has the very same time vector and neither ``rate_hz`` nor ``force_grid`` is
    given, that time vector is kept. Otherwise the channels are interpolated onto the uniform grid
    k/rate over [earliest first sample, latest last sample], at ``rate_hz`` or, if None, at the
    native rate of the fastest channel. Returns (frame, grid rate or None if the native time was kept).
    """
    if not series:
        raise InputError("no channels to assemble")
    names = list(series)
    t_first = np.asarray(series[names[0]][0], float)
    same = all(len(series[n][0]) == len(t_first) and np.array_equal(np.asarray(series[n][0], float), t_first)
               for n in names[1:])
    if same and rate_hz is None and not force_grid:
        cols = {"time_s": t_first}
        for n in names:
            cols[n] = np.asarray(series[n][1], float)
        return pd.DataFrame(cols), None
    if rate_hz is None:
        rates = [sample_rate(series[n][0]) for n in names]
        rates = [r for r in rates if np.isfinite(r)]
        if not rates:
            raise InputError("cannot infer a sample rate: every channel has fewer than two samples")
        rate_hz = max(rates)
    starts = [series[n][0][0] for n in names if len(series[n][0])]
    ends = [series[n][0][-1] for n in names if len(series[n][0])]
    tg = grid(min(starts), max(ends), rate_hz)
    cols = {"time_s": tg}
    for n in names:
        t, v = series[n]
        cols[n] = interpolate(t, v, tg, _method_for(n, method), max_gap_s, rate_hz)
    return pd.DataFrame(cols), float(rate_hz)


def resample(df: pd.DataFrame, rate_hz: float, method="auto", start_s: float | None = None,
             end_s: float | None = None, max_gap_s: float | None = None, columns=None) -> pd.DataFrame:
    """Resample a time-series frame (``time_s`` + numeric columns) onto the uniform grid k / rate_hz.

    Args:
        df: frame with a ``time_s`` column in seconds (increasing).
        rate_hz: output rate [Hz]; the grid is every k/rate_hz in [start_s, end_s].
        method: "auto" (default: hold state columns such as gear/mode/key, linear for the rest),
            "linear", "previous", "nearest", "mean" (bin average, for down-sampling), or a dict
            {column: method} (key "*" for the rest).
        start_s, end_s: grid limits; default the first and last time of ``df``.
        max_gap_s: points inside a gap between samples longer than this are NaN.
        columns: columns to keep (default: every numeric column but time_s).

    Returns a new frame; ``attrs`` are copied and ``attrs["source"]["sample_rate_hz"]`` updated.
    Times outside the samples of a column give NaN (no extrapolation).
    """
    if "time_s" not in df.columns:
        raise InputError("resample: the frame has no time_s column")
    t = df["time_s"].to_numpy(float)
    if t.size == 0:
        raise InputError("resample: the frame is empty")
    s = t[0] if start_s is None else start_s
    e = t[-1] if end_s is None else end_s
    tg = grid(s, e, rate_hz)
    cols = {"time_s": tg}
    if columns is None:
        columns = [c for c in df.columns if c != "time_s" and pd.api.types.is_numeric_dtype(df[c])]
    for c in columns:
        if c not in df.columns:
            raise InputError(f"resample: no column '{c}'")
        cols[c] = interpolate(t, df[c].to_numpy(float), tg, _method_for(c, method), max_gap_s, rate_hz)
    out = pd.DataFrame(cols)
    out.attrs = _copy_attrs(df.attrs)
    src = out.attrs.get("source")
    if isinstance(src, dict):
        src["sample_rate_hz"] = float(rate_hz)
        src["n_samples"] = int(tg.size)
    return out


def _copy_attrs(attrs) -> dict:
    import copy
    return copy.deepcopy(dict(attrs))
