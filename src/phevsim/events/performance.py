"""Dynamic performance events (docs/spec.md, 12. Drive cycles and events): the performance cycle, its variants and the
0-60 mph, 50-70 mph and 60-0 mph figures, each with the rule that starts and stops it.

Performance cycle (10 Hz target):
    0-7 s rest; 7-8 s sport-mode pulse (target 0.5 m/s for 1 s); rest to 20 s;
    20 s  launch: the target steps to 70 mph (wide open past 60 mph) and holds to 45 s;
          down at 1 m/s^2 to 50 mph, steady 50 mph for 20 s;
          (``launch_target_mph`` / ``--launch-target-mph`` sets the launch target, 50-100 mph)
    pass: the target steps to 75 mph (wide open through 50-70 mph) for 20 s;
          down at 1 m/s^2 to 60 mph, steady 60 mph for 20 s;
    stop: the target steps to 0 (full brake) and stays there 15 s.

Rules (measured on the simulated trace, interpolated between 100 Hz samples):
* 0-60 mph: from the first wheel movement after the launch step (speed > 0.1 mph) to the first time
  the speed reaches 60 mph (a vehicle already creeping at the launch: from the accelerator press). First movement, not the pedal step, because a track stopwatch or GPS
  starts when the car moves; no one-foot roll-out is subtracted.
* 50-70 mph: from the accelerator press at steady 50 mph (the pedal rising 5 % above its steady
  value; if the speed is below 50 mph then, from when it passes 50 mph) to the first time the speed
  reaches 70 mph.
* The launch phase runs from the launch step to the end of the target's hold; a 0-60 mph counts only
  if 60 mph is reached in it.
* launch target reached: from the launch step to the first time the speed reaches the launch target
  in the launch phase (``launch_target_reached_s``, null if it does not).
* launch settle: from the launch step to the time after which the speed stays within +-1 mph of the
  launch target until the target leaves it (``launch_settle_s``, null if it is still outside at the
  end of the hold); with ``launch_end_speed_error_mph`` and ``launch_overshoot_mph``. The original
  driver (P 65, I 1, no feed-forward, its integral held while the pedal is saturated) comes out of
  the wide-open launch with no integral and must build its whole cruise pedal at 1 % per metre of
  error: it approaches the target from below and never reaches it in the hold (docs/spec.md, 10. Driver model), whatever
  the target (at 60 mph: it never reaches 60 mph).
* 60-0 mph: from the first brake-pedal application at the stop (steady 60 mph) to the first time the
  speed falls below 0.1 mph; distance integrated over that interval, reported with the speed at brake
  application (``braking_60_1_mph_m``: to 1 mph, defined also for a vehicle that never comes to rest).
The driver looks 0.35 s ahead, so it acts just before each step of the target: every rule searches
from 1 s before its step.
"""
from __future__ import annotations

import numpy as np

from ..vehicle.config import DEFAULT_VEHICLE
from ..cycles import (LAUNCH_T, LAUNCH_TARGET_MPH, LAUNCH_TARGET_RANGE_MPH, Cycle,  # noqa: F401
                      performance_cycle)
from ..errors import InputError
from ..core.simulate import load_vehicle, simulate
from ..units import MPH_TO_MPS, STANDARD_GRAVITY_MPS2, m_to_ft

PRE_S = 1.0  # the driver's look-ahead (0.35 s) acts before each step: rules search from 1 s before it
MODES = ("hybrid", "motor", "engine")
SETTLE_BAND_MPH = 1.0   # the launch counts as settled on its target within this band


def event_times(cyc: Cycle):
    """(launch step, pass step, stop step) times of the performance cycle."""
    v = cyc.speed_mps
    t = cyc.time_s
    dv = np.diff(v)
    steps = t[1:][np.abs(dv) > 5.0]
    launch = steps[0]
    pass_ = steps[1] if len(steps) > 1 else np.nan
    stop = steps[-1]
    return float(launch), float(pass_), float(stop)


def mode_overrides(mode: str) -> dict:
    if mode == "hybrid":
        return {}
    if mode == "motor":
        return {"controller.mode": "cd", "controller.sport_pulse_enable": False}
    if mode == "engine":
        return {"controller.mode": "cs", "controller.motor_enabled": False}
    raise InputError(f"--mode {mode!r}: choose hybrid, motor or engine")


def _cross_up(t, v, level, t_from):
    m = t >= t_from
    tt, vv = t[m], v[m]
    idx = np.flatnonzero((vv[1:] >= level) & (vv[:-1] < level))
    if len(idx) == 0:
        return None
    i = idx[0]
    return float(tt[i] + (level - vv[i]) * (tt[i + 1] - tt[i]) / (vv[i + 1] - vv[i]))


