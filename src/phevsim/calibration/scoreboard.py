"""The validation scoreboard: every measured figure of the PTTR vehicle against the simulation, and
the comparison of a simulation with a user's measured log.

The measured values, their units, labels and sources are read from the measured-figures file beside
the presets (``presets/pttr.measured.yaml``, :mod:`phevsim.vehicle.measured`); this module says only how each
figure is simulated.

Figures and the simulation that gives each one (``FIGURES``; group in brackets):

* 0-60 mph, hybrid (both axles, sport mode): ``run_performance(vehicle, "hybrid")`` [performance]
* 0-60 mph, electric motor only: ``run_performance(vehicle, "motor")`` [performance]
* motor speed at 60 mph: a steady 60 mph run (60 s started at 60 mph, as
  tests/core/test_core_acceptance.py): 60 mph x mean motor speed / mean vehicle speed over the last 50
  output samples (0.5 s), i.e. the driveline's rpm per mph at 60 mph, so that the driver's small
  speed error at the cruise (the original driver droops to 59.7 mph) does not count [steady]
* CD range (km and mi), CD -> CS switch time, battery energy over CD (kWh and Wh/mi), SOC used in
  city/highway periods 1 and 2 (percentage points), distance driven on the event: the whole E&EC
  event with the trailer (``run_eec``) [eec]
* accessory load and AC charging efficiency: parameters of the vehicle (``accessories.load_w``,
  ``charger.efficiency``), compared as they are set [parameter]

Beside the figures, :func:`dyno_check` compares the motor + inverter maps with the motor dyno's
measured combined efficiency (the measured-figures file: its range and its operating points).

Error = simulated - measured (in the figure's unit; for SOC used that is percentage points),
% error = (simulated - measured) / measured * 100 (``validation.compare_scalars``, the reference
tables' % error).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..vehicle import measured as measured_figures
from ..vehicle.config import DEFAULT_VEHICLE
from ..errors import InputError
from ..units import mph_to_mps


@dataclass(frozen=True)
class Figure:
    key: str
    label: str
    unit: str
    measured: float
    group: str              # performance | steady | eec | parameter
    source: str             # where the simulated value comes from
    points: bool = False    # a percentage (SOC used, efficiency): the error is in percentage points
    reference: str = ""     # where the measured value comes from (the measured-figures file's source)


# (figure key, group, where the simulated value comes from, error in points); the measured value, its
# unit and label are the measured-figures file's (phevsim.vehicle.measured, presets/pttr.measured.yaml)
_SIMULATED_BY = (
    ("accel_0_60_hybrid_s", "performance", "performance --mode hybrid: accel_0_60_mph_s", False),
    ("accel_0_60_motor_s", "performance", "performance --mode motor: accel_0_60_mph_s", False),
    ("motor_speed_at_60_mph_rpm", "steady", "steady 60 mph run: 60 x motor rpm / mph", False),
    ("cd_range_km", "eec", "eec: cd_range_km", False),
    ("cd_range_mi", "eec", "eec: cd_range_mi", False),
    ("cd_cs_switch_time_s", "eec", "eec: cd_cs_switch_time_s", False),
    ("cd_battery_energy_kwh", "eec", "eec: cd_battery_energy_kwh", False),
    ("cd_battery_wh_per_mi", "eec", "eec: cd_battery_wh_per_mi", False),
    ("soc_used_period_1_pct", "eec", "eec: soc_used_pct[0]", True),
    ("soc_used_period_2_pct", "eec", "eec: soc_used_pct[1]", True),
    ("distance_mi", "eec", "eec: distance_mi", False),
    ("accessory_load_w", "parameter", "parameter accessories.load_w", False),
    ("charger_efficiency_pct", "parameter", "parameter charger.efficiency x 100", True),
)


def _figure(key: str, group: str, source: str, points: bool) -> Figure:
    m = measured_figures.figure(key)
    return Figure(key, m.label, m.unit, m.value, group, source, points, m.source)


FIGURES: tuple[Figure, ...] = tuple(_figure(*row) for row in _SIMULATED_BY)
FIGURE = {f.key: f for f in FIGURES}
GROUPS = ("performance", "steady", "eec", "parameter")
# what `--metrics` selects (the steady 60 mph run is part of the performance set: it is cheap)
METRIC_SETS = {"performance": ("performance", "steady", "parameter"), "eec": ("eec", "parameter"),
               "all": GROUPS}


def measured(keys=None) -> dict:
    """{key: {value, unit, label}} of the measured figures (all, or ``keys``), for compare_scalars."""
    keys = [f.key for f in FIGURES] if keys is None else list(keys)
    return {k: {"value": FIGURE[k].measured, "unit": FIGURE[k].unit, "label": FIGURE[k].label} for k in keys}


def figure_keys(groups=GROUPS) -> list[str]:
    return [f.key for f in FIGURES if f.group in groups]


def groups_for(metrics: str) -> tuple[str, ...]:
    if metrics not in METRIC_SETS:
        raise InputError(f"--metrics {metrics!r}: choose {', '.join(METRIC_SETS)}")
    return METRIC_SETS[metrics]


def steady_60_mph_cycle():
    from ..cycles import Cycle
    v = mph_to_mps(60.0)
    return Cycle("steady60", np.array([0.0, 60.0]), np.array([v, v]), description="steady 60 mph for 60 s")


@dataclass
class FigureRun:
    """The simulated figures of one vehicle (``values``: {figure key: value or None}) and what gave
    them: ``performance`` ({"hybrid": figures, "motor": figures}), ``eec`` (E&EC metrics),
    ``results`` ({"hybrid", "motor", "steady", "eec": Result}) when kept, ``elapsed_s``."""
    vehicle: str
    overrides: dict
    groups: tuple
    values: dict
    performance: dict = field(default_factory=dict)
    eec: dict | None = None
    results: dict = field(default_factory=dict)
    elapsed_s: dict = field(default_factory=dict)


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def simulate_figures(vehicle=DEFAULT_VEHICLE, overrides=None, groups=GROUPS, dt_s: float = 0.01,
                     keep_results: bool = False, eec_progress=None) -> FigureRun:
    """Run the simulations the figures of ``groups`` need and return their values.

    ``vehicle``: preset name or YAML file (a name, so that advancement overrides resolve as in a
    file: an already-resolved VehicleConfig has every governed parameter set explicitly);
    ``overrides``: {"section.field": value} or ["section.field=value", ...]."""
    from ..vehicle.config import parse_overrides
    from ..core.simulate import load_vehicle, simulate
    groups = tuple(groups)
    for g in groups:
        if g not in GROUPS:
            raise InputError(f"scoreboard: no figure group {g!r} (choose {', '.join(GROUPS)})")
    ov = parse_overrides(overrides)
    veh = load_vehicle(vehicle, ov)            # checks the vehicle and overrides before any long run
    values: dict = {}
    run = FigureRun(str(vehicle), ov, groups, values)
    if "performance" in groups:
        from ..events.performance import run_performance
        for mode in ("hybrid", "motor"):
            if mode == "motor" and not veh.controller.motor_enabled:
                values["accel_0_60_motor_s"] = None        # no motor (the stock car): not applicable
                continue
            t0 = time.perf_counter()
            figs, res = run_performance(vehicle, mode, ov, dt_s=dt_s)
            run.elapsed_s[mode] = time.perf_counter() - t0
            run.performance[mode] = figs
            values[f"accel_0_60_{mode}_s"] = _num(figs.get("accel_0_60_mph_s"))
            if keep_results:
                run.results[mode] = res
    if "steady" in groups:
        t0 = time.perf_counter()
        res = simulate(veh, steady_60_mph_cycle(), dt_s=dt_s, v0_mps=mph_to_mps(60.0), soc0=0.9)
        run.elapsed_s["steady"] = time.perf_counter() - t0
        tail = res.timeseries.iloc[-50:]
        # per mph of the speed actually held, times 60: the driver's small speed error does not enter
        values["motor_speed_at_60_mph_rpm"] = (_num(60.0 * tail.motor_speed_rpm.mean() / tail.speed_mph.mean())
                                               if veh.controller.motor_enabled else None)   # no motor: n/a
        if keep_results:
            run.results["steady"] = res
    if "eec" in groups:
        from ..events.eec import run_eec
        t0 = time.perf_counter()
        m, res = run_eec(vehicle, ov, dt_s=dt_s, progress=eec_progress)
        run.elapsed_s["eec"] = time.perf_counter() - t0
        run.eec = m
        soc = list(m.get("soc_used_pct") or [])
        values.update({
            "cd_range_km": _num(m["cd_range_km"]), "cd_range_mi": _num(m["cd_range_mi"]),
            "cd_cs_switch_time_s": _num(m["cd_cs_switch_time_s"]),
            "cd_battery_energy_kwh": _num(m["cd_battery_energy_kwh"]),
            "cd_battery_wh_per_mi": _num(m["cd_battery_wh_per_mi"]),
            "soc_used_period_1_pct": _num(soc[0]) if len(soc) > 0 else None,
            "soc_used_period_2_pct": _num(soc[1]) if len(soc) > 1 else None,
            "distance_mi": _num(m["distance_mi"])})
        if keep_results:
            run.results["eec"] = res
    if "parameter" in groups:
        values["accessory_load_w"] = float(veh.accessories.load_w)
        values["charger_efficiency_pct"] = 100.0 * float(veh.charger.efficiency)
    run.vehicle = veh.name
    return run


def scoreboard_frame(values: dict, keys=None) -> pd.DataFrame:
    """compare_scalars of ``values`` against the measured figures, with the figure's group, the
    source of the simulated value and, for the percentage figures, the error in points (``error_points``)."""
    from ..validation import compare_scalars
    keys = [k for k in FIGURE if k in values] if keys is None else list(keys)
    df = compare_scalars(values, measured(keys), keys)
    df["group"] = [FIGURE[k].group for k in df.index]
    df["source"] = [FIGURE[k].source for k in df.index]
    df["error_points"] = [df.at[k, "error"] if FIGURE[k].points else float("nan") for k in df.index]
    return df


def scoreboard_rows(values: dict, keys=None) -> list[dict]:
    """JSON-ready rows: metric, label, unit, measured, simulated, error, error_pct, abs_error_pct,
    group, source, error_points (None but for the percentage figures: SOC used, charger)."""
    from ..validation import as_records
    return as_records(scoreboard_frame(values, keys))


def dyno_check(vehicle=DEFAULT_VEHICLE, overrides=None) -> dict | None:
    """The motor dyno: the combined motor + inverter efficiency of the vehicle's maps at the dyno's
    operating points against the measured range (both from the measured-figures file); ``inside``: how
    many of the points lie in that range. None without a motor."""
    from .calibrate import dyno_point_efficiencies
    from ..vehicle.config import parse_overrides
    from ..core.simulate import load_vehicle
    ov = parse_overrides(overrides)
    if not load_vehicle(vehicle, ov).controller.motor_enabled:
        return None
    d = dyno_point_efficiencies(vehicle, ov)
    lo, hi = d["measured_range"]
    d["inside"] = sum(1 for x in d["points"].values() if lo <= x <= hi)
    d["n_points"] = len(d["points"])
    return d


def run_scoreboard(vehicle=DEFAULT_VEHICLE, overrides=None, dt_s: float = 0.01, keep_results: bool = False,
                   eec_progress=None) -> tuple[list[dict], FigureRun]:
    """Every measured figure for one vehicle: (rows, FigureRun)."""
    run = simulate_figures(vehicle, overrides, GROUPS, dt_s=dt_s, keep_results=keep_results,
                           eec_progress=eec_progress)
    return scoreboard_rows(run.values), run


def fmt_value(x, unit: str | None = None) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    ax = abs(x)
    nd = 0 if ax >= 1000 else 1 if ax >= 100 else 2
    return f"{x:.{nd}f}"


def fmt_error(row: dict) -> str:
    """'+0.10 points' for the percentage figures, else the error in the figure's unit."""
    e = row.get("error")
    if e is None:
        return "-"
    if row.get("error_points") is not None:
        return f"{e:+.2f} points"
    ax = abs(e)
    nd = 0 if ax >= 100 else 1 if ax >= 10 else 2
    return f"{e:+.{nd}f} {row.get('unit') or ''}".strip()


