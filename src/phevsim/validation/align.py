"""Time alignment of measured data with a simulation by cross-correlating a signal (speed).

Convention: ``offset_s = t_measured - t_simulated`` of the same event, i.e. the measured log lags
the simulation by offset_s. :func:`shift_time` (and ``Alignment.apply``) subtracts it from the
measured ``time_s``, which puts the measured data on the simulation's clock.

Method (global and per segment): both signals are put on one uniform grid (k / rate_hz); for every
candidate lag the Pearson correlation coefficient of the overlapping, non-missing samples is
computed (sums from FFT cross-correlations of the signals, their squares and their validity
masks, so partial overlap and NaN gaps are exact, not zero-padded); the lag of the highest
coefficient wins, refined to a fraction of a sample by a parabola through the peak and its two
neighbours.
"""
from __future__ import annotations

import copy
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd
from scipy import signal as sps

from ..errors import InputError
from .resample import grid, interpolate, sample_rate


@dataclass
class Alignment:
    """A global time offset. ``offset_s``: t_measured - t_simulated; ``correlation``: Pearson r of the
    two signals at that offset over their overlap; ``lag_samples``: offset in grid samples
    (fractional when refined); ``rate_hz``: the correlation grid; ``method``: "xcorr" or "manual";
    ``overlap_s``: length of the overlap at the chosen offset."""
    offset_s: float
    correlation: float
    lag_samples: float
    rate_hz: float
    method: str
    signal: str
    overlap_s: float

    def apply(self, meas_df: pd.DataFrame) -> pd.DataFrame:
        """The measured frame on the simulation's clock (time_s - offset_s)."""
        return shift_time(meas_df, self.offset_s)

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class SegmentOffset:
    """The offset of one segment. ``start_s``/``end_s``: the segment window in simulated time;
    ``method``: "xcorr" (found), "manual" (given), or "global" (fell back to the global offset
    because the segment's signal is flat or its best correlation was below min_correlation; the
    reason is in ``note``)."""
    index: int
    name: str
    start_s: float
    end_s: float
    offset_s: float
    correlation: float
    method: str
    note: str = ""


@dataclass
class SegmentAlignment:
    """Per-segment offsets on top of a global alignment."""
    global_alignment: Alignment
    segments: list[SegmentOffset] = field(default_factory=list)

    @property
    def offsets(self) -> list[float]:
        return [s.offset_s for s in self.segments]

    def apply(self, meas_df: pd.DataFrame) -> pd.DataFrame:
        """The measured frame on the simulation's clock, segment by segment: the measured rows that
        fall in segment i's window [start_s + offset_i, end_s + offset_i) are shifted by -offset_i
        and tagged ``segment = i``; rows outside every segment are dropped. Sorted by time_s."""
        parts = []
        t = meas_df["time_s"].to_numpy(float)
        last = len(self.segments) - 1
        for s in self.segments:
            lo, hi = s.start_s + s.offset_s, s.end_s + s.offset_s
            sel = (t >= lo) & ((t <= hi) if s.index == last else (t < hi))
            part = meas_df.loc[sel].copy()
            part["time_s"] = part["time_s"] - s.offset_s
            part["segment"] = s.index
            parts.append(part)
        out = pd.concat(parts, ignore_index=True) if parts else meas_df.iloc[0:0].copy()
        out = out.sort_values("time_s", kind="stable").reset_index(drop=True)
        out.attrs = copy.deepcopy(dict(meas_df.attrs))
        out.attrs["alignment"] = self.as_dict()
        return out

    def as_dict(self) -> dict:
        return {"global": self.global_alignment.as_dict(), "segments": [asdict(s) for s in self.segments]}


def shift_time(df: pd.DataFrame, offset_s: float) -> pd.DataFrame:
    """A copy of ``df`` with ``time_s - offset_s`` (measured clock -> simulated clock)."""
    out = df.copy()
    out["time_s"] = out["time_s"].to_numpy(float) - float(offset_s)
    out.attrs = copy.deepcopy(dict(df.attrs))
    out.attrs["time_offset_s"] = float(offset_s)
    return out


# ------------------------------------------------------------------------------------------ core
def _frame_name(df: pd.DataFrame, which: str) -> str:
    """'the measured frame', or 'the measured log FILE' when the frame came from load_measured."""
    src = df.attrs.get("source")
    f = src.get("file") if isinstance(src, dict) else None
    return f"the {which} log {f}" if f else f"the {which} frame"


