"""Plausibility checks: every result is checked against the physics the model knows, and a figure that
goes beyond it is stated with a warning instead of being printed as if it were fine.

A warning is a dict ``{code, figure, value, limit, message}``: ``figure`` names the result it concerns
(a summary key, a performance figure), ``value`` and ``limit`` are numbers in the unit of that figure
(or null), ``message`` says what is wrong in one line. ``Result.summary["warnings"]``, the performance
figures, the E&EC metrics, the four-cycle and compare all carry a ``warnings`` list; the command line
prints them under its tables. The codes (README, "Plausibility warnings"):

* ``decel_beyond_grip`` / ``accel_beyond_grip``: the peak deceleration (acceleration) is above what the
  tyres can give, ``traction.friction_coefficient`` g (mu x the whole weight on driven wheels), with a
  margin of :data:`GRIP_MARGIN` for the aerodynamic drag and rolling resistance that help a stop.
  Checked whether the traction limit is on or not: with it off the model lets the tyres do what the
  brakes or the drive ask (``thesis`` and ``original`` have no tyre limit, so this fires on their stops).
* ``front_axle_beyond_grip`` / ``rear_axle_beyond_grip``: one axle's drive (or regenerative) force
  above mu x that axle's dynamic load (static share, longitudinal weight transfer with the measured
  acceleration, ``traction`` geometry), by more than :data:`GRIP_MARGIN`.
* ``power_beyond_sources``: the wheels received more power than the engine's full-load curve and the
  motor's ``max_power_kw`` can give together (+ :data:`POWER_MARGIN`).
* ``trace_miss``: the driver was more than 2 mph off the target for more than
  :data:`TRACE_MISS_LIMIT_PCT` % of the driving time: the figures are of a different cycle than named.
* ``time_step``: the step is beyond the range where the results have converged
  (:data:`CONVERGED_DT_S`, measured by ``bench/step_convergence.py``, table in docs/model.md); a step
  above :data:`MAX_DT_S` is refused.
* ``charge_not_balanced``: a charge-sustaining fuel figure whose net battery energy is above
  :data:`NEC_LIMIT_PCT` % of the fuel energy (SAE J1711's charge-balance criterion): read the corrected
  figure beside it.
* ``per_km_null``: a per-km figure is null because the distance is below :data:`MIN_DISTANCE_PER_KM_M`;
  ``pct_of_tractive_null``: a %-of-tractive figure is null because the positive tractive energy is below
  :data:`MIN_TRACTIVE_FOR_PCT_KWH`.
"""
from __future__ import annotations

import math

import numpy as np

from ..core.jit import kernel
from ..units import RPM_TO_RADPS, STANDARD_GRAVITY_MPS2

GRIP_MARGIN = 0.05
POWER_MARGIN = 0.05
TRACE_MISS_LIMIT_PCT = 2.0
# the longest step whose figures are all within 1.1 % of the 0.002 s run (energy figures within 0.08 %) (docs/model.md, "Time step")
CONVERGED_DT_S = 0.02
MAX_DT_S = 0.5
NEC_LIMIT_PCT = 1.0
MIN_DISTANCE_PER_KM_M = 100.0
MIN_TRACTIVE_FOR_PCT_KWH = 0.01


def warning(code: str, figure: str, value, limit, message: str) -> dict:
    f = (lambda x: None if x is None or (isinstance(x, float) and not math.isfinite(x)) else float(x))
    return {"code": code, "figure": figure, "value": f(value), "limit": f(limit), "message": message}


# ------------------------------------------------------------------------------------------------ grip
def grip_limit_g(cfg) -> float:
    """The tyres' limit in g: mu, whether the traction limit is on or not."""
    return float(cfg.traction.friction_coefficient)


def check_grip(cfg, peak_accel_g, peak_decel_g, accel_figure: str, decel_figure: str) -> list[dict]:
    mu = grip_limit_g(cfg)
    lim = mu * (1.0 + GRIP_MARGIN)
    off = "" if cfg.traction.enabled else " (the traction limit is off: the model does not cut the force)"
    out = []
    if peak_decel_g is not None and peak_decel_g > lim:
        out.append(warning("decel_beyond_grip", decel_figure, peak_decel_g, lim,
                           f"{decel_figure} {peak_decel_g:.2f} g is above the tyres' grip, mu "
                           f"{mu:g} (traction.friction_coefficient) + {100 * GRIP_MARGIN:g} %{off}; the braking "
                           "figures are beyond what the tyres can do"))
    if peak_accel_g is not None and peak_accel_g > lim:
        out.append(warning("accel_beyond_grip", accel_figure, peak_accel_g, lim,
                           f"{accel_figure} {peak_accel_g:.2f} g is above the tyres' grip, mu {mu:g} "
                           f"(traction.friction_coefficient) + {100 * GRIP_MARGIN:g} %{off}; the acceleration "
                           "figures are beyond what the tyres can do"))
    return out