def fmt_pct(x) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:+.1f} %"


# ----------------------------------------------------------------------------------------------
# comparison with a user's measured log


@dataclass
class LogComparison:
    """A simulation compared with a measured log: ``result`` (the simulation), ``measured`` (as
    imported, filtered if asked), ``aligned`` (on the simulated clock), ``alignment`` (an
    Alignment or a SegmentAlignment), ``signals`` ({column: SignalComparison}), ``segments``
    (per-segment rows for a segment alignment), ``cycle``, ``filter``."""
    result: object
    measured: pd.DataFrame
    aligned: pd.DataFrame
    alignment: object
    signals: dict
    segments: list
    cycle: str
    filter: str | None
    source: dict
    warnings: list = field(default_factory=list)

    @property
    def meaningful(self) -> bool:
        """False when a warning says the comparison cannot be trusted (``NOT_MEANINGFUL``)."""
        return not any(w["code"] in NOT_MEANINGFUL for w in self.warnings)

    def alignment_dict(self) -> dict:
        d = self.alignment.as_dict()
        if "global" not in d:
            d = {"global": d, "segments": []}
        return d

    def as_dict(self) -> dict:
        return {"vehicle": self.result.vehicle.name, "cycle": self.cycle, "filter": self.filter,
                "source": self.source, "alignment": self.alignment_dict(),
                "signals": {k: c.as_dict() for k, c in self.signals.items()}, "segments": self.segments,
                "warnings": self.warnings, "meaningful": self.meaningful}


