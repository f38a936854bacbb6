"""Named, parameterised filters for measured (and simulated) signals.

A filter is written as a spec string ``"name:arg[,key=value...]"`` and filters can be chained
with ``|``::

    apply_filter(df, "moving_average:21")          # centred 21-sample moving average
    apply_filter(df, "rolling_mean:200s")          # centred 200 s rolling mean (time window)
    apply_filter(df, "rolling_mean:200s,align=trailing")
    apply_filter(df["speed_mps"], "median:5|moving_average:21", time=df["time_s"])

Registered filters (``available()``):

- ``moving_average:N`` — mean of N consecutive samples centred on each sample (the reference's
  21-sample moving average); near the ends the window shrinks to the samples that exist.
  ``align=trailing`` uses the N samples ending at each sample.
- ``rolling_mean:W`` — mean of the samples whose time lies in a window of W seconds (``200s``,
  ``3.5min``, ``1h``; a bare number is seconds) centred on each sample (``align=trailing``: the
  W seconds ending at it). Works on non-uniform time stamps; needs the time (``time_s``).
- ``median:N`` — centred N-sample running median (spike removal).
- ``lowpass:F`` — zero-phase 2nd-order Butterworth low-pass at F Hz (``0.5hz`` or 0.5;
  ``order=k``); needs a uniform time base.

NaN samples are ignored by the means (a window of only NaN gives NaN).
New filters: ``@register("name")`` on a function ``f(values, time_s, arg, **kw) -> values``.
"""
from __future__ import annotations

import re
from typing import Callable

import numpy as np
import pandas as pd

from ..errors import InputError

_REGISTRY: dict[str, Callable] = {}
_DOCS: dict[str, str] = {}


def register(name: str, doc: str = ""):
    """Decorator adding a filter ``f(values: ndarray, time_s: ndarray | None, arg: str | None, **kw)``."""
    def deco(f):
        _REGISTRY[name] = f
        _DOCS[name] = doc or ((f.__doc__ or "").strip().splitlines() or [""])[0]
        return f
    return deco


def available() -> dict[str, str]:
    """{name: one-line description} of the registered filters."""
    return dict(_DOCS)


def _int_arg(name, arg) -> int:
    try:
        n = int(str(arg))
    except (TypeError, ValueError):
        raise InputError(f"filter {name}: the window must be a whole number of samples, got '{arg}'") from None
    if n < 1:
        raise InputError(f"filter {name}: the window must be at least 1 sample, got {n}")
    return n


_DUR = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:e[-+]?\d+)?)\s*(s|sec|ms|min|h)?\s*$", re.I)


def parse_duration_s(text) -> float:
    """'200s' -> 200.0, '3.5min' -> 210.0, '1h' -> 3600.0, '250ms' -> 0.25, 12 -> 12.0."""
    m = _DUR.match(str(text))
    if not m:
        raise InputError(f"'{text}' is not a duration (e.g. 200s, 3.5min, 1h)")
    v = float(m.group(1))
    return v * {"s": 1.0, "sec": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0}[(m.group(2) or "s").lower()]


def _align(kw, name) -> bool:
    a = kw.pop("align", "center")
    if a not in ("center", "centre", "trailing"):
        raise InputError(f"filter {name}: align must be center or trailing, got '{a}'")
    return a != "trailing"


def _no_more(kw, name):
    if kw:
        raise InputError(f"filter {name}: unknown option '{sorted(kw)[0]}'")


@register("moving_average", "centred N-sample moving average (moving_average:21)")
def _moving_average(v, t, arg, **kw):
    n = _int_arg("moving_average", arg)
    center = _align(kw, "moving_average")
    _no_more(kw, "moving_average")
    return pd.Series(v).rolling(n, center=center, min_periods=1).mean().to_numpy()


