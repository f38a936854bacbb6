"""Comparison of simulated and measured signals and of scalar metrics.

Every metric is defined in docs/validation.md. Errors are ``simulated - measured``.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Mapping

import numpy as np
import pandas as pd

from .. import units as U
from ..errors import InputError
from .resample import grid, interpolate, sample_rate

TRACE_TOLERANCE_MPH = 2.0
MOVING_THRESHOLD_MPS = 0.1


def pct_error(simulated, measured):
    """The reference tables' % error of a scalar: (simulated - measured) / measured * 100.
    NaN when measured is 0 or either value is missing."""
    try:
        s, m = float(simulated), float(measured)
    except (TypeError, ValueError):
        return float("nan")
    if not (math.isfinite(s) and math.isfinite(m)) or m == 0.0:
        return float("nan")
    return (s - m) / m * 100.0


@dataclass
class SignalComparison:
    """Metrics of one signal over a window (errors = simulated - measured; see docs/validation.md).

    signal; window_start_s, window_end_s (simulated time actually compared); rate_hz (comparison
    grid); n_samples (grid points where both exist); error_min, error_max (range of the error);
    mean_error (bias); mae; rmse; mape_pct (over |measured| > mape_floor, whose count is
    mape_samples); r2 (coefficient of determination of the measured signal by the simulated one);
    mean_sim, mean_meas, mean_error_pct (% error of the means); integral_sim, integral_meas (time
    integrals, signal unit x s) and integral_error_pct; scale (least-squares factor k in
    measured ~ k * simulated); slope, intercept (measured ~ slope * simulated + intercept);
    for speed signals (name ending _mps): driving_time_s (measured speed > moving threshold),
    trace_miss_s and trace_miss_pct (% of driving time with |delta v| > the tolerance, 2 mph);
    None for other signals.
    """
    signal: str
    window_start_s: float
    window_end_s: float
    rate_hz: float
    n_samples: int
    error_min: float
    error_max: float
    mean_error: float
    mae: float
    rmse: float
    mape_pct: float
    mape_samples: int
    r2: float
    mean_sim: float
    mean_meas: float
    mean_error_pct: float
    integral_sim: float
    integral_meas: float
    integral_error_pct: float
    scale: float
    slope: float
    intercept: float
    driving_time_s: float | None = None
    trace_miss_s: float | None = None
    trace_miss_pct: float | None = None

    def as_dict(self) -> dict:
        """Plain dict with NaN as None (JSON-ready)."""
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in asdict(self).items()}


def r_squared(simulated, measured) -> float:
    """Coefficient of determination of ``measured`` by ``simulated``:
    1 - sum((m - s)^2) / sum((m - mean(m))^2); NaN if measured is constant."""
    s = np.asarray(simulated, float)
    m = np.asarray(measured, float)
    ok = np.isfinite(s) & np.isfinite(m)
    s, m = s[ok], m[ok]
    ss_tot = float(np.sum((m - m.mean()) ** 2)) if m.size else 0.0
    if ss_tot == 0.0:
        return float("nan")
    return 1.0 - float(np.sum((m - s) ** 2)) / ss_tot


def trace_miss(sim_speed_mps, meas_speed_mps, dt_s, tolerance_mph: float = TRACE_TOLERANCE_MPH,
               moving_threshold_mps: float = MOVING_THRESHOLD_MPS) -> tuple[float, float, float]:
    """(driving_time_s, miss_s, miss_pct) on a uniform grid of step dt_s: driving time is where the
    measured speed exceeds moving_threshold_mps; a miss is a driving sample with
    |v_sim - v_meas| > tolerance_mph (converted with phevsim.units)."""
    s = np.asarray(sim_speed_mps, float)
    m = np.asarray(meas_speed_mps, float)
    ok = np.isfinite(s) & np.isfinite(m)
    driving = ok & (m > moving_threshold_mps)
    miss = driving & (np.abs(s - m) > U.mph_to_mps(tolerance_mph))
    d = float(driving.sum() * dt_s)
    ms = float(miss.sum() * dt_s)
    return d, ms, (ms / d * 100.0 if d > 0 else float("nan"))


def _series(obj, name, which):
    if isinstance(obj, pd.DataFrame):
        if "time_s" not in obj.columns:
            raise InputError(f"compare: the {which} frame has no time_s column")
        if name not in obj.columns:
            raise InputError(f"compare: the {which} frame has no column '{name}'")
        return obj["time_s"].to_numpy(float), obj[name].to_numpy(float)
    if isinstance(obj, tuple) and len(obj) == 2:
        return np.asarray(obj[0], float), np.asarray(obj[1], float)
    raise InputError(f"compare: the {which} data must be a DataFrame with time_s or a (time_s, values) pair")


def compare_signal(sim, meas, signal: str = "speed_mps", *, meas_signal: str | None = None,
                   window: tuple[float, float] | None = None, rate_hz: float | None = None,
                   mape_floor: float | None = None, trace_tolerance_mph: float = TRACE_TOLERANCE_MPH,
                   moving_threshold_mps: float = MOVING_THRESHOLD_MPS) -> SignalComparison:
    """Compare a simulated and a measured signal over a window of (simulated) time.

    Args:
        sim, meas: DataFrames with ``time_s`` (on the same clock: align the measured one first,
            e.g. ``align(...).apply(meas)``) or (time_s, values) pairs.
        signal: column to compare; ``meas_signal``: its name in meas if different.
        window: (start_s, end_s); default the overlap of the two records. The comparison is
            made on the uniform grid k / rate_hz inside window and overlap, both signals linearly
            interpolated there (no extrapolation), so every mean is a time mean.
        rate_hz: comparison grid; default the simulated signal's native rate.
        mape_floor: samples with |measured| <= mape_floor are left out of the MAPE (default 1 % of
            the largest |measured| in the window, so stops do not divide by ~0).
        trace_tolerance_mph, moving_threshold_mps: trace-miss definition (speed signals only).

    Returns:
        SignalComparison (see its docstring; ``.as_dict()`` for JSON).
    Raises:
        InputError for a missing column or an empty overlap.
    """
    name_m = meas_signal or signal
    ts, vs = _series(sim, signal, "simulated")
    tm, vm = _series(meas, name_m, "measured")
    lo = max(ts[0], tm[0])
    hi = min(ts[-1], tm[-1])
    if window is not None:
        lo, hi = max(lo, float(window[0])), min(hi, float(window[1]))
    if not hi > lo:
        raise InputError(f"compare {signal}: the simulated and measured records do not overlap"
                         + (f" in the window {tuple(window)}" if window is not None else ""))
    rate = float(rate_hz) if rate_hz else sample_rate(ts)
    if not np.isfinite(rate):
        raise InputError(f"compare {signal}: cannot infer a rate from the simulated time")
    g = grid(lo, hi, rate)
    s = interpolate(ts, vs, g, "linear")
    m = interpolate(tm, vm, g, "linear")
    ok = np.isfinite(s) & np.isfinite(m)
    if ok.sum() < 2:
        raise InputError(f"compare {signal}: fewer than 2 samples with both signals in the window")
    s, m, gg = s[ok], m[ok], g[ok]
    e = s - m
    floor = 0.01 * float(np.max(np.abs(m))) if mape_floor is None else float(mape_floor)
    pm = np.abs(m) > floor
    mape = float(np.mean(np.abs(e[pm]) / np.abs(m[pm])) * 100.0) if pm.any() else float("nan")
    int_s = float(np.trapezoid(s, gg)) if hasattr(np, "trapezoid") else float(np.trapz(s, gg))
    int_m = float(np.trapezoid(m, gg)) if hasattr(np, "trapezoid") else float(np.trapz(m, gg))
    ss = float(np.dot(s, s))
    scale = float(np.dot(s, m) / ss) if ss > 0 else float("nan")
    if np.ptp(s) > 0:
        slope, intercept = (float(x) for x in np.polyfit(s, m, 1))
    else:
        slope, intercept = float("nan"), float("nan")
    drive = miss = miss_pct = None
    if signal.endswith("_mps"):
        drive, miss, miss_pct = trace_miss(s, m, 1.0 / rate, trace_tolerance_mph, moving_threshold_mps)
    return SignalComparison(
        signal=signal, window_start_s=float(gg[0]), window_end_s=float(gg[-1]), rate_hz=rate,
        n_samples=int(ok.sum()), error_min=float(e.min()), error_max=float(e.max()), mean_error=float(e.mean()),
        mae=float(np.mean(np.abs(e))), rmse=float(np.sqrt(np.mean(e * e))), mape_pct=mape, mape_samples=int(pm.sum()),
        r2=r_squared(s, m), mean_sim=float(s.mean()), mean_meas=float(m.mean()),
        mean_error_pct=pct_error(s.mean(), m.mean()), integral_sim=int_s, integral_meas=int_m,
        integral_error_pct=pct_error(int_s, int_m), scale=scale, slope=slope, intercept=intercept,
        driving_time_s=drive, trace_miss_s=miss, trace_miss_pct=miss_pct)


def compare_signals(sim: pd.DataFrame, meas: pd.DataFrame, signals=None, *, window=None, rate_hz=None,
                    **kw) -> dict[str, SignalComparison]:
    """compare_signal for several columns at once: {column: SignalComparison}.

    ``signals``: the columns to compare (default: every column but time_s/segment present in both
    frames with at least two finite measured values); other arguments as for compare_signal.
    Columns that cannot be compared (no overlap, all NaN) are left out.
    """
    if signals is None:
        signals = [c for c in meas.columns if c not in ("time_s", "segment") and c in sim.columns
                   and pd.api.types.is_numeric_dtype(meas[c]) and int(np.isfinite(meas[c].to_numpy(float)).sum()) >= 2]
    out = {}
    for c in signals:
        try:
            out[c] = compare_signal(sim, meas, c, window=window, rate_hz=rate_hz, **kw)
        except InputError:
            if c not in meas.columns or c not in sim.columns:
                raise
    return out


def compare_scalars(simulated: Mapping, measured: Mapping, names=None) -> pd.DataFrame:
    """Scalar metrics against measured values, with the reference tables' % error.

    Args:
        simulated: {metric: value} (e.g. Result.summary, or the performance / E&EC results).
        measured: {metric: value} or {metric: {"value": v, "unit": "s", "label": "0-60 mph"}}.
        names: metrics to report, in order (default: the measured ones, in their order).

    Returns:
        DataFrame indexed by metric with columns label, unit, measured, simulated,
        error (= simulated - measured), error_pct (= (simulated - measured) / measured * 100),
        abs_error_pct. A metric with no simulated value (or a measured 0) has NaN errors.
        ``as_records(df)`` turns it into JSON-ready dicts.
    """
    names = list(measured) if names is None else list(names)
    rows = []
    for k in names:
        if k not in measured:
            raise InputError(f"compare_scalars: no measured value for '{k}'")
        mv = measured[k]
        label, unit = k, None
        if isinstance(mv, Mapping):
            if "value" not in mv:
                raise InputError(f"compare_scalars: measured '{k}' needs a 'value'")
            label, unit, mv = mv.get("label", k), mv.get("unit"), mv["value"]
        try:
            m = float(mv)
        except (TypeError, ValueError):
            raise InputError(f"compare_scalars: measured '{k}' is not a number ({mv!r})") from None
        sv = simulated.get(k) if isinstance(simulated, Mapping) else None
        try:
            s = float(sv) if sv is not None else float("nan")
        except (TypeError, ValueError):
            raise InputError(f"compare_scalars: simulated '{k}' is not a number ({sv!r})") from None
        pe = pct_error(s, m)
        rows.append({"metric": k, "label": label, "unit": unit, "measured": m, "simulated": s,
                     "error": s - m, "error_pct": pe, "abs_error_pct": abs(pe)})
    df = pd.DataFrame(rows, columns=["metric", "label", "unit", "measured", "simulated", "error", "error_pct",
                                     "abs_error_pct"])
    return df.set_index("metric")


def as_records(df: pd.DataFrame) -> list[dict]:
    """Rows of a compare_scalars frame as dicts (metric included), NaN -> None."""
    out = []
    for k, row in df.iterrows():
        d = {"metric": k}
        for c, v in row.items():
            d[c] = None if (isinstance(v, float) and not math.isfinite(v)) else v
        out.append(d)
    return out