def _cross_down(t, v, level, t_from):
    m = t >= t_from
    tt, vv = t[m], v[m]
    idx = np.flatnonzero((vv[1:] < level) & (vv[:-1] >= level))
    if len(idx) == 0:
        return None
    i = idx[0]
    return float(tt[i] + (vv[i] - level) * (tt[i + 1] - tt[i]) / (vv[i] - vv[i + 1]))


def measure(result) -> dict:
    """The performance figures and the rule used for each, from a performance-cycle result."""
    df = result.timeseries
    t = df.time_s.to_numpy()
    v = df.speed_mps.to_numpy()
    x = df.distance_m.to_numpy()
    launch, pass_, stop = event_times(result.cycle)
    acc = np.gradient(v, t)
    out = {"vehicle": result.vehicle.name}
    # 0-60
    t0 = _cross_up(t, v, 0.1 * MPH_TO_MPS, launch - PRE_S)
    creeping = float(np.interp(launch - PRE_S, t, v)) >= 0.1 * MPH_TO_MPS
    if creeping:  # already rolling (a driver that creeps at stops): start at the accelerator press
        press0 = np.flatnonzero((t >= launch - PRE_S) & (df.accel_pedal.to_numpy() > 0))
        t0 = float(t[press0[0]]) if len(press0) else None
    out["rolling_at_launch"] = creeping
    # the launch phase: from the launch step to the end of the target's hold (the hold is exactly constant)
    tgt = df.target_speed_mps.to_numpy()
    v_l = float(result.cycle.speed_mps[(result.cycle.time_s >= launch)][0])
    out["launch_target_mph"] = v_l / MPH_TO_MPS
    below = np.flatnonzero((t > launch + 1.0) & (tgt < v_l - 1e-6))
    hold_end = float(t[below[0]]) if len(below) else float(t[-1])
    out["launch_hold_end_s"] = hold_end
    t60 = _cross_up(t, v, 60 * MPH_TO_MPS, launch - PRE_S)
    if t60 is not None and t60 >= hold_end:   # 60 mph only after the launch phase: not a 0-60
        t60 = None
    out["accel_0_60_mph_s"] = (t60 - t0) if (t0 is not None and t60 is not None) else None
    out["accel_0_60_start_s"] = t0
    out["accel_0_60_end_s"] = t60
    w = (t >= launch - PRE_S) & (t < pass_ - PRE_S)
    out["launch_peak_speed_mph"] = float(v[w].max() / MPH_TO_MPS)
    out["launch_peak_accel_mps2"] = float(acc[w].max())
    out["launch_peak_accel_g"] = out["launch_peak_accel_mps2"] / STANDARD_GRAVITY_MPS2
    # does the driver reach, and settle on, the launch target? (the original does neither: docs/spec.md, 10)
    t_reach = _cross_up(t, v, v_l, launch - PRE_S)
    out["launch_target_reached_s"] = (t_reach - launch) if (t_reach is not None and t_reach < hold_end) else None
    wl = (t >= launch) & (t < hold_end - PRE_S)   # before the driver's look-ahead sees the target leave
    err = v[wl] - v_l
    out["launch_end_speed_error_mph"] = float(err[-1] / MPH_TO_MPS)
    out["launch_overshoot_mph"] = float(max(err.max(), 0.0) / MPH_TO_MPS)
    outside = np.flatnonzero(np.abs(err) > SETTLE_BAND_MPH * MPH_TO_MPS)
    if len(outside) == 0:
        out["launch_settle_s"] = 0.0
    elif outside[-1] == len(err) - 1:
        out["launch_settle_s"] = None
    else:
        out["launch_settle_s"] = float(t[wl][outside[-1] + 1] - launch)
    # 50-70: from the accelerator press at steady 50 mph (pedal rising 5 % above its steady value)
    a_p = df.accel_pedal.to_numpy()
    i0 = np.searchsorted(t, pass_ - PRE_S - 2.0)
    steady = float(np.median(a_p[max(i0 - 200, 0):i0])) if i0 > 0 else 0.0
    press = np.flatnonzero((t >= pass_ - PRE_S) & (a_p > steady + 0.05))
    s50 = None
    if len(press):
        s50 = float(t[press[0]])
        if v[press[0]] < 50 * MPH_TO_MPS:
            s50 = _cross_up(t, v, 50 * MPH_TO_MPS, s50)
    t70 = _cross_up(t, v, 70 * MPH_TO_MPS, pass_ - PRE_S)
    out["accel_50_70_mph_s"] = (t70 - s50) if (s50 is not None and t70 is not None and t70 < stop) else None
    out["accel_50_70_start_s"] = s50
    out["accel_50_70_end_s"] = t70
    out["speed_at_pass_start_mph"] = float(np.interp(s50, t, v) / MPH_TO_MPS) if s50 is not None else None
    # 60-0
    b = df.brake_pedal.to_numpy()
    after = np.flatnonzero((t >= stop - PRE_S) & (b > 0))
    out["braking_60_0_mph_m"] = None
    out["braking_60_0_mph_ft"] = None
    if len(after):
        tb = float(t[after[0]])
        ib = after[0]
        tstop = _cross_down(t, v, 0.1 * MPH_TO_MPS, tb)
        out["braking_start_s"] = tb
        out["braking_start_speed_mph"] = float(v[ib] / MPH_TO_MPS)
        out["braking_end_s"] = tstop
        t1 = _cross_down(t, v, 1.0 * MPH_TO_MPS, tb)
        out["braking_60_1_mph_m"] = float(np.interp(t1, t, x)) - float(x[ib]) if t1 is not None else None
        if tstop is not None:
            xs = float(np.interp(tstop, t, x))
            out["braking_60_0_mph_m"] = xs - float(x[ib])
            out["braking_60_0_mph_ft"] = m_to_ft(out["braking_60_0_mph_m"])
            out["braking_time_s"] = tstop - tb
        ws = t >= tb
        out["braking_peak_decel_mps2"] = float(-acc[ws].min())
        out["braking_peak_decel_g"] = out["braking_peak_decel_mps2"] / STANDARD_GRAVITY_MPS2
        # does it come to rest and stay there?
        tail = t >= (tstop if tstop is not None else t[-1]) + 0.5
        out["after_stop_max_speed_mph"] = float(v[tail].max() / MPH_TO_MPS) if tail.any() else None
        out["after_stop_min_speed_mph"] = float(v[t >= tb + 1.0].min() / MPH_TO_MPS)
    out["pedal_overlap_steps"] = result.summary["pedal_overlap_steps"]
    out["sport_mode_enabled_s"] = (float(t[np.argmax(df.sport_mode.to_numpy() > 0)])
                                   if (df.sport_mode > 0).any() else None)
    out["rules"] = {
        "accel_0_60_mph_s": "first wheel movement (> 0.1 mph) after the launch step -> first time >= 60 mph",
        "accel_50_70_mph_s": "accelerator press at steady 50 mph (or the 50 mph crossing after it) -> first time >= 70 mph",
        "braking_60_0_mph_m": "first brake application at the stop from steady 60 mph -> speed < 0.1 mph; distance over it",
        "launch_target_reached_s": "launch step -> first time the speed reaches the launch target before its "
                                   "hold ends (null: it does not)",
        "launch_settle_s": f"launch step -> from when the speed stays within +-{SETTLE_BAND_MPH:g} mph of the launch "
                           "target to the end of its hold (null: it does not)",
    }
    return out