def peaks(df, cfg) -> dict:
    """Peak figures of a full time series, for the checks (computed before any channel selection):
    peak acceleration and deceleration [g] while moving, the axles' largest force / grip ratio, the
    largest wheel power [kW] and the largest wheel power beyond the engine rotor's release [kW]
    (:func:`peaks_numpy` says how each is found). One compiled pass over the rows (:func:`_peaks_pass`:
    a study sample checks its run, and numpy's two dozen passes over the arrays were a tenth of a UDDS
    sample at dt 0.1 s); the same figures to the last bit as :func:`peaks_numpy` (a property test
    compares them), which it falls back to where an input is not finite."""
    t = np.asarray(df["time_s"], np.float64)   # (a DataFrame, or a mapping of the record's columns)
    v = np.asarray(df["speed_mps"], np.float64)
    if len(t) < 2 or "front_force_n" not in df:
        return peaks_numpy(df, cfg)
    none = np.zeros(0)
    gr = np.asarray(df["grade"], np.float64) if "grade" in df else none
    rpm = np.asarray(df["engine_speed_rpm"], np.float64) if "engine_speed_rpm" in df else none
    tr, ch = cfg.traction, cfg.chassis
    res = _peaks_pass(t, v, np.asarray(df["front_force_n"], np.float64), np.asarray(df["rear_force_n"], np.float64),
                      gr, rpm, ch.mass_kg, ch.gravity_mps2, tr.friction_coefficient, tr.front_weight_fraction,
                      tr.cg_height_m, tr.wheelbase_m, cfg.engine.inertia_kgm2)
    if not res[0]:
        return peaks_numpy(df, cfg)
    keys = ("peak_accel_g", "peak_decel_g", "front_grip_ratio", "rear_grip_ratio", "peak_wheel_power_kw",
            "peak_wheel_power_beyond_rotor_kw")
    out = dict(zip(keys, (float(x) for x in res[1:])))
    if not res[7]:   # no row moving: no axle figures (the wheel powers too, as numpy's)
        for k in keys[2:]:
            out[k] = None
    return out


@kernel
def _peaks_pass(t, v, ff, fr, gr, rpm, m, gravity, mu, front_fraction, cg_height, wheelbase, inertia):
    """:func:`peaks_numpy`'s figures in one pass over the rows, each with numpy's operations in numpy's
    order. Returns (all inputs finite, peak acceleration g, peak deceleration g, front and rear grip
    ratio, peak wheel power kW, beyond the rotor's release kW, a row moving)."""
    n = t.size
    g = STANDARD_GRAVITY_MPS2
    lim = mu * g
    k_transfer = m * cg_height / wheelbase
    share_f, share_r = front_fraction, 1.0 - front_fraction
    a_max, a_min = -np.inf, np.inf
    r_f, r_r = -np.inf, -np.inf
    p_max, q_max = -np.inf, -np.inf
    moving = False
    a_row_prev = 0.0   # a_row of the row before (0 at the first row, as numpy's concatenation)
    for i in range(n):
        for x in (t[i], v[i], ff[i], fr[i]):
            if not math.isfinite(x):
                return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
        if i > 0:
            dt = max(t[i] - t[i - 1], 1e-12)
            a = (v[i] - v[i - 1]) / dt
            a_max = max(a_max, a)
            a_min = min(a_min, a)
            a_row = min(max(a, -lim), lim)
        else:
            dt = 0.0
            a_row = 0.0
        p = (ff[i] + fr[i]) * v[i]
        p_max = max(p_max, p)
        q = p
        if rpm.size and i > 0:
            w = rpm[i] * RPM_TO_RADPS
            w_prev = rpm[i - 1] * RPM_TO_RADPS
            w2, w2_prev = w * w, w_prev * w_prev
            if not (math.isfinite(w2) and math.isfinite(w2_prev)):
                return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
            q = p - max(-inertia * (w2 - w2_prev) / (2.0 * dt), 0.0)
        q_max = max(q_max, q)
        if v[i] > 0.1:
            moving = True
            if gr.size:
                if not math.isfinite(gr[i]):
                    return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
                weight = m * gravity * (1.0 / np.sqrt(1.0 + gr[i] * gr[i]))
            else:
                weight = m * gravity * 1.0
            at_row = k_transfer * a_row
            at_before = k_transfer * a_row_prev
            f = abs(ff[i])
            load = weight * share_f
            r_f = max(r_f, min(f / (mu * max(load - 1.0 * at_row, 1e-6)),
                               f / (mu * max(load - 1.0 * at_before, 1e-6))))
            f = abs(fr[i])
            load = weight * share_r
            r_r = max(r_r, min(f / (mu * max(load - -1.0 * at_row, 1e-6)),
                               f / (mu * max(load - -1.0 * at_before, 1e-6))))
        a_row_prev = a_row
    return (True, max(a_max, 0.0) / g, max(-a_min, 0.0) / g, r_f, r_r, max(p_max, 0.0) / 1000.0,
            max(q_max, 0.0) / 1000.0, moving)


