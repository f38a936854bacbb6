"""The Python API: load a vehicle and a cycle, simulate, and read the result.

    import phevsim
    veh = phevsim.load_vehicle("thesis", inverter__efficiency=0.95)   # or overrides={"inverter.efficiency": 0.95}
    res = phevsim.simulate(veh, phevsim.load_cycle("udds"), dt_s=0.01, output_dt_s=0.1, soc0=0.9)
    res.summary        # dict, the same the CLI prints with --json
    res.timeseries     # pandas DataFrame, unit-suffixed columns
    res.audit          # phevsim.core.audit.Audit
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import accounts as ac
from ..vehicle import config as cfgmod
from .. import cycles as cyc
from . import kernel
from ..events import metrics
from ..vehicle import plausibility as plaus
from . import plugin
from .audit import Audit
from ..components import controller as ctrl_mod, driver, thermal
from ..errors import InputError, SimulationError
from ..units import J_PER_KWH, J_PER_LGE, MPH_TO_MPS, j_to_wh, l_per_100km_to_mpg, m_to_km
from ..vehicle.pack import PackCache, build

DEFAULT_SOC0 = 0.90
MIN_DISTANCE_FOR_PCT_M = 1.0   # below this cycle distance the distance error in % is null (a % of nothing)


def load_vehicle(name_or_path=cfgmod.DEFAULT_VEHICLE, overrides=None, **kw) -> cfgmod.VehicleConfig:
    """A validated vehicle definition: preset name or YAML path, with overrides.

    Overrides: a mapping ``{"section.field": value}`` or ``["section.field=value", ...]``, and/or
    keyword arguments with ``__`` for the dot (``motor__efficiency_scale=0.9``)."""
    merged = dict(cfgmod.parse_overrides(overrides))
    merged.update(cfgmod.parse_overrides({k: v for k, v in kw.items()}))
    if isinstance(name_or_path, cfgmod.VehicleConfig):
        data = name_or_path.model_dump()
        return cfgmod.resolve(data, merged, name_or_path.name) if merged else name_or_path
    data, label, origins = cfgmod._load_chain(str(name_or_path))
    return cfgmod.resolve(data, merged, label, origins)


def load_cycle(name_or_path, speed_unit=None, ignore_columns=None) -> cyc.Cycle:
    """A shipped cycle by name or a CSV file (``ignore_columns``: columns of the file to drop); a
    Cycle object is validated and returned."""
    return cyc.load_cycle(name_or_path, speed_unit, ignore_columns)


@dataclass
class Fault:
    """A motor inverter fault: from ``start_s``; cleared at the next key cycle, or at ``end_s``."""
    start_s: float
    end_s: float = math.inf
    until_key_cycle: bool = True

    @classmethod
    def parse(cls, text: str | None) -> "Fault | None":
        """``inverter@7922`` (until the next key cycle), ``inverter@100..200`` (interval),
        ``inverter@7922!`` (for the rest of the run)."""
        if text is None or text == "":
            return None
        num = r"(\d+(?:\.\d*)?|\.\d+)"
        m = re.fullmatch(rf"\s*inverter@{num}(?:\.\.{num})?(!)?\s*", text)
        if not m:
            raise InputError(f"fault {text!r}: expected inverter@T, inverter@T1..T2 or inverter@T!")
        start = float(m.group(1))
        if m.group(2):
            end = float(m.group(2))
            if end <= start:
                raise InputError(f"fault {text!r}: the end time must follow the start")
            return cls(start, end, False)
        return cls(start, math.inf, m.group(3) is None)


@dataclass
class Result:
    vehicle: cfgmod.VehicleConfig
    cycle: cyc.Cycle
    dt_s: float
    output_dt_s: float
    accounts: np.ndarray
    timeseries: pd.DataFrame
    controller_state: np.ndarray
    thermal_state: np.ndarray
    soc0: float
    peaks: dict | None = None   # plausibility.peaks of the full time series
    soc_end: float | None = None   # the state after the last step, whatever the output rate
    audit: Audit = field(init=False)
    summary: dict = field(init=False)

    def __post_init__(self):
        self.audit = Audit(self.accounts, float(self.accounts[ac.A_DISTANCE_M]))
        self.summary = make_summary(self)

    def account(self, name):
        return float(self.accounts[ac.A[name]])


def _uniform_cycle(c: cyc.Cycle):
    """Resample the cycle to a uniform grid (its own rate if already uniform)."""
    t = c.time_s
    d = np.diff(t)
    step = float(d.min())
    if np.allclose(d, step, rtol=1e-9, atol=1e-9):
        return step, c.speed_mps, c.grade, c.key, c.shifter, c.brake_hold
    step = max(min(step, 1.0), 0.01)
    tu = np.arange(0.0, t[-1] + 0.5 * step, step)
    idx = np.clip(np.searchsorted(t, tu, side="right") - 1, 0, len(t) - 1)
    return (step, np.interp(tu, t, c.speed_mps), np.interp(tu, t, c.grade), c.key[idx], c.shifter[idx],
            c.brake_hold[idx])


class RunCache:
    """What runs that share a vehicle's sections or a cycle need not rebuild (a study's samples, run one
    after another in one process): the packed components (``vehicle.PackCache``) and the cycles
    resampled to a uniform grid (kept while the cycle object is, by identity; such a cycle is not validated
    again). A cycle object's arrays are not to be changed in place between the runs that share a cache."""

    def __init__(self, max_packs: int = 512):
        self.packs = PackCache(max_packs)
        self._cycles: dict = {}

    def knows(self, c) -> bool:
        """Whether ``c`` is a cycle object this cache has run (validated then, and kept by identity)."""
        hit = self._cycles.get(id(c))
        return hit is not None and hit[0] is c

    def uniform_cycle(self, c: cyc.Cycle):
        hit = self._cycles.get(id(c))
        if hit is None or hit[0] is not c:
            if len(self._cycles) > 64:
                self._cycles.clear()
            hit = self._cycles[id(c)] = (c, _uniform_cycle(c))
        return hit[1]