def _column(df: pd.DataFrame, name: str, which: str) -> tuple[np.ndarray, np.ndarray]:
    what = _frame_name(df, which)
    if "time_s" not in df.columns:
        raise InputError(f"align: {what} has no time_s column")
    if name not in df.columns:
        raise InputError(f"align: {what} has no column '{name}'")
    t = df["time_s"].to_numpy(float)
    v = df[name].to_numpy(float)
    if t.size < 3:
        raise InputError(f"align: {what} has fewer than 3 samples ({t.size})")
    if np.isfinite(v).sum() < 3:
        raise InputError(f"align: {what} has fewer than 3 values of '{name}' (the rest are empty or NaN)")
    return t, v


def _check_offset(offset_s, ts, tm, meas_df) -> float:
    """A hand-set offset: finite, and leaving at least 3 simulated samples inside the measured log."""
    off = float(offset_s)
    if not np.isfinite(off):
        raise InputError(f"align: offset {off:g} s is not a finite number of seconds")
    if ((ts >= tm[0] - off) & (ts <= tm[-1] - off)).sum() < 3:
        raise InputError(f"align: offset {off:g} s leaves no overlap of {_frame_name(meas_df, 'measured')} "
                         f"({tm[0]:g} to {tm[-1]:g} s, {tm[0] - off:g} to {tm[-1] - off:g} s on the simulated "
                         f"clock) with the simulation ({ts[0]:g} to {ts[-1]:g} s)")
    return off


def _on_grid(t, v, rate, lo=None, hi=None):
    lo = t[0] if lo is None else lo
    hi = t[-1] if hi is None else hi
    g = grid(lo, hi, rate)
    return g, interpolate(t, v, g, "linear")


def _pearson_lags(a: np.ndarray, b: np.ndarray):
    """Pearson r between a[n + k] and b[n] over the overlapping valid samples, for every lag k of
    correlate(a, b, 'full'). Returns (lags, r, overlap counts)."""
    ma = np.isfinite(a).astype(float)
    mb = np.isfinite(b).astype(float)
    a0 = np.where(ma > 0, a, 0.0)
    b0 = np.where(mb > 0, b, 0.0)
    # centre for numerical conditioning (the Pearson coefficient does not depend on it)
    ca = a0.sum() / max(ma.sum(), 1.0)
    cb = b0.sum() / max(mb.sum(), 1.0)
    a0 = np.where(ma > 0, a0 - ca, 0.0)
    b0 = np.where(mb > 0, b0 - cb, 0.0)

    def xc(x, y):
        return sps.correlate(x, y, mode="full", method="fft")

    n = np.rint(xc(ma, mb))
    sab = xc(a0, b0)
    sa = xc(a0, mb)
    sb = xc(ma, b0)
    saa = xc(a0 * a0, mb)
    sbb = xc(ma, b0 * b0)
    lags = sps.correlation_lags(a.size, b.size, mode="full")
    with np.errstate(invalid="ignore", divide="ignore"):
        num = n * sab - sa * sb
        va = n * saa - sa * sa
        vb = n * sbb - sb * sb
        scale = max(float(np.max(np.abs(va))) if va.size else 1.0, 1e-300)
        scale_b = max(float(np.max(np.abs(vb))) if vb.size else 1.0, 1e-300)
        ok = (va > 1e-10 * scale) & (vb > 1e-10 * scale_b) & (n >= 3)
        r = np.where(ok, num / np.sqrt(np.where(ok, va * vb, 1.0)), np.nan)
    return lags, np.clip(r, -1.0, 1.0), n


def _peak(lags, r, n, min_n, lag_lo, lag_hi, subsample):
    ok = np.isfinite(r) & (n >= min_n) & (lags >= lag_lo) & (lags <= lag_hi)
    if not ok.any():
        return None
    rr = np.where(ok, r, -np.inf)
    i = int(np.argmax(rr))
    lag = float(lags[i])
    if subsample and 0 < i < r.size - 1 and ok[i - 1] and ok[i + 1]:
        y0, y1, y2 = r[i - 1], r[i], r[i + 1]
        den = y0 - 2.0 * y1 + y2
        if den < 0:
            d = 0.5 * (y0 - y2) / den
            if abs(d) <= 1.0:
                lag += d
    return lag, float(r[i]), int(n[i])


def _correlation_at(ts, vs, tm, vm, offset):
    """Pearson r of sim(t) and meas(t + offset) over the simulated samples where both exist."""
    m = interpolate(tm, vm, ts + offset, "linear")
    ok = np.isfinite(m) & np.isfinite(vs)
    if ok.sum() < 3 or np.std(vs[ok]) == 0 or np.std(m[ok]) == 0:
        return float("nan"), 0.0
    r = float(np.corrcoef(vs[ok], m[ok])[0, 1])
    dt = np.median(np.diff(ts)) if ts.size > 1 else 0.0
    return r, float(ok.sum() * dt)