def peaks_numpy(df, cfg) -> dict:
    """:func:`peaks` with numpy's array operations: the reference the compiled one is tested against
    (and what :func:`peaks` falls back to on a non-finite input). Peak figures of a full time series, for the checks (computed before any channel selection):
    peak acceleration and deceleration [g] while moving, the axles' largest force / grip ratio, the
    largest wheel power [kW] and the largest wheel power beyond the engine rotor's release [kW].

    An axle's grip is mu times its dynamic load; the load transfer is taken at the row's acceleration and at
    the row before's, and the smaller ratio counts: the model's axle loads follow the acceleration one step
    late (the tyre limit of a step is set by the loads at the step before's acceleration), so a force that
    jumps with a gear change is held to the grip of the load it had. A sustained force beyond the grip shows
    in both. The engine rotor's release is the kinetic power its inertia gives up as it slows, -J w dw/dt
    (an upshift's synchronisation passes it to the wheels through the clutch), counted as a source."""
    t = np.asarray(df["time_s"], float)   # (a DataFrame, or a mapping of the record's columns)
    v = np.asarray(df["speed_mps"], float)
    out = {"peak_accel_g": None, "peak_decel_g": None, "front_grip_ratio": None, "rear_grip_ratio": None,
           "peak_wheel_power_kw": None, "peak_wheel_power_beyond_rotor_kw": None}
    if len(t) < 2:
        return out
    dt = np.maximum(np.diff(t), 1e-12)
    a = np.diff(v) / dt
    g = STANDARD_GRAVITY_MPS2
    out["peak_accel_g"] = float(max(a.max(), 0.0) / g)
    out["peak_decel_g"] = float(max(-a.min(), 0.0) / g)
    tr = cfg.traction
    m = cfg.chassis.mass_kg
    mu = tr.friction_coefficient
    # the acceleration reached at each row, within the grip (beyond it the vehicle-level check speaks;
    # the weight transfer of an impossible deceleration would unload an axle to nothing), and the row before's
    a_row = np.clip(np.concatenate([[0.0], a]), -mu * g, mu * g)
    del a
    a_before = np.concatenate([[0.0], a_row[:-1]])
    gr = np.asarray(df["grade"], float) if "grade" in df else None
    weight = m * cfg.chassis.gravity_mps2 * (1.0 / np.sqrt(1.0 + gr * gr) if gr is not None else 1.0)
    k_transfer = m * tr.cg_height_m / tr.wheelbase_m
    moving = np.flatnonzero(v > 0.1)   # (the rows moving, taken out of each array once)
    if "front_force_n" in df and len(moving):
        w_mov = weight if np.isscalar(weight) else weight[moving]
        at_row, at_before = k_transfer * a_row[moving], k_transfer * a_before[moving]

        def ratio(force, share, sign):   # the smaller of the force / grip at the two accelerations, moving
            f = np.abs(np.asarray(force, float)[moving])
            load = w_mov * share
            r = np.minimum(f / (mu * np.maximum(load - sign * at_row, 1e-6)),
                           f / (mu * np.maximum(load - sign * at_before, 1e-6)))
            return float(r.max())
        out["front_grip_ratio"] = ratio(df["front_force_n"], tr.front_weight_fraction, 1.0)
        out["rear_grip_ratio"] = ratio(df["rear_force_n"], 1.0 - tr.front_weight_fraction, -1.0)
        del a_row, a_before
        p = (np.asarray(df["front_force_n"], float) + np.asarray(df["rear_force_n"], float)) * v
        out["peak_wheel_power_kw"] = float(max(p.max(), 0.0) / 1000.0)
        if "engine_speed_rpm" in df:   # less the rotor's release, -J w dw/dt (where the rotor slows)
            w2 = np.square(np.asarray(df["engine_speed_rpm"], float) * RPM_TO_RADPS)
            p[1:] -= np.maximum(-cfg.engine.inertia_kgm2 * np.diff(w2) / (2.0 * dt), 0.0)
        out["peak_wheel_power_beyond_rotor_kw"] = float(max(p.max(), 0.0) / 1000.0)
    return out


def check_axles(cfg, pk: dict) -> list[dict]:
    out = []
    lim = 1.0 + GRIP_MARGIN
    for axle in ("front", "rear"):
        r = pk.get(f"{axle}_grip_ratio")
        if r is not None and r > lim:
            out.append(warning(f"{axle}_axle_beyond_grip", f"{axle}_force_n", r, lim,
                               f"the {axle} axle's force reached {r:.2f} x its grip (mu "
                               f"{cfg.traction.friction_coefficient:g} x its dynamic load): beyond what its "
                               "tyres can transmit" + ("" if cfg.traction.enabled else
                                                        " (the traction limit is off)")))
    return out