MAX_CYCLE_S = 1.0e6
DEFAULT_OUTPUT_DT_S = 0.1
SOC_TOLERANCE = 1e-4   # a broken invariant: the pack's state of charge must stay within 0-1
MAX_OUTPUT_BYTES = 4 * 2**30
# the time-series memory of a run, in copies of the output array (rows x channels x 8 bytes), every copy
# counted: the kernel's array, which the DataFrame wraps without a copy (its first row the initial state),
# the int columns and the mph columns pandas adds and the plausibility checks' row-length arrays
# (together 1.49 copies at the peak, measured with tracemalloc on a 20 000 s run; tests/test_trust.py
# checks the estimate against the peak), a CSV writer's buffers (0.11) and, with ``channels``, the
# selected columns' own copy
OUTPUT_COPIES = 1.6


MIN_DT_S = 0.0005
MAX_DT_S = plaus.MAX_DT_S


def _check_rating_steps(cfg, veh, dt_s):
    """A rating budget whose time constant is too short for the step would chatter (rating.max_step_s)."""
    from ..components import battery as battery_mod
    from ..components import motor as motor_mod
    from ..components import rating
    for on, section, tau, ratio in ((cfg.motor.rating_limit, "motor", veh.motor.rating_tau_s,
                                     motor_mod.rating_peak_ratio(cfg.motor)),
                                    (cfg.battery.rating_limit, "battery", veh.battery.rating_tau_s,
                                     battery_mod.rating_peak_ratio(cfg.battery))):
        dt_max = rating.max_step_s(tau, ratio) if on else math.inf
        if dt_s > dt_max:
            hint = (f"lengthen it, or shorten the time step (dt_s) to {dt_max:.3g} s"
                    if dt_max >= MIN_DT_S else f"lengthen it (no allowed step is short enough: at least {MIN_DT_S:g} s)")
            raise InputError(f"{section}.peak_duration_s {getattr(cfg, section).peak_duration_s:g} s is too short "
                             f"for the {dt_s:g} s time step: its rating budget needs a step of at most "
                             f"{dt_max:.3g} s; {hint}")