def _default_rate(ts, tm, rate_hz):
    if rate_hz is not None:
        if not rate_hz > 0:
            raise InputError(f"align: rate_hz must be positive, got {rate_hz}")
        return float(rate_hz)
    rates = [r for r in (sample_rate(ts), sample_rate(tm)) if np.isfinite(r)]
    return float(min(max(rates), 100.0)) if rates else 10.0


def align(sim_df: pd.DataFrame, meas_df: pd.DataFrame, signal: str = "speed_mps", *,
          meas_signal: str | None = None, rate_hz: float | None = None, max_lag_s: float | None = None,
          window: tuple[float, float] | None = None, offset_s: float | None = None,
          min_overlap: float = 0.5, subsample: bool = True) -> Alignment:
    """The global time offset of a measured log against a simulation, by cross-correlation.

    Args:
        sim_df, meas_df: frames with ``time_s`` and the signal column (e.g. Result.timeseries and
            the frame of load_measured).
        signal: column to correlate (default speed_mps); ``meas_signal``: its name in meas_df if
            different.
        rate_hz: correlation grid; default the faster of the two native rates, at most 100 Hz.
            The result is good to a fraction of one grid step.
        max_lag_s: search offsets in [-max_lag_s, +max_lag_s] only (default: every offset that
            leaves enough overlap).
        window: (start_s, end_s) in simulated time: correlate only this part of the simulation.
        offset_s: a hand-set offset: no search; the returned Alignment has method "manual" and
            the correlation at that offset.
        min_overlap: an offset is only considered if the overlapping samples are at least this
            fraction of the shorter signal (default 0.5), so a chance match of two short
            overlapping ends cannot win.
        subsample: refine the peak with a parabola through its neighbours (default True).

    Returns:
        Alignment(offset_s = t_meas - t_sim, correlation, lag_samples, rate_hz, method, signal,
        overlap_s). ``Alignment.apply(meas_df)`` puts the measured frame on the simulated clock.

    Raises:
        InputError if a column is missing or no offset has enough overlap with signal variance.
    """
    ts, vs = _column(sim_df, signal, "simulated")
    tm, vm = _column(meas_df, meas_signal or signal, "measured")
    if window is not None:
        lo, hi = window
        sel = (ts >= lo) & (ts <= hi)
        if sel.sum() < 3:
            raise InputError(f"align: window {window} holds fewer than 3 simulated samples")
        ts, vs = ts[sel], vs[sel]
    rate = _default_rate(ts, tm, rate_hz)
    if offset_s is not None:
        off = _check_offset(offset_s, ts, tm, meas_df)
        r, ov = _correlation_at(ts, vs, tm, vm, off)
        return Alignment(off, r, off * rate, rate, "manual", signal, ov)
    gs, xs = _on_grid(ts, vs, rate)
    gm, xm = _on_grid(tm, vm, rate)
    if gs.size < 3 or gm.size < 3:
        raise InputError("align: the signals are too short for the correlation grid")
    lags, r, n = _pearson_lags(xm, xs)
    base = gm[0] - gs[0]
    min_n = max(3, int(min_overlap * min(np.isfinite(xs).sum(), np.isfinite(xm).sum())))
    if max_lag_s is None:
        lo_l, hi_l = -np.inf, np.inf
    else:
        lo_l = (-max_lag_s - base) * rate
        hi_l = (max_lag_s - base) * rate
    pk = _peak(lags, r, n, min_n, lo_l, hi_l, subsample)
    if pk is None:
        raise InputError(f"align: no offset with enough overlap and variation of '{signal}' "
                         "(is the measured log of the same drive?)")
    lag, rmax, nn = pk
    return Alignment(float(base + lag / rate), rmax, float(lag + base * rate), rate, "xcorr", signal,
                     float(nn / rate))


def _segments_list(segments):
    """[(name, start, end)] from [(start, end)], [(name, start, end)] or a Cycle."""
    segs = getattr(segments, "segments", segments)
    out = []
    for i, s in enumerate(segs):
        if isinstance(s, dict):
            name, a, b = s.get("name", f"segment_{i}"), s["start_s"], s["end_s"]
        elif len(s) == 3:
            name, a, b = s
        elif len(s) == 2:
            (a, b), name = s, f"segment_{i}"
        else:
            raise InputError(f"align_segments: segment {i} must be (start_s, end_s) or (name, start_s, end_s)")
        a, b = float(a), float(b)
        if not b > a:
            raise InputError(f"align_segments: segment {i} ({name}) ends before it starts ({a} .. {b})")
        out.append((str(name), a, b))
    if not out:
        raise InputError("align_segments: no segments given")
    return out