# a measured log's comparison is meaningful only when its alignment is clear and it covers the run:
MIN_ALIGNMENT_CORRELATION = 0.8   # Pearson r of the speeds at the chosen global offset
MIN_COVERED_FRACTION = 0.9        # share of the simulated run the aligned log covers
MIN_OVERLAP_SAMPLES = 100         # speed samples compared
NOT_MEANINGFUL = {"low_alignment_correlation", "short_overlap", "truncated_log"}


def comparison_warnings(sim, aligned, al, signals) -> list[dict]:
    """What makes a log comparison untrustworthy (plausibility.warning form): a low correlation at the
    alignment, too few samples compared, a log that ends (or starts) inside the run; and, as notes, the
    segments whose own alignment fell back to the global offset."""
    from ..vehicle.plausibility import warning
    w = []
    g = al.global_alignment if hasattr(al, "global_alignment") else al
    r = g.correlation
    if r is None or not np.isfinite(r) or r < MIN_ALIGNMENT_CORRELATION:
        w.append(warning("low_alignment_correlation", "alignment.global.correlation", r, MIN_ALIGNMENT_CORRELATION,
                         f"the speeds correlate at r = {r:.2f} at the chosen offset (below "
                         f"{MIN_ALIGNMENT_CORRELATION:g}): the log may not be this cycle, or its time unit is "
                         "wrong; the comparison is not meaningful"))
    for seg in getattr(al, "segments", []) or []:
        if seg.method == "global" and seg.note:
            w.append(warning("segment_alignment_fallback", f"segments.{seg.name}", seg.correlation, None,
                             f"segment {seg.name}: {seg.note}; it uses the global offset"))
    t_sim = sim["time_s"].to_numpy(float)
    dur = float(t_sim[-1] - t_sim[0]) if len(t_sim) > 1 else 0.0
    spd = signals.get("speed_mps")
    n = spd.n_samples if spd is not None else 0
    if n < MIN_OVERLAP_SAMPLES:
        w.append(warning("short_overlap", "signals.speed_mps.n_samples", n, MIN_OVERLAP_SAMPLES,
                         f"only {n} speed samples overlap the simulated run (at least {MIN_OVERLAP_SAMPLES}): "
                         "the comparison is not meaningful"))
    ta = aligned["time_s"].to_numpy(float) if len(aligned) else np.array([])
    if dur > 0 and len(ta):
        lo, hi = max(float(ta.min()), t_sim[0]), min(float(ta.max()), t_sim[-1])
        covered = max(hi - lo, 0.0) / dur
        if covered < MIN_COVERED_FRACTION:
            end_short = float(ta.max()) < t_sim[-1] - (1 - MIN_COVERED_FRACTION) * dur / 2
            w.append(warning("truncated_log", "covered_fraction", covered, MIN_COVERED_FRACTION,
                             f"the aligned log covers {100 * covered:.0f} % of the {dur:.0f} s run (at least "
                             f"{100 * MIN_COVERED_FRACTION:g} %)"
                             + ("; it ends early (a truncated or cut log?)" if end_short else "")
                             + ": the comparison is not meaningful"))
    elif dur > 0:
        w.append(warning("truncated_log", "covered_fraction", 0.0, MIN_COVERED_FRACTION,
                         "no measured sample falls in the simulated run: the comparison is not meaningful"))
    return w