def _number(name: str, x, lo=None, hi=None, unit="") -> float:
    """An API argument that must be a finite number (not a bool), optionally within [lo, hi]."""
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise InputError(f"{name} {x!r}: must be a number")
    x = float(x)
    if not math.isfinite(x):
        raise InputError(f"{name} {x}: must be a finite number")
    if (lo is not None and x < lo) or (hi is not None and x > hi):
        raise InputError(f"{name} {x:g}{unit}: must be between {lo:g} and {hi:g}{unit}")
    return x


def output_bytes(duration_s: float, output_dt_s: float, channels=None) -> int:
    """The memory a run's time series takes at its peak, every copy counted (:data:`OUTPUT_COPIES`)."""
    rows = int(duration_s / output_dt_s) + 2
    copies = OUTPUT_COPIES + ((len(set(channels) | {"time_s"}) / ac.N_CHANNELS) if channels is not None else 0.0)
    return int(rows * ac.N_CHANNELS * 8 * copies)


def check_arguments(c, dt_s, output_dt_s, soc0, fault, v0_mps, thermal_start_c, channels):
    """The arguments of :func:`simulate`, checked; errors name the argument (the CLI names its flag).
    Returns (dt_s, output_dt_s, soc0, fault)."""
    dt_s = _number("dt_s", dt_s)
    if not (MIN_DT_S <= dt_s <= MAX_DT_S):
        raise InputError(f"dt_s {dt_s:g}: the time step must be between {MIN_DT_S:g} and {MAX_DT_S:g} s "
                         f"(results converge up to {plaus.CONVERGED_DT_S:g} s)")
    if output_dt_s is None:   # the whole multiple of the step nearest DEFAULT_OUTPUT_DT_S
        output_dt_s = max(1, round(DEFAULT_OUTPUT_DT_S / dt_s)) * dt_s
    output_dt_s = _number("output_dt_s", output_dt_s)
    if output_dt_s < dt_s - 1e-12:
        raise InputError(f"output_dt_s {output_dt_s:g}: must be a finite interval not shorter than the time step {dt_s:g}")
    ratio = output_dt_s / dt_s
    if abs(ratio - round(ratio)) > 1e-6 * ratio:
        raise InputError(f"output_dt_s {output_dt_s:g}: must be a whole multiple of the time step {dt_s:g} "
                         f"(e.g. {round(ratio) * dt_s:g})")
    if c.duration_s > MAX_CYCLE_S:
        raise InputError(f"cycle {c.name!r}: lasts {c.duration_s:.3g} s, beyond the {MAX_CYCLE_S:g} s "
                         "a run may simulate (check its time column's unit)")
    n_bytes = output_bytes(c.duration_s, output_dt_s, channels)
    if n_bytes > MAX_OUTPUT_BYTES:
        raise InputError(f"output_dt_s {output_dt_s:g}: {c.duration_s:g} s of output would take {n_bytes / 2**30:.1f} GiB "
                         f"with its copies (at most {MAX_OUTPUT_BYTES / 2**30:g}); use a longer output_dt_s")
    soc0 = DEFAULT_SOC0 if soc0 is None else _number("soc0", soc0)
    if not (0.0 <= soc0 <= 1.0):
        raise InputError(f"soc0 {soc0}: SOC must be between 0 and 1")
    _number("v0_mps", v0_mps, 0.0, cyc.MAX_SPEED_MPS, " m/s")
    if thermal_start_c is not None:
        _number("thermal_start_c", thermal_start_c, -40.0, 200.0, " °C")
    if isinstance(fault, str):
        fault = Fault.parse(fault)
    if fault is not None and not isinstance(fault, Fault):
        raise InputError(f"fault {fault!r}: give a Fault, a text such as 'inverter@100' or None")
    if fault is not None and fault.start_s >= c.duration_s:
        raise InputError(f"fault at {fault.start_s:g} s: the cycle {c.name!r} ends at {c.duration_s:g} s")
    if channels is not None:
        if isinstance(channels, str) or not all(isinstance(x, str) for x in channels):
            raise InputError(f"channels {channels!r}: give a list of column names")
        known = set(ac.CHANNELS) | {"speed_mph", "target_speed_mph"}
        bad = [x for x in channels if x not in known]
        if bad:
            raise InputError(f"channels: unknown channel {bad[0]!r} (see the README's time-series columns)")
    return dt_s, output_dt_s, soc0, fault