# ----------------------------------------------------------------------------------------------- power
def source_power_kw(cfg) -> float:
    """The most the sources can give the wheels: the engine's full-load power plus the motor's."""
    from ..components import engine as engine_mod
    rpm = np.linspace(cfg.engine.idle_speed_rpm, cfg.engine.max_speed_rpm, 400)
    p_eng = float((engine_mod.wot_torque_curve_nm(cfg.engine, rpm) * rpm * RPM_TO_RADPS).max()) / 1000.0
    p_mot = float(cfg.motor.max_power_kw) if cfg.controller.motor_enabled else 0.0
    return p_eng + p_mot


def check_power(cfg, pk: dict) -> list[dict]:
    p = pk.get("peak_wheel_power_beyond_rotor_kw")
    if p is None:
        return []
    src = source_power_kw(cfg)
    lim = src * (1.0 + POWER_MARGIN)
    if p > lim:
        return [warning("power_beyond_sources", "peak_wheel_power_kw", p, lim,
                        f"the wheels received {p:.0f} kW beyond what the engine's rotor gave up as it slowed, more "
                        f"than the engine's full-load power and the motor's max_power_kw give together "
                        f"({src:.0f} kW): energy from nowhere")]
    return []


# ----------------------------------------------------------------------------------------- step, trace
def check_step(dt_s: float) -> list[dict]:
    if dt_s > CONVERGED_DT_S + 1e-12:
        return [warning("time_step", "dt_s", dt_s, CONVERGED_DT_S,
                        f"time step {dt_s:g} s is beyond {CONVERGED_DT_S:g} s, the longest step whose figures "
                        "are all within 1.1 % of a 0.002 s run (docs/model.md, 'Time step'): the results have not "
                        "converged; use a shorter step")]
    return []


def check_trace(summary: dict) -> list[dict]:
    miss = summary.get("trace_miss_pct")
    if miss is not None and miss > TRACE_MISS_LIMIT_PCT:
        return [warning("trace_miss", "trace_miss_pct", miss, TRACE_MISS_LIMIT_PCT,
                        f"the vehicle was more than 2 mph off the target for {miss:.1f} % of the driving time "
                        f"(above {TRACE_MISS_LIMIT_PCT:g} %): its figures are not those of the cycle as scheduled")]
    return []


def check_charge_balance(figure: str, nec_pct) -> list[dict]:
    if nec_pct is not None and abs(nec_pct) > NEC_LIMIT_PCT:
        return [warning("charge_not_balanced", figure, nec_pct, NEC_LIMIT_PCT,
                        f"the net battery energy is {nec_pct:+.1f} % of the fuel energy (|NEC| above "
                        f"{NEC_LIMIT_PCT:g} %, SAE J1711): the raw fuel figure is not charge-balanced; "
                        "read the corrected one")]
    return []


def null_notes(summary: dict, distance_m: float, tractive_kwh: float, per_km_keys, pct_keys) -> list[dict]:
    out = []
    if distance_m < MIN_DISTANCE_PER_KM_M:
        for k in per_km_keys:
            if k in summary and summary[k] is None:
                out.append(warning("per_km_null", k, distance_m, MIN_DISTANCE_PER_KM_M,
                                   f"{k} is null: {distance_m:.1f} m driven, below the {MIN_DISTANCE_PER_KM_M:g} m "
                                   "a per-km figure needs"))
    if tractive_kwh < MIN_TRACTIVE_FOR_PCT_KWH:
        for k in pct_keys:
            if k in summary and summary[k] is None:
                out.append(warning("pct_of_tractive_null", k, tractive_kwh, MIN_TRACTIVE_FOR_PCT_KWH,
                                   f"{k} is null: the positive tractive energy, {1000 * tractive_kwh:.2f} Wh, is "
                                   f"below the {1000 * MIN_TRACTIVE_FOR_PCT_KWH:g} Wh a % of it needs"))
    return out


def run_warnings(cfg, summary: dict, pk: dict, dt_s: float) -> list[dict]:
    """The warnings of one simulation (``Result.summary["warnings"]``)."""
    w = check_step(dt_s)
    w += check_grip(cfg, pk.get("peak_accel_g"), pk.get("peak_decel_g"), "peak_accel_g", "peak_decel_g")
    w += check_axles(cfg, pk)
    w += check_power(cfg, pk)
    w += check_trace(summary)
    w += check_charge_balance("fuel_l_per_100km", summary.get("net_energy_pct_of_fuel"))
    return w


def format_warning(w: dict) -> str:
    return f"warning [{w['code']}] {w['message']}"