def align_segments(sim_df: pd.DataFrame, meas_df: pd.DataFrame, segments, signal: str = "speed_mps", *,
                   meas_signal: str | None = None, global_offset=None, search_s: float = 60.0,
                   rate_hz: float | None = None, offsets=None, min_correlation: float = 0.5,
                   min_overlap: float = 0.9, subsample: bool = True) -> SegmentAlignment:
    """Per-segment offsets: each segment of the simulated run finds its own lag near the global one.

    Args:
        sim_df, meas_df, signal, meas_signal, rate_hz, subsample: as for :func:`align`.
        segments: the segment windows of the simulated run in simulated time: a list of
            (start_s, end_s) or (name, start_s, end_s), or a Cycle (its ``segments``).
        global_offset: None (found with :func:`align` over the whole run), a number of seconds
            (hand-set), or an Alignment.
        search_s: each segment's offset is searched in [global - search_s, global + search_s].
        offsets: hand-set offsets overriding the search, as a dict {segment index or name:
            seconds} or a list aligned with ``segments`` (None entries are searched).
        min_correlation: a segment whose best Pearson r is below this (or whose simulated signal
            is flat) keeps the global offset, with method "global" and the reason in ``note``.
        min_overlap: fraction of the segment that must overlap the measured log (default 0.9).

    Returns:
        SegmentAlignment(global_alignment, segments=[SegmentOffset(index, name, start_s, end_s,
        offset_s, correlation, method, note)]). ``.apply(meas_df)`` returns the measured frame on
        the simulated clock segment by segment, with a ``segment`` column.
    """
    segs = _segments_list(segments)
    if isinstance(global_offset, Alignment):
        g = global_offset
    elif global_offset is None:
        g = align(sim_df, meas_df, signal, meas_signal=meas_signal, rate_hz=rate_hz, subsample=subsample)
    else:
        g = align(sim_df, meas_df, signal, meas_signal=meas_signal, rate_hz=rate_hz, offset_s=float(global_offset))
    manual: dict[int, float] = {}
    if offsets is not None:
        if isinstance(offsets, dict):
            names = {n: i for i, (n, _, _) in enumerate(segs)}
            for k, v in offsets.items():
                i = names.get(k, k)
                if not isinstance(i, int) or not 0 <= i < len(segs):
                    raise InputError(f"align_segments: offsets: no segment {k!r}")
                if v is not None:
                    manual[i] = float(v)
        else:
            offsets = list(offsets)
            if len(offsets) != len(segs):
                raise InputError(f"align_segments: {len(offsets)} offsets for {len(segs)} segments")
            manual = {i: float(v) for i, v in enumerate(offsets) if v is not None}
        for i, v in manual.items():
            if not np.isfinite(v):
                raise InputError(f"align_segments: the offset of segment {segs[i][0]} is {v:g}, "
                                 "not a finite number of seconds")
    ts, vs = _column(sim_df, signal, "simulated")
    tm, vm = _column(meas_df, meas_signal or signal, "measured")
    rate = g.rate_hz if rate_hz is None else float(rate_hz)
    out = []
    for i, (name, a, b) in enumerate(segs):
        sel = (ts >= a) & (ts <= b)
        if i in manual:
            r, _ = _correlation_at(ts[sel], vs[sel], tm, vm, manual[i]) if sel.sum() >= 3 else (float("nan"), 0)
            out.append(SegmentOffset(i, name, a, b, manual[i], r, "manual"))
            continue
        if sel.sum() < 3 or np.nanstd(vs[sel]) == 0:
            r, _ = _correlation_at(ts[sel], vs[sel], tm, vm, g.offset_s) if sel.sum() >= 3 else (float("nan"), 0)
            out.append(SegmentOffset(i, name, a, b, g.offset_s, r, "global",
                                     f"simulated {signal} is flat in this segment"))
            continue
        gs, xs = _on_grid(ts[sel], vs[sel], rate, a, b)
        lo = a + g.offset_s - search_s
        hi = b + g.offset_s + search_s
        gm = grid(lo, hi, rate)
        xm = interpolate(tm, vm, gm, "linear")
        lags, r, n = _pearson_lags(xm, xs)
        base = gm[0] - gs[0]
        min_n = max(3, int(min_overlap * np.isfinite(xs).sum()))
        lo_l = (g.offset_s - search_s - base) * rate - 1e-6
        hi_l = (g.offset_s + search_s - base) * rate + 1e-6
        pk = _peak(lags, r, n, min_n, lo_l, hi_l, subsample)
        if pk is None or pk[1] < min_correlation:
            rr, _ = _correlation_at(ts[sel], vs[sel], tm, vm, g.offset_s)
            why = "no overlap with the measured log" if pk is None else \
                f"best correlation {pk[1]:.2f} < {min_correlation}"
            out.append(SegmentOffset(i, name, a, b, g.offset_s, rr, "global", why))
            continue
        lag, rmax, _ = pk
        out.append(SegmentOffset(i, name, a, b, float(base + lag / rate), rmax, "xcorr"))
    return SegmentAlignment(g, out)