def run_performance(vehicle=DEFAULT_VEHICLE, mode: str = "hybrid", overrides=None, dt_s: float = 0.01, soc0: float = 0.9,
                    launch_target_mph: float = LAUNCH_TARGET_MPH):
    """Simulate the performance cycle in one variant; returns (figures, result)."""
    cyc = performance_cycle(launch_target_mph)
    ov = dict(mode_overrides(mode))
    veh = load_vehicle(vehicle, overrides)
    if mode == "motor" and not veh.controller.motor_enabled:
        raise InputError(f"--mode motor: vehicle {veh.name!r} has no motor (controller.motor_enabled false)")
    if mode == "engine" and veh.generator.enabled:
        raise InputError(f"--mode engine: vehicle {veh.name!r} is a series hybrid (generator.enabled): its engine "
                         "never drives the wheels; use --mode hybrid or motor")
    veh = load_vehicle(veh, ov) if ov else veh
    res = simulate(veh, cyc, dt_s=dt_s, output_dt_s=dt_s, soc0=soc0)
    figs = measure(res)
    figs["mode"] = mode
    figs["warnings"] = performance_warnings(res, figs)
    return figs, res


# the run's checks that do not apply to the performance cycle: its steps are meant to be missed, and it
# has no per-km or charge-sustaining figure
_NOT_FOR_EVENTS = {"trace_miss", "charge_not_balanced", "per_km_null", "pct_of_tractive_null",
                   "accel_beyond_grip", "decel_beyond_grip"}


def performance_warnings(res, figs) -> list[dict]:
    """The events' plausibility warnings (phevsim.vehicle.plausibility): the launch's peak acceleration and the
    stop's peak deceleration against the tyres' grip, each axle's force, the power against the sources
    and the time step."""
    from ..vehicle import plausibility as plaus
    w = plaus.check_grip(res.vehicle, figs.get("launch_peak_accel_g"), figs.get("braking_peak_decel_g"),
                         "launch_peak_accel_g", "braking_peak_decel_g")
    return w + [x for x in res.summary["warnings"] if x["code"] not in _NOT_FOR_EVENTS]