@register("rolling_mean", "centred rolling mean over a time window (rolling_mean:200s)")
def _rolling_mean(v, t, arg, **kw):
    if t is None:
        raise InputError("filter rolling_mean needs the time (time_s)")
    w = parse_duration_s(arg)
    if w <= 0:
        raise InputError("filter rolling_mean: the window must be positive")
    center = _align(kw, "rolling_mean")
    _no_more(kw, "rolling_mean")
    t = np.asarray(t, float)
    vv = np.asarray(v, float)
    ok = np.isfinite(vv)
    c = np.concatenate([[0.0], np.cumsum(np.where(ok, vv, 0.0))])
    k = np.concatenate([[0], np.cumsum(ok)])
    if center:
        lo = np.searchsorted(t, t - w / 2.0, side="left")
        hi = np.searchsorted(t, t + w / 2.0, side="right")
    else:
        lo = np.searchsorted(t, t - w, side="right")
        hi = np.arange(1, t.size + 1)
    cnt = k[hi] - k[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(cnt > 0, (c[hi] - c[lo]) / np.maximum(cnt, 1), np.nan)


@register("median", "centred N-sample running median (median:5)")
def _median(v, t, arg, **kw):
    n = _int_arg("median", arg)
    _no_more(kw, "median")
    return pd.Series(v).rolling(n, center=True, min_periods=1).median().to_numpy()


@register("lowpass", "zero-phase Butterworth low-pass (lowpass:0.5hz[,order=2])")
def _lowpass(v, t, arg, **kw):
    from scipy import signal as sps

    if t is None:
        raise InputError("filter lowpass needs the time (time_s)")
    m = re.match(r"^\s*([0-9]*\.?[0-9]+)\s*(hz)?\s*$", str(arg), re.I)
    if not m:
        raise InputError(f"filter lowpass: '{arg}' is not a frequency (e.g. 0.5hz)")
    fc = float(m.group(1))
    try:
        order = int(kw.pop("order", 2))
    except ValueError:
        raise InputError("filter lowpass: order must be a whole number") from None
    _no_more(kw, "lowpass")
    t = np.asarray(t, float)
    dt = np.diff(t)
    if dt.size == 0 or np.ptp(dt) > 1e-6 * max(np.median(dt), 1e-12) + 1e-9:
        raise InputError("filter lowpass needs a uniform time base: resample first")
    fs = 1.0 / float(np.median(dt))
    if not 0 < fc < fs / 2:
        raise InputError(f"filter lowpass: {fc} Hz must be below half the sample rate ({fs / 2:g} Hz)")
    sos = sps.butter(order, fc, fs=fs, output="sos")
    vv = np.asarray(v, float)
    ok = np.isfinite(vv)
    out = np.full_like(vv, np.nan)
    if ok.sum() > 3 * (2 * order + 1):
        filled = np.interp(np.arange(vv.size), np.flatnonzero(ok), vv[ok])
        out = sps.sosfiltfilt(sos, filled)
        out[~ok] = np.nan
    return out


def parse(spec: str) -> list[tuple[str, str | None, dict]]:
    """'a:1|b:2s,k=v' -> [("a", "1", {}), ("b", "2s", {"k": "v"})]; InputError for unknown names."""
    if not isinstance(spec, str) or not spec.strip():
        raise InputError("a filter spec must be a non-empty string like 'moving_average:21'")
    out = []
    for part in spec.split("|"):
        part = part.strip()
        name, _, rest = part.partition(":")
        name = name.strip()
        if name not in _REGISTRY:
            raise InputError(f"unknown filter '{name}' (available: {', '.join(sorted(_REGISTRY))})")
        args = [a.strip() for a in rest.split(",")] if rest else []
        arg = None
        kw = {}
        for a in args:
            if "=" in a:
                k, _, v = a.partition("=")
                kw[k.strip()] = v.strip()
            elif arg is None:
                arg = a
            else:
                raise InputError(f"filter {name}: more than one positional argument in '{part}'")
        out.append((name, arg, kw))
    return out


def get(spec: str) -> Callable:
    """A function f(values, time_s=None) -> ndarray applying the (possibly chained) filter spec."""
    steps = parse(spec)

    def f(values, time_s=None):
        v = np.asarray(values, float)
        t = None if time_s is None else np.asarray(time_s, float)
        for name, arg, kw in steps:
            v = np.asarray(_REGISTRY[name](v, t, arg, **dict(kw)), float)
        return v
    f.__name__ = spec
    return f


def apply_filter(data, spec: str, columns=None, time=None):
    """Apply a filter spec to a DataFrame, a Series or an array.

    DataFrame: filters ``columns`` (default every numeric column except time_s and integer state
    columns such as gear/mode/segment), using its ``time_s``; returns a new frame with the same
    columns and ``attrs["filters"]`` extended with the spec. Series/array: returns the same kind;
    give ``time`` (seconds) for time-window filters.
    """
    f = get(spec)
    if isinstance(data, pd.DataFrame):
        from .resample import STATE_COLUMNS

        t = data["time_s"].to_numpy(float) if "time_s" in data.columns else time
        out = data.copy()
        if columns is None:
            columns = [c for c in data.columns if c != "time_s" and c not in STATE_COLUMNS
                       and pd.api.types.is_numeric_dtype(data[c])]
        for c in columns:
            if c not in data.columns:
                raise InputError(f"filter {spec}: no column '{c}'")
            out[c] = f(data[c].to_numpy(float), t)
        out.attrs = dict(data.attrs)
        out.attrs["filters"] = list(data.attrs.get("filters", [])) + [spec]
        return out
    if isinstance(data, pd.Series):
        return pd.Series(f(data.to_numpy(float), time), index=data.index, name=data.name)
    return f(data, time)