SEGMENT_MODES = ("auto", "none", "global", "cycle", "eec")


def compare_log(vehicle=DEFAULT_VEHICLE, overrides=None, data=None, channel_map=None, cycle: str | None = None,
                segments: str = "auto", filter: str | None = None, offset_s: float | None = None,
                segment_offsets: dict | None = None, signals=None, soc0: float | None = None,
                dt_s: float = 0.01, progress=None, result=None) -> LogComparison:
    """Import ``data`` (load_measured with ``channel_map``), simulate the matching cycle (the E&EC
    event with the trailer from 100 % SOC by default, or ``cycle``), filter the measured data
    (``filter``, e.g. "moving_average:21"), align it by cross-correlating speed (globally, or per
    segment of the cycle: ``segments`` auto = per segment when the cycle has segments, none/global
    = one offset, cycle/eec = per segment), and compare every shared signal (compare_signals).
    ``offset_s`` sets the global offset by hand, ``segment_offsets`` {segment name or index: s}
    some segment offsets. ``result``: an already simulated run of that cycle to reuse."""
    from .. import cycles as cycmod
    from .. import validation as v
    from ..events.eec import EEC_SOC0, eec_vehicle
    from ..core.simulate import load_vehicle, simulate
    if data is None:
        raise InputError("validate: --data FILE is needed to compare with a measured log")
    if segments not in SEGMENT_MODES:
        raise InputError(f"--segments {segments!r}: choose {', '.join(SEGMENT_MODES)}")
    if filter:
        v.filters.get(filter)                       # a bad spec fails before the simulation
    name = cycle or "eec"
    cyc = result.cycle if result is not None else cycmod.load_cycle(name)
    if segments in ("cycle", "eec") and not cyc.segments:
        raise InputError(f"--segments {segments}: the cycle {name!r} has no segments")
    per_segment = bool(cyc.segments) and segments in ("auto", "cycle", "eec")
    if segment_offsets and not per_segment:
        raise InputError("--segment-offset: needs a per-segment alignment (a cycle with segments)")
    names = {n for n, _, _ in cyc.segments}
    for k in (segment_offsets or {}):
        if k not in names and not (isinstance(k, int) and 0 <= k < len(cyc.segments)):
            raise InputError(f"--segment-offset {k}: no segment of that name (choose {', '.join(sorted(names))})")
    meas = v.load_measured(data, channel_map, progress=progress)
    if "speed_mps" not in meas.columns:
        raise InputError(f"{data}: no speed_mps column (map the log's vehicle speed to speed_mps); "
                         "the alignment cross-correlates speed")
    if result is not None:
        res = result
    elif name == "eec":
        res = simulate(eec_vehicle(vehicle, overrides, trailer=True), cyc, dt_s=dt_s,
                       soc0=EEC_SOC0 if soc0 is None else soc0)
    else:
        res = simulate(load_vehicle(vehicle, overrides), cyc, dt_s=dt_s, soc0=soc0)
    if filter:
        meas = v.apply_filter(meas, filter)
    sim = res.timeseries
    if per_segment:
        al = v.align_segments(sim, meas, cyc, global_offset=offset_s, offsets=segment_offsets or None)
    else:
        al = v.align(sim, meas, offset_s=offset_s)
    on = al.apply(meas)
    comps = v.compare_signals(sim, on, signals=list(signals) if signals else None)
    seg_rows = []
    if per_segment:
        t = sim.time_s.to_numpy()
        for s in al.segments:
            row = {"segment": s.name, "start_s": s.start_s, "end_s": s.end_s, "offset_s": s.offset_s,
                   "correlation": _num(s.correlation), "method": s.method, "note": s.note}
            part = on[on["segment"] == s.index] if "segment" in on.columns else on
            try:
                c = v.compare_signal(sim, part, "speed_mps", window=(s.start_s, s.end_s))
                row.update({"speed_mae_mps": c.mae, "speed_r2": _num(c.r2), "trace_miss_pct": c.trace_miss_pct})
            except InputError:
                row.update({"speed_mae_mps": None, "speed_r2": None, "trace_miss_pct": None})
            if "soc" in part.columns and part["soc"].notna().sum() >= 2:
                m = (t >= s.start_s) & (t <= s.end_s)
                ps = part["soc"].dropna()
                row["soc_used_sim_pct"] = 100.0 * float(sim.soc[m].iloc[0] - sim.soc[m].iloc[-1]) if m.any() else None
                row["soc_used_meas_pct"] = 100.0 * float(ps.iloc[0] - ps.iloc[-1])
            seg_rows.append(row)
    src = dict(meas.attrs.get("source") or {})
    src = {k: src[k] for k in ("file", "format", "channel_map", "n_samples", "duration_s", "native_rate_hz",
                               "sample_rate_hz", "warnings") if k in src}
    return LogComparison(res, meas, on, al, comps, seg_rows, name, filter, src,
                         comparison_warnings(sim, on, al, comps))
