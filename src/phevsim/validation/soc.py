"""State of charge from a logged pack current (coulomb counting).

Sign convention (docs/spec.md, 8. Electrical system): battery current > 0 is charging, < 0 discharging.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import InputError


def _inputs(data, current, time):
    if isinstance(data, pd.DataFrame):
        for c in (time, current):
            if c not in data.columns:
                raise InputError(f"reconstruct_soc: no column '{c}'")
        return data[time].to_numpy(float), data[current].to_numpy(float), data.index
    if isinstance(data, tuple) and len(data) == 2:
        t, i = np.asarray(data[0], float), np.asarray(data[1], float)
        if t.shape != i.shape:
            raise InputError("reconstruct_soc: time and current differ in length")
        return t, i, None
    raise InputError("reconstruct_soc: data must be a DataFrame or a (time_s, current_a) pair")


def charge_throughput_as(t, i, coulombic_efficiency: float = 1.0) -> np.ndarray:
    """Cumulative effective charge into the pack [A·s] at each sample, trapezoidal: each step's mean
    current is counted times the efficiency when charging and divided by it when discharging.
    NaN currents are interpolated from their neighbours."""
    t = np.asarray(t, float)
    i = np.asarray(i, float)
    if t.size == 0:
        return np.zeros(0)
    if np.any(np.diff(t) < 0):
        raise InputError("reconstruct_soc: time goes backwards")
    ok = np.isfinite(i)
    if not ok.any():
        raise InputError("reconstruct_soc: the current has no valid sample")
    if not ok.all():
        i = np.interp(t, t[ok], i[ok])
    eta = float(coulombic_efficiency)
    if not 0.0 < eta <= 1.0:
        raise InputError(f"reconstruct_soc: coulombic_efficiency must be in (0, 1], got {eta}")
    im = 0.5 * (i[1:] + i[:-1])
    eff = np.where(im > 0, im * eta, im / eta)
    return np.concatenate([[0.0], np.cumsum(eff * np.diff(t))])


def reconstruct_soc(data, capacity_ah: float, soc0: float, *, current: str = "battery_current_a",
                    time: str = "time_s", coulombic_efficiency: float = 1.0) -> pd.Series:
    """SOC (0-1) from a logged current by coulomb counting.

        SOC(t) = soc0 + Q(t) / (3600 * capacity_ah),
        Q(t)   = integral of I_eff dt (trapezoid), I_eff = eta * I if I > 0 (charging) else I / eta

    Args:
        data: a DataFrame with ``time`` [s] and ``current`` [A] columns (e.g. load_measured's), or
            a (time_s, current_a) pair of arrays.
        capacity_ah: the pack capacity assumed [Ah] (state it: it sets the result's slope).
        soc0: SOC at the first sample (0-1).
        current, time: column names (default battery_current_a, time_s).
        coulombic_efficiency: eta, applied both ways as in the simulator's battery model (the
            thesis vehicle uses 0.99; default 1.0 = plain coulomb counting).

    Returns:
        Series ``soc_reconstructed`` (same index as the frame). It is not clipped to [0, 1], so a
        wrong capacity or current offset shows.
    """
    if not capacity_ah or capacity_ah <= 0:
        raise InputError(f"reconstruct_soc: capacity_ah must be positive, got {capacity_ah}")
    if not 0.0 <= float(soc0) <= 1.0:
        raise InputError(f"reconstruct_soc: soc0 must be in 0..1 (a fraction), got {soc0}")
    t, i, index = _inputs(data, current, time)
    q = charge_throughput_as(t, i, coulombic_efficiency)
    soc = float(soc0) + q / (3600.0 * float(capacity_ah))
    return pd.Series(soc, index=index, name="soc_reconstructed")


def estimate_capacity_ah(data, *, current: str = "battery_current_a", soc: str = "soc", time: str = "time_s",
                         coulombic_efficiency: float = 1.0) -> float:
    """The capacity [Ah] that best explains a logged SOC by the logged current: least squares of
    Q(t) = C * 3600 * (SOC(t) - SOC(0)) over the samples (Q as in reconstruct_soc). Needs the SOC
    to move by at least 1 %."""
    if not isinstance(data, pd.DataFrame):
        raise InputError("estimate_capacity_ah: data must be a DataFrame")
    for c in (time, current, soc):
        if c not in data.columns:
            raise InputError(f"estimate_capacity_ah: no column '{c}'")
    t = data[time].to_numpy(float)
    q = charge_throughput_as(t, data[current].to_numpy(float), coulombic_efficiency)
    s = data[soc].to_numpy(float)
    ok = np.isfinite(s)
    ds = s[ok] - s[ok][0]
    if np.ptp(ds) < 0.01:
        raise InputError("estimate_capacity_ah: the SOC moves by less than 1 %; cannot estimate a capacity")
    return float(np.dot(q[ok], ds) / np.dot(ds, ds) / 3600.0)