def simulate(vehicle=cfgmod.DEFAULT_VEHICLE, cycle="udds", dt_s: float = 0.01, output_dt_s: float | None = None,
             soc0: float | None = None, fault: Fault | str | None = None, v0_mps: float = 0.0,
             thermal_start_c: float | None = None, progress=None, channels=None, summary_only: bool = False,
             cache: RunCache | None = None, controller=None) -> Result:
    """Run the forward simulation of ``vehicle`` on ``cycle`` at a fixed step ``dt_s``.

    ``output_dt_s``: the time-series interval, a whole multiple of ``dt_s`` (default: the multiple nearest
    0.1 s, ``Result.output_dt_s``).
    ``progress``: optional callable ``progress(steps_done, steps_total)``, called between chunks.
    ``channels``: optional list of time-series columns to keep (``time_s`` always kept); the summary and
    audit do not depend on it.
    ``summary_only``: skip the time-series DataFrame (``Result.timeseries`` is None); the summary and the
    audit are the same. ``cache``: a :class:`RunCache` shared by the runs of a study, so that packed
    components and resampled cycles are reused; the result is the same. ``controller``: a plug-in
    supervisory controller, the path of a Python file defining ``control(veh, inp, out, mem)``
    (docs/controllers.md), compiled into the loop and cached by the file's content.
    Every argument is checked before the run starts (a Cycle object as a cycle file is); an error is an
    InputError naming the argument."""
    if not isinstance(vehicle, (str, cfgmod.VehicleConfig)) and not hasattr(vehicle, "__fspath__"):
        raise InputError(f"vehicle {vehicle!r}: give a preset name, a YAML path or a VehicleConfig")
    veh_cfg = vehicle if isinstance(vehicle, cfgmod.VehicleConfig) else load_vehicle(vehicle)
    if not isinstance(cycle, (str, cyc.Cycle)) and not hasattr(cycle, "__fspath__"):
        raise InputError(f"cycle {cycle!r}: give a shipped cycle name, a CSV path or a Cycle")
    # (a cycle object the study's cache has run is validated already)
    c = cycle if cache is not None and isinstance(cycle, cyc.Cycle) and cache.knows(cycle) else load_cycle(cycle)
    if progress is not None and not callable(progress):
        raise InputError(f"progress {progress!r}: must be a callable progress(done, total)")
    dt_s, output_dt_s, soc0, fault = check_arguments(c, dt_s, output_dt_s, soc0, fault, v0_mps,
                                                     thermal_start_c, channels)
    veh = build(veh_cfg, None if cache is None else cache.packs)
    _check_rating_steps(veh_cfg, veh, dt_s)
    cyc_dt, sp, gr, key, sh, hold = _uniform_cycle(c) if cache is None else cache.uniform_cycle(c)
    n_steps = int(round(c.duration_s / dt_s))
    out_every = max(1, int(round(output_dt_s / dt_s)))
    n_rows = n_steps // out_every
    # row 0 is the initial state; the kernel writes its records from row 1 on (a view: no copy later)
    out = np.zeros((n_rows + 1, ac.N_CHANNELS))
    rec = out[1:]
    acc = np.zeros(ac.N_ACCOUNTS)
    dr_s = driver.initial_state()
    ct_s = ctrl_mod.initial_state(veh.controller, soc0)
    th_s = thermal.initial_state(veh.thermal, thermal_start_c if thermal_start_c is not None
                                 else veh_cfg.thermal.initial_c)
    f0, f1, fk = (math.inf, math.inf, False) if fault is None else (fault.start_s, fault.end_s, fault.until_key_cycle)
    ks = kernel.initial_state(v0_mps, soc0)
    loop = kernel
    if controller is not None:
        loop = plugin.load(controller)
    ci, co, cm = plugin.records()   # (the controller's records, written every step: one set per run)
    args = (np.ascontiguousarray(sp, float), np.ascontiguousarray(gr, float), np.ascontiguousarray(key, np.int64),
            np.ascontiguousarray(sh, np.int64), np.ascontiguousarray(hold, np.int64))
    n_chunks = max(1, min(200, n_steps // 20000)) if progress is not None else 1
    bounds = np.linspace(0, n_steps, n_chunks + 1).astype(np.int64)
    if controller is None:
        announce_compile()
    else:
        _announce_plugin(loop, controller)
    for k0, k1 in zip(bounds[:-1], bounds[1:]):
        call = (veh, cyc_dt, *args, float(dt_s), int(k0), int(k1), out_every, f0, f1, fk, rec, acc, ks, dr_s, ct_s,
                th_s, ci, co, cm)
        if controller is None:
            err, t_err = kernel.run(*call)
        else:
            try:
                err, t_err = loop.run(*call)
            except (InputError, KeyboardInterrupt):
                raise
            except Exception as e:   # numba could not compile the plug-in, or it raised inside the loop
                raise plugin.compile_error(controller, e) from None
            if err == kernel.ERR_CONTROLLER:
                raise plugin.output_error(controller, ks, t_err)
        if err != kernel.ERR_NONE:
            raise SimulationError(f"the simulation went non-finite at t = {t_err:.2f} s in the "
                                  f"{kernel.ERR_NAMES[err]}")
        if progress is not None:
            progress(int(k1), n_steps)
    loop.finish(acc, ks)
    n_out = int(ks[0].record_n_out)
    # first row: the initial state (slow states from the first sample, motion from the start values)
    first = out[0]
    first[:] = rec[0] if n_out > 0 else 0.0
    starts = {"zero": 0.0, "time": 0.0, "target_speed": sp[0], "speed": v0_mps, "soc": soc0}
    for name, ch in ac.CHANNEL_DECL.items():   # the channels' declared values at t = 0 (layout.Channel)
        if ch.initial != "held":
            first[ac.C[name]] = starts[ch.initial]
    soc_out = rec[:n_out, ac.C_SOC]
    off = np.flatnonzero((soc_out < -SOC_TOLERANCE) | (soc_out > 1.0 + SOC_TOLERANCE))
    if len(off):
        k = off[0]
        raise SimulationError(f"the battery's SOC left 0-1 ({soc_out[k]:.4f}) at t = {rec[k, ac.C_TIME_S]:.2f} s "
                              "in the battery")
    soc_end = float(ks[0].battery_soc)
    if summary_only:   # the peaks from the record's columns themselves, no DataFrame
        pk = plaus.peaks({name: out[:n_out + 1, i] for i, name in enumerate(ac.CHANNELS)}, veh_cfg)
        return Result(veh_cfg, c, dt_s, out_every * dt_s, acc, None, ct_s, th_s, soc0, pk, soc_end)
    df = pd.DataFrame(out[:n_out + 1], columns=ac.CHANNELS, copy=False)
    for col in ac.INT_CHANNELS:
        df[col] = df[col].round().astype(np.int64)
    df["speed_mph"] = df["speed_mps"] / MPH_TO_MPS
    df["target_speed_mph"] = df["target_speed_mps"] / MPH_TO_MPS
    pk = plaus.peaks(df, veh_cfg)       # on every channel, before any selection
    if channels is not None:
        keep = ["time_s"] + [x for x in channels if x != "time_s"]
        df = df[keep].copy()
    df.attrs["soc_end"] = soc_end   # the state after the last step, whatever the output rate
    return Result(veh_cfg, c, dt_s, out_every * dt_s, acc, df, ct_s, th_s, soc0, pk, soc_end)


_announced = False


def _announce_plugin(loop, path):
    """On a terminal, one line before a plug-in controller's loop compiles (not in pipes and logs,
    where a bad controller's message stays the only line)."""
    import sys
    from .jit import cache_is_cold
    if sys.stderr.isatty() and cache_is_cold(loop.run):
        sys.stderr.write(f"phevsim: compiling the controller {path} into the simulation loop (once per file "
                         "content, about 30 s)\n")
        sys.stderr.flush()


def announce_compile():
    """One line on stderr before the kernel compiles (a cold cache: the first run after an install or
    an edit of the kernel's sources), so that the compile (85-90 s on a 2-core machine) does not look like a hang."""
    global _announced
    if _announced:
        return
    _announced = True
    from .jit import cache_is_cold
    if cache_is_cold():
        import sys
        sys.stderr.write("phevsim: compiling the simulation kernel (once per install, about a minute)\n")
        sys.stderr.flush()


PER_KM_KEYS = ("fuel_l_per_100km", "fuel_mpg", "electric_wh_per_km", "positive_tractive_wh_per_km",
               "fuel_l_per_100km_corrected", "fuel_mpg_corrected", "fuel_lge_per_100km",
               "fuel_lge_per_100km_corrected", "fuel_mpg_label", "electric_wh_per_km_label")
PCT_OF_TRACTIVE_KEYS = ("audit_residual_pct",)


def _charge_balance(r: Result, dist_km, fuel_j, batt_net_j, fuel_l) -> dict:
    """The run's charge-balance figures: over the whole run when it is charge sustaining throughout
    (no time in CD, some fuel): the net battery energy in % of the fuel energy and the fuel figures
    corrected for it (metrics.CHARGE_CORRECTION_EFFICIENCY). Null otherwise."""
    cs_only = r.account("time_cd") <= 0.0 and r.account("time_cs") > 0.0 and fuel_j > 0.0
    out = {"charge_sustaining": bool(cs_only), "net_energy_pct_of_fuel": None, "charge_balanced": None,
           "fuel_l_per_100km_corrected": None, "fuel_mpg_corrected": None, "fuel_lge_per_100km_corrected": None}
    if not cs_only:
        return out
    nec = metrics.net_energy_pct_of_fuel(batt_net_j, fuel_j)
    out["net_energy_pct_of_fuel"] = nec
    out["charge_balanced"] = abs(nec) <= plaus.NEC_LIMIT_PCT
    corr = metrics.charge_corrected_fuel_j(fuel_j, batt_net_j)
    if corr is not None and dist_km is not None:
        out["fuel_lge_per_100km_corrected"] = 100.0 * corr / J_PER_LGE / dist_km
        l100 = 100.0 * fuel_l * corr / fuel_j / dist_km
        out["fuel_l_per_100km_corrected"] = l100
        out["fuel_mpg_corrected"] = l_per_100km_to_mpg(l100)
    return out


def make_summary(r: Result) -> dict:
    a = r.account
    dist = a("distance_m")
    per_km = dist >= plaus.MIN_DISTANCE_PER_KM_M
    dist_km = m_to_km(dist) if per_km else None
    drive_t = a("driving_time_s")
    fuel_kg = a("fuel_kg")
    e = r.vehicle.engine.fuel
    fuel_l = fuel_kg / e.density_kg_per_l
    l_per_100km = 100.0 * fuel_l / dist_km if per_km else None
    fuel_j = a("fuel")
    out_j, in_j = a("battery_out_pos"), -a("battery_out_neg")
    mode_time = a("time_cd") + a("time_cs")
    ct = r.controller_state
    th = r.thermal_state
    soc_end = float(r.soc_end if r.soc_end is not None else r.timeseries.attrs["soc_end"])
    tractive_kwh = r.audit.road["required_pos_kwh"]
    electric = j_to_wh(out_j - in_j) / dist_km if per_km else None
    kind = metrics.EPA_CYCLE_TYPE.get(r.cycle.name)
    mpg = l_per_100km_to_mpg(l_per_100km) if l_per_100km else None
    s = {
        "vehicle": r.vehicle.name,
        "cycle": r.cycle.name,
        "dt_s": r.dt_s,
        "duration_s": r.cycle.duration_s,
        "distance_km": m_to_km(dist),
        "cycle_distance_km": m_to_km(r.cycle.distance_m),
        "distance_error_pct": (100.0 * (dist / r.cycle.distance_m - 1.0)
                               if r.cycle.distance_m >= MIN_DISTANCE_FOR_PCT_M else None),
        "driving_time_s": drive_t,
        "trace_miss_s": a("miss_time_s"),
        "trace_miss_pct": 100.0 * a("miss_time_s") / drive_t if drive_t > 0 else 0.0,
        "mean_abs_speed_error_mph": ((a("abs_err_cd") + a("abs_err_cs")) / mode_time / MPH_TO_MPS
                                     if mode_time > 0 else 0.0),
        "mean_abs_speed_error_cd_mph": a("abs_err_cd") / a("time_cd") / MPH_TO_MPS if a("time_cd") > 0 else None,
        "mean_abs_speed_error_cs_mph": a("abs_err_cs") / a("time_cs") / MPH_TO_MPS if a("time_cs") > 0 else None,
        "stop_creep_mph": a("stop_creep_mps") / MPH_TO_MPS,
        "stop_drift_mph": a("stop_drift_mps") / MPH_TO_MPS,
        "stops": int(a("n_stops")),
        "fuel_kg": fuel_kg,
        "fuel_l": fuel_l,
        "fuel_lge": fuel_j / J_PER_LGE,
        "fuel_l_per_100km": l_per_100km,
        "fuel_mpg": mpg,
        "fuel_lge_per_100km": 100.0 * fuel_j / J_PER_LGE / dist_km if per_km else None,
        "fuel_energy_kwh": fuel_j / J_PER_KWH,
        "battery_energy_out_kwh": out_j / J_PER_KWH,
        "battery_energy_in_kwh": in_j / J_PER_KWH,
        "battery_net_kwh": (out_j - in_j) / J_PER_KWH,
        "electric_wh_per_km": electric,
        "soc_start": r.soc0,
        "soc_end": soc_end,
        "cd_cs_switch_time_s": float(ct[ctrl_mod.S_SWITCH_TIME]) if ct[ctrl_mod.S_SWITCH_TIME] >= 0 else None,
        "cd_cs_switch_distance_km": (m_to_km(float(ct[ctrl_mod.S_SWITCH_DIST]))
                                     if ct[ctrl_mod.S_SWITCH_DIST] >= 0 else None),
        "engine_on_s": a("engine_on_s"),
        "positive_tractive_wh_per_km": r.audit.per_km(tractive_kwh) if per_km else None,
        "audit_residual_pct": r.audit.residual_pct,
        "pedal_overlap_steps": int(a("pedal_overlap_steps")),
        "battery_limit_clipped_s": a("battery_clipped_s"),
        "motor_max_temp_c": float(th[thermal.S_MAX_MOTOR]),
        "inverter_max_temp_c": float(th[thermal.S_MAX_INVERTER]),
        "motor_derated_s": float(th[thermal.S_DERATED_TIME]),
        "motor_shutdowns": int(th[thermal.S_SHUTDOWN_COUNT]),
        "motor_fault_s": a("motor_off_fault_s"),
        "motor_rating_limited_s": a("motor_rating_limited_s"),
        "battery_rating_limited_s": a("battery_rating_limited_s"),
    }
    nec_j = metrics.net_energy_change_kwh(r.vehicle, r.soc0, soc_end) * J_PER_KWH   # J1711: charge x nominal V
    s.update(_charge_balance(r, dist_km, fuel_j, nec_j, fuel_l))
    # EPA label figures (derived 5-cycle equations; city for the UDDS and the 505, highway for HWFET)
    s["epa_cycle_type"] = kind
    s["fuel_mpg_label"] = metrics.epa_label_mpg(s["fuel_mpg_corrected"] or mpg, kind) if kind else None
    # the electric label figure is a charge-depleting one: a charge-sustaining run's battery energy is in
    # its corrected fuel instead
    s["electric_wh_per_km_label"] = (metrics.epa_label_electric(electric)
                                     if kind and electric is not None and electric > 0 and not s["charge_sustaining"]
                                     else None)
    s["peaks"] = dict(r.peaks or {})
    s["warnings"] = (plaus.run_warnings(r.vehicle, s, r.peaks or {}, r.dt_s)
                     + plaus.null_notes(s, dist, tractive_kwh, PER_KM_KEYS, PCT_OF_TRACTIVE_KEYS))
    return s
