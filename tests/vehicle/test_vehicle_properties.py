"""Property-based whole-vehicle tests: random but valid, physically plausible vehicles on short cycles.

tests/core/test_invariants.py checks the invariants on the fixed presets; here hypothesis draws the vehicle
(preset, road load, motor, pack, accessories, trailer, traction limit, controller mode, advancements),
the initial SOC, the time step and the cycle (the 505, synthetic steps / ramps / a steep +-8 % hill /
stop-and-go, or a random piecewise-linear trace with grade), and every run must keep them:

* it finishes (an InputError is a refused draw and is rejected; nothing else may be raised, not even a
  SimulationError);
* every time-series value (and every float of the summary) is finite;
* the energy audit closes to round-off (test_invariants.py's measure: |residual| < 1e-6 kWh per kWh of
  positive tractive energy, at least 1e-6 kWh; and < 0.1 % where that energy is above 10 Wh);
* every component's loss is >= 0 (round-off) where the model books losses both ways (the
  ``original``'s reverse-flow and inverter-accounting bugs are known to give negative losses, so those
  rows are checked only when their fix is on);
* SOC within [0, 1]; accelerator and brake never both pressed; speed >= 0, distance never decreasing;
* engine speed and torque within their limits while it runs, motor torque within its peak curve,
  battery current within its (tapered, voltage-limited) limits and terminal voltage within the
  cell voltage window;
* no fuel and no engine in charge depleting (outside sport mode).

Two invariants this search found broken have their own tests at the end, with the minimal reproductions
as examples: no energy from or into nowhere at the pack's limits (battery_limit_shortfall = 0; the
controller's torque-for-power search did not converge on a flat efficiency map), and the engine below
its red line (a kick-down, then motor assist within min_gear_time_s); both are fixed and every run checks them.

Runs record every step (``output_dt_s = dt_s``), so the per-step limits are checked at every step,
against the limits at the step's start (the kernel reads limits at the start-of-step speed and SOC).

Examples per test: the deterministic CI profile of conftest.py with the counts below; to search,
``HYPOTHESIS_PROFILE=explore PHEVSIM_PROP_EXAMPLES=300 pytest tests/vehicle/test_vehicle_properties.py``.
"""
from __future__ import annotations

import functools
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, note, settings
from hypothesis import strategies as st

import phevsim
from phevsim.vehicle.advancements import ADVANCEMENTS
from phevsim.components import motor as motor_mod
from phevsim.errors import InputError
from phevsim.units import C_PER_AH, RPM_TO_RADPS
from phevsim.vehicle.pack import build

_N = int(os.environ.get("PHEVSIM_PROP_EXAMPLES", "0") or 0)


def _settings(default_examples):
    return settings(max_examples=_N or default_examples, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


finite = dict(allow_nan=False, allow_infinity=False)

# ------------------------------------------------------------------------------------------- cycles


def _trace(name, pts):
    """A 1 Hz cycle through (t, speed m/s, grade rise/run) points, interpolated linearly."""
    tp = np.array([p[0] for p in pts], float)
    t = np.arange(0.0, tp[-1] + 0.5)
    v = np.interp(t, tp, [p[1] for p in pts])
    g = np.interp(t, tp, [p[2] for p in pts])
    return phevsim.Cycle(name, t, v, g)


def _stop_and_go():
    pts, t = [(0, 0, 0)], 0
    for vmax, stop in ((6, 2), (9, 1), (4, 3), (11, 1), (7, 2)):
        pts += [(t + stop, 0, 0), (t + stop + 4, vmax, 0), (t + stop + 7, vmax, 0), (t + stop + 11, 0, 0)]
        t += stop + 11
    pts.append((t + 3, 0, 0))
    return _trace("stop_and_go", pts)


SYNTHETIC = {
    # speed steps (one second each): more than the drivetrain can follow, then a step down
    "steps": lambda: _trace("steps", [(0, 0, 0), (4, 0, 0), (5, 12, 0), (35, 12, 0), (36, 26, 0), (70, 26, 0),
                                      (71, 5, 0), (90, 5, 0), (91, 0, 0), (100, 0, 0)]),
    # ramps: 1 m/s^2 up to 30 m/s, cruise, 1.5 m/s^2 down
    "ramps": lambda: _trace("ramps", [(0, 0, 0), (3, 0, 0), (33, 30, 0), (55, 30, 0), (75, 0, 0), (80, 0, 0)]),
    # a steep hill: +8 % with a stop and a hill start on it, then -8 % downhill to a stop on the slope
    "hill8": lambda: _trace("hill8", [(0, 0, 0), (4, 0, 0), (14, 14, 0), (18, 14, 0.08), (45, 14, 0.08),
                                      (55, 0, 0.08), (60, 0, 0.08), (70, 14, 0.08), (80, 14, 0.08),
                                      (84, 14, 0), (90, 20, -0.08), (140, 20, -0.08), (150, 0, -0.08),
                                      (155, 0, -0.08), (158, 0, 0)]),
    "stop_and_go": _stop_and_go,
    # a long descent at 6 %: regeneration into a (nearly) full pack
    "descent": lambda: _trace("descent", [(0, 0, -0.06), (20, 20, -0.06), (280, 20, -0.06), (300, 0, -0.06)]),
}


@functools.lru_cache(maxsize=None)
def _named_cycle(name):
    return SYNTHETIC[name]() if name in SYNTHETIC else phevsim.load_cycle(name)


def _random_cycle(segments):
    """A cycle from (duration s, end speed m/s, grade) segments, starting and ending at rest."""
    pts, t = [(0.0, 0.0, segments[0][2])], 0.0
    for dur, v, g in segments:
        t += dur
        pts.append((t, v, g))
    pts += [(t + 15.0, 0.0, segments[-1][2]), (t + 18.0, 0.0, segments[-1][2])]
    return _trace("random", pts)


def make_cycle(spec):
    return _named_cycle(spec) if isinstance(spec, str) else _random_cycle(spec)


random_segments = st.lists(
    # any speed, tiny ones too (a 1e-300 m/s target: the distance error in % is null below 1 m of cycle)
    st.tuples(st.integers(1, 25), st.one_of(st.just(0.0), st.floats(0.0, 0.3, **finite), st.floats(0.3, 33.0, **finite)),
              st.floats(-0.08, 0.08, **finite)),
    min_size=2, max_size=6).map(tuple)

# ------------------------------------------------------------------------------------------- vehicles
PRESETS = ["thesis", "original", "stock", "pttr", "series"]
soc0s = st.one_of(st.floats(0.0, 1.0, **finite), st.floats(0.17, 0.23, **finite), st.floats(0.97, 1.0, **finite),
                  st.sampled_from([0.0, 0.2, 0.2 + 1e-9, 0.9, 1.0]))
dts = st.sampled_from([0.005, 0.01, 0.02, 0.05])

ROAD = {"chassis.mass_kg": st.floats(1000.0, 3500.0, **finite),
        "chassis.drag_coefficient": st.floats(0.20, 0.45, **finite),
        "chassis.frontal_area_m2": st.floats(1.8, 3.2, **finite),
        "chassis.rolling_coefficient": st.floats(0.006, 0.016, **finite)}
OPTIONS = {"accessories.load_w": st.floats(0.0, 3000.0, **finite),
           "trailer.enabled": st.booleans(),
           "traction.enabled": st.booleans(),
           "traction.friction_coefficient": st.floats(0.3, 1.1, **finite),   # snow .. dry
           "engine.engine_braking": st.booleans(),
           "brakes.split_from_load": st.booleans(),
           "transmission.shift_map": st.sampled_from(["normal", "eco", "sport"]),
           "traction.pitch_gradient_deg_per_g": st.floats(0.0, 4.0, **finite),
           "torque_converter.enabled": st.booleans(),
           "transmission.downshift_sync": st.booleans(),
           "transmission.upshift_sync": st.booleans(),
           "transmission.sport_follows_pedal": st.booleans(),
           "engine.torque_response_s": st.floats(0.0, 0.6, **finite),
           "advancements.all": st.booleans(),
           "advancements.complete_model": st.booleans()}
ELECTRIC = {"motor.peak_torque_nm": st.floats(120.0, 500.0, **finite),
            "motor.max_power_kw": st.floats(40.0, 200.0, **finite),
            "battery.cells_parallel": st.integers(1, 6),
            "battery.cell_capacity_ah": st.floats(4.0, 40.0, **finite),   # some packs too small: refused
            # peak/continuous ratings (a weak motor below its 288 N m / 95 kW continuous rating: refused)
            "motor.rating_limit": st.booleans(),
            "motor.peak_duration_s": st.floats(0.5, 60.0, **finite),
            "battery.rating_limit": st.booleans(),
            "battery.peak_duration_s": st.floats(0.5, 30.0, **finite),
            "motor.use_loss_map": st.booleans(),
            "controller.cs_shift_torque_fill": st.booleans(),
            "battery.bus_resistance_ohm": st.floats(0.0, 0.05, **finite)}


@st.composite
def vehicles(draw, presets=PRESETS, modes=("auto", "cd", "cs")):
    preset = draw(st.sampled_from(presets))
    opt = dict(ROAD, **OPTIONS)
    if preset == "stock":          # no motor: charge sustaining only, and no motor or pack options
        ov = draw(st.fixed_dictionaries({}, optional=opt))
        ov["controller.mode"] = "cs"
    else:
        ov = draw(st.fixed_dictionaries({"controller.mode": st.sampled_from(modes)}, optional=dict(opt, **ELECTRIC)))
    return preset, ov


def _pack_should_be_valid(preset, ov):
    """The config's rule: the SOC taper lasts >= 1 s at the peak currents (thesis limits 600 / 300 A)."""
    if "battery.cells_parallel" not in ov and "battery.cell_capacity_ah" not in ov:
        return True
    base = phevsim.load_vehicle(preset).battery
    q_ah = ov.get("battery.cells_parallel", base.cells_parallel) * ov.get("battery.cell_capacity_ah", base.cell_capacity_ah)
    all_on = ov.get("advancements.all", preset != "original")
    eta = 0.99 if all_on else 1.0
    return (q_ah * C_PER_AH * eta * 0.03 / 600.0 >= 1.0) and (q_ah * C_PER_AH / eta * 0.03 / 300.0 >= 1.0)


def _ratings_should_be_valid(preset, ov):
    """The config's rule: with the motor's rating limit on, its continuous rating is below the peak."""
    base = phevsim.load_vehicle(preset, {k: v for k, v in ov.items() if k.startswith("advancements.")}).motor
    if not ov.get("motor.rating_limit", base.rating_limit):
        return True
    peak = ov.get("motor.peak_torque_nm", base.peak_torque_nm)
    return peak > 288.0 and ov.get("motor.max_power_kw", 115.0) >= 95.0


def load(preset, ov):
    """The vehicle, or reject the draw if the config refuses it for the documented reason."""
    try:
        veh = phevsim.load_vehicle(preset, ov)
        assert _ratings_should_be_valid(preset, ov), "a motor rated above its peak was accepted"
        return veh
    except InputError as e:
        if not _ratings_should_be_valid(preset, ov):
            assert "motor" in str(e) and "rating_limit" in str(e), str(e)
            assume(False)
        assert not _pack_should_be_valid(preset, ov), f"a valid draw was refused: {e}"
        assert "battery" in str(e) and "taper" in str(e), str(e)
        assume(False)


def run(veh, cycle, soc0, dt):
    # every step recorded: the per-step limits are checked at every step
    return phevsim.simulate(veh, cycle, dt_s=dt, output_dt_s=dt, soc0=soc0)


# ----------------------------------------------------------------------------------------- invariants
def _prev(a, first):
    """The value at the start of each recorded step (the previous row; row 0 is the initial state)."""
    return np.concatenate([[first], a[:-1]])


def check_finite(r):
    ts = r.timeseries
    bad = [c for c in ts.columns if not np.isfinite(ts[c].to_numpy(float)).all()]
    assert not bad, f"non-finite time-series columns: {bad}"
    for k, v in r.summary.items():
        if isinstance(v, float):
            assert math.isfinite(v), (k, v)


def check_audit(r):
    a = r.audit
    ref = a.road["required_pos_kwh"]
    assert abs(a.residual_kwh) < 1e-6 * max(1.0, ref), f"residual {a.residual_kwh:.3e} kWh"
    if ref > 0.01:
        assert abs(r.summary["audit_residual_pct"]) < 0.1
    assert r.summary["audit_residual_pct"] == pytest.approx(a.residual_pct)


def check_no_energy_from_nowhere(r):
    """The only sources are fuel and the pack's stored energy (test_invariants: empty pack). The limits are
    read at the step's start: with the motor's loss model at an empty pack (its no-load loss, which the pack
    cannot pay, generated by the motor from the wheels at the step's lowest expected speed, or the inverter
    idling off), one long step's speed change can leave a fraction of a joule unserved (0.6 J at dt 0.05 from
    rest); the bound is 3.6 J (1e-6 kWh) a run."""
    short = r.audit.sources_kwh["battery_limit_shortfall"]
    assert abs(short) < 1e-6, (f"battery limit shortfall {short:.3e} kWh over "
                               f"{r.summary['battery_limit_clipped_s']:.2f} s of clipped current")


def _loss_rows_with_fix(cfg):
    """Rows whose loss must be >= 0: all, except those whose original (bug-reproducing) accounting is on."""
    skip = set()
    for name, flag in (("transmission", cfg.transmission.reverse_flow_loss),
                       ("front_differential", cfg.front_differential.reverse_flow_loss),
                       ("reducer", cfg.reducer.reverse_flow_loss),
                       ("rear_differential", cfg.rear_differential.reverse_flow_loss),
                       ("inverter", cfg.inverter.loss_always_positive)):
        if not flag:
            skip.add(name)
    return skip


SURPLUS_TOL_KWH = 1e-6   # 3.6 J (the audit's floor, check_audit): what one direction of a row may give beyond what it takes (above)
STEP_BOUND_DT_S = 0.02   # up to this step the discretisation bounds below are SURPLUS_TOL_KWH


def step_bound_kwh(dt):
    """The bound on a run's discretisation error that vanishes as the step shrinks (an open converter's slip
    reversing within a step): SURPLUS_TOL_KWH up to STEP_BOUND_DT_S, growing with the square of the step above
    it (25x at 0.1 s). The error itself falls faster than that, about dt^3 from 0.1 to 0.05 s in the fuzz
    campaign's worst case (test_converter_slip_reversal_surplus_within_the_step_bound)."""
    return SURPLUS_TOL_KWH * max(1.0, (dt / STEP_BOUND_DT_S) ** 2)


def check_losses(r):
    cfg = r.vehicle
    all_on = all(cfg.advancement_on(n) for n in ADVANCEMENTS)
    skip = _loss_rows_with_fix(cfg)
    assert not (all_on and skip)
    a = r.audit.as_dict()
    for row in a["components"]:
        if row["component"] in skip:
            continue
        scale = abs(row["in_pos_kwh"]) + abs(row["in_neg_kwh"])
        assert row["loss_kwh"] >= -1e-9 * max(1.0, scale), row
        # each direction on its own: what comes out is at most what went in, to the round-off of a step's
        # mean speeds (the open converter's law holds at the step's end, its powers are booked at the mean;
        # a slip that reverses within a step books a few millijoules the wrong way, a surplus that vanishes
        # as the step shrinks, within step_bound_kwh: test_converter_slip_reversal_surplus_vanishes_with_the_step)
        for k, e_in, e_out in (("driving", row["in_pos_kwh"], row["out_pos_kwh"]),
                               ("backdriven", -row["out_neg_kwh"], -row["in_neg_kwh"])):
            assert e_out - e_in <= step_bound_kwh(r.dt_s) + 1e-9 * abs(e_in), (k, row)
    assert a["battery_internal_loss_kwh"] >= -1e-12
    # (the shift inertia exchange is not a loss: it is < 0 when the effective mass grows, e.g. the
    # clutch locking brings the idling engine's inertia into the chassis, docs/model.md)
    for k in ("aero_kwh", "rolling_kwh", "brake_front_kwh", "brake_rear_kwh", "accessories_kwh"):
        assert a["road"][k] >= -1e-12, (k, a["road"][k])


def check_bounds(r):
    ts, s = r.timeseries, r.summary
    soc = ts.soc.to_numpy()
    assert soc.min() >= 0.0 and soc.max() <= 1.0, f"SOC {soc.min():.6g} .. {soc.max():.6g}"
    assert (ts.speed_mps >= 0.0).all()
    assert ts.distance_m.iloc[0] == 0.0 and (np.diff(ts.distance_m) >= 0.0).all()
    assert ts.accel_pedal.between(0, 1).all() and ts.brake_pedal.between(0, 1).all()
    both = (ts.accel_pedal > 0) & (ts.brake_pedal > 0)
    assert not both.any(), f"both pedals at t = {ts.time_s[both].iloc[0]:.3f} s"
    assert s["pedal_overlap_steps"] == 0
    assert s["distance_km"] >= 0.0
    assert (ts.fuel_rate_gps >= 0).all()
    assert ((ts.gear == 0) | (ts.engine_on == 1)).all(), "in gear only with the engine on"


def _engine_start_speeds(r, spread=False):
    """(rows with the engine running, engine speed [rad/s] at each such step's start, recorded torque); with
    ``spread``, also how far each start speed may be from the one given: 0 with the clutch locked, else the
    change of the recorded speed from the row before, the engine running in both (a free rotor's record is its
    mean over the step)."""
    cfg = r.vehicle
    ts = r.timeseries
    on = ts.engine_on.to_numpy() == 1
    on[0] = False                                   # row 0: the initial state
    w_rec = ts.engine_speed_rpm.to_numpy() * RPM_TO_RADPS   # booked at the step's mean speed
    v = ts.speed_mps.to_numpy()
    v0 = _prev(v, 0.0)
    gear = ts.gear.to_numpy()
    ratio = np.where(gear > 0, np.asarray(cfg.transmission.ratios)[np.maximum(gear, 1) - 1], 0.0)
    k = cfg.front_differential.ratio / cfg.wheels.front_radius_m * ratio
    # locked clutch: the engine turns with the wheels (recorded at the mean speed, limited at the start
    # speed); slipping or neutral: it turns at the slip or idle speed, the same all the step
    locked = (gear > 0) & np.isclose(w_rec, 0.5 * (v0 + v) * k, rtol=1e-9, atol=1e-9)
    w0 = np.where(locked, v0 * k, w_rec)
    idx = np.flatnonzero(on)
    if spread:   # a free rotor's (converter, sync) recorded mean lies within about a step's change of its start
        change = np.where(locked | ~_prev(on, False), 0.0, np.abs(w_rec - _prev(w_rec, 0.0)))
        return idx, w0[idx], ts.engine_torque_nm.to_numpy()[idx], change[idx]
    return idx, w0[idx], ts.engine_torque_nm.to_numpy()[idx]


def check_engine(r):
    """Off: no torque, no fuel. On: at least idle speed, torque within [T_min, WOT(speed)] (fuel cut above
    the red line: no torque there); T_min is 0, or with engine braking above the fuel cut-off's resume
    speed minus the motoring torque and the alternator's load."""
    cfg, ts = r.vehicle, r.timeseries
    en = build(cfg).engine
    off = ts.engine_on.to_numpy() == 0
    assert (ts.engine_torque_nm.to_numpy()[off] == 0.0).all() and (ts.fuel_rate_gps.to_numpy()[off] == 0.0).all(), \
        "engine off but making torque or burning fuel"
    idx, w0, tq, spread = _engine_start_speeds(r, spread=True)
    if not len(idx):
        return
    t_at = ts.time_s.to_numpy()[idx]
    lo = w0 < en.idle_radps * (1 - 1e-12)
    assert not lo.any(), f"engine below idle: {w0[lo].min() / RPM_TO_RADPS:.1f} rpm at t = {t_at[lo][0]:.3f} s"
    t_min = np.zeros_like(w0)
    if cfg.engine.engine_braking:
        grid = en.w0 + en.dw * np.arange(len(en.motoring_nm))
        al = cfg.alternator
        t_alt = (min(cfg.accessories.load_w, al.rated_output_w) / al.efficiency / np.maximum(w0, 1e-9)
                 if cfg.accessories.supply == "alternator" else 0.0)
        # (the fuel cut-off is decided at the kernel's own start speed; the one inferred here from the record
        # can sit a round-off below the resume speed when the engine hovers on it)
        # (a free rotor's cut is decided at its own speed within the step, then a traction cut may lower the
        # speed it ends at: the recorded mean can lie up to a step's change below the speed that decided)
        t_min = np.where(w0 + spread >= en.resume_radps * (1.0 - 1e-6),
                         -np.interp(w0, grid, en.motoring_nm) - t_alt, 0.0)
    low = tq < t_min - 1e-6 * (1.0 + np.abs(t_min))   # (the limits read at the step's start speed, to round-off)
    assert not low.any(), f"engine torque {tq[low][0]:.3g} N m below its minimum {t_min[low][0]:.3g} N m"
    grid = en.w0 + en.dw * np.arange(len(en.wot_nm))
    t_wot = np.where(w0 > en.max_radps, 0.0, np.interp(w0, grid, en.wot_nm))
    over = tq > t_wot * (1 + 1e-6) + 1e-6
    assert not over.any(), (f"engine torque {tq[over][0]:.3f} N m above WOT {t_wot[over][0]:.3f} N m "
                            f"at t = {t_at[over][0]:.3f} s")


def check_engine_red_line(r):
    """The engine never turns faster than engine.max_speed_rpm while it runs."""
    idx, w0, _ = _engine_start_speeds(r)
    hi = w0 > r.vehicle.engine.max_speed_rpm * RPM_TO_RADPS * (1 + 1e-12)
    if hi.any():
        k = int(np.argmax(w0))
        row = r.timeseries.iloc[idx[k]]
        raise AssertionError(f"engine at {w0[k] / RPM_TO_RADPS:.1f} rpm, beyond its {r.vehicle.engine.max_speed_rpm:g} "
                             f"rpm red line, at t = {row.time_s:.3f} s in gear {row.gear} "
                             f"({hi.sum()} steps over)")


def check_motor(r):
    cfg = r.vehicle
    ts = r.timeseries
    tq = ts.motor_torque_nm.to_numpy()
    if not cfg.controller.motor_enabled:
        assert (tq == 0.0).all()
        return
    v0 = _prev(ts.speed_mps.to_numpy(), 0.0)
    w0 = v0 / cfg.wheels.rear_radius_m * cfg.reducer.ratio * cfg.rear_differential.ratio
    t_max = motor_mod.peak_torque_curve_nm(cfg.motor, w0 / RPM_TO_RADPS) * ts.motor_derate.to_numpy()
    over = np.abs(tq) > t_max * (1 + 1e-9) + 1e-9
    assert not over.any(), (f"motor torque {tq[over][0]:.3f} N m beyond its curve {t_max[over][0]:.3f} N m "
                            f"at t = {ts.time_s[over].iloc[0]:.3f} s")
    off = ts.motor_available.to_numpy() == 0
    assert (tq[off] == 0.0).all(), "torque from an unavailable motor"


def check_battery(r):
    cfg = r.vehicle
    ba = build(cfg).battery
    ts = r.timeseries
    soc0 = _prev(ts.soc.to_numpy(), r.soc0)        # the limits are those at the step's start SOC
    grid = np.arange(len(ba.ocv_v)) * ba.dsoc
    e = np.interp(soc0, grid, ba.ocv_v)
    r_dis, r_chg = np.interp(soc0, grid, ba.r_dis), np.interp(soc0, grid, ba.r_chg)
    i_dis = np.minimum(ba.i_dis_max * np.clip(soc0 / ba.taper, 0, 1), np.maximum((e - ba.v_min) / r_dis, 0.0))
    i_chg = np.minimum(ba.i_chg_max * np.clip((1 - soc0) / ba.taper, 0, 1), np.maximum((ba.v_max - e) / r_chg, 0.0))
    i = ts.battery_current_a.to_numpy()             # the boundary's sign: > 0 charging
    tol = 1e-9 * ba.i_dis_max
    bad = (i > i_chg + tol) | (-i > i_dis + tol)
    assert not bad.any(), (f"battery current {i[bad][0]:.3f} A outside [-{i_dis[bad][0]:.3f}, {i_chg[bad][0]:.3f}] A "
                           f"at t = {ts.time_s[bad].iloc[0]:.3f} s, SOC {soc0[bad][0]:.6f}")
    vb = ts.battery_voltage_v.to_numpy()[1:]
    assert (vb >= ba.v_min - 1e-6).all() and (vb <= ba.v_max + 1e-6).all(), (
        f"terminal voltage {vb.min():.3f} .. {vb.max():.3f} V outside {ba.v_min:g} .. {ba.v_max:g} V")


def check_cd_no_fuel(r):
    ts = r.timeseries
    cd = (ts["mode"] == 0) & (ts.sport_mode == 0)
    assert (ts.fuel_rate_gps[cd] == 0.0).all() and (ts.engine_on[cd] == 0).all(), "engine running in CD"
    if not ts.sport_mode.any():
        assert r.account("cd_fuel") == 0.0
        if r.vehicle.controller.mode == "cd":
            assert r.summary["fuel_kg"] == 0.0 and r.summary["engine_on_s"] == 0.0


CHECKS = [check_finite, check_audit, check_losses, check_bounds, check_engine, check_motor, check_battery,
          check_cd_no_fuel, check_no_energy_from_nowhere, check_engine_red_line]


def check_all(r):
    for c in CHECKS:
        c(r)


# ------------------------------------------------------------------------------------------- tests
ALL_CYCLES = ["505", "steps", "ramps", "hill8", "stop_and_go", "descent"]
edge_soc0s = st.one_of(st.floats(0.0, 0.04, **finite), st.floats(0.17, 0.23, **finite),
                       st.floats(0.96, 1.0, **finite), st.sampled_from([0.0, 1.0]))


# an open converter overrunning a fuel-cut engine that hovers on its resume speed (1099.9997 rpm inferred
# from the record against the kernel's 1100): the check's threshold once read the round-off as a fault
HOVER = {"controller.mode": "cs", "transmission.downshift_sync": False, "engine.engine_braking": True,
         "battery.rating_limit": False, "traction.pitch_gradient_deg_per_g": 0.0, "battery.cell_capacity_ah": 33.99683553333398,
         "chassis.frontal_area_m2": 1.8, "controller.cs_shift_torque_fill": False, "transmission.shift_map": "normal",
         "chassis.rolling_coefficient": 0.01141241329124543, "motor.use_loss_map": False, "accessories.load_w": 0.0,
         "motor.rating_limit": False, "traction.friction_coefficient": 0.3, "brakes.split_from_load": False,
         "motor.peak_duration_s": 0.5, "advancements.complete_model": False, "torque_converter.enabled": True,
         "chassis.drag_coefficient": 0.2, "battery.peak_duration_s": 0.5, "motor.peak_torque_nm": 124.98244413687912,
         "advancements.all": True, "transmission.sport_follows_pedal": False, "traction.enabled": False,
         "chassis.mass_kg": 1000.0, "battery.bus_resistance_ohm": 0.0, "trailer.enabled": False,
         "engine.torque_response_s": 0.6, "battery.cells_parallel": 1, "transmission.upshift_sync": False,
         "motor.max_power_kw": 120.0}


@_settings(100)
@example(veh=("thesis", HOVER), cycle="stop_and_go", soc0=0.9772507436954525, dt=0.005)
@given(veh=vehicles(), cycle=st.sampled_from(ALL_CYCLES[:5]), soc0=soc0s, dt=dts)
def test_random_vehicles_keep_the_invariants(veh, cycle, soc0, dt):
    note(f"cycle {cycle}, soc0 {soc0!r}, dt {dt}")
    r = run(load(*veh), make_cycle(cycle), soc0, dt)
    check_all(r)


@_settings(100)
@example(veh=("stock", {"controller.mode": "cs"}), segments=((1, 0.0, 0.0), (1, 12.0, 0.0), (1, 0.0, 0.0625)),
         soc0=0.0, dt=0.02)
@given(veh=vehicles(), segments=random_segments, soc0=soc0s, dt=dts)
def test_random_cycles_keep_the_invariants(veh, segments, soc0, dt):
    note(f"cycle {segments}, soc0 {soc0!r}, dt {dt}")
    r = run(load(*veh), make_cycle(segments), soc0, dt)
    check_all(r)


@_settings(60)
@example(veh=("thesis", {"battery.bus_resistance_ohm": 0.0, "motor.use_loss_map": True, "controller.mode": "auto",
                         "chassis.mass_kg": 2472.0}), cycle="descent", soc0=1.0, dt=0.005)
@given(veh=vehicles(presets=["thesis", "original"]), cycle=st.sampled_from(["descent", "hill8", "stop_and_go", "ramps"]),
       soc0=edge_soc0s, dt=dts)
def test_soc_edges_keep_the_invariants(veh, cycle, soc0, dt):
    """Near empty, at the CD -> CS switch and near full (regeneration into a full pack)."""
    note(f"cycle {cycle}, soc0 {soc0!r}, dt {dt}")
    r = run(load(*veh), make_cycle(cycle), soc0, dt)
    check_all(r)


@_settings(60)
@given(preset=st.sampled_from(PRESETS),
       ov=st.fixed_dictionaries({}, optional={"controller.mode": st.sampled_from(["auto", "cd", "cs"]),
                                              "controller.motor_enabled": st.booleans(),
                                              "accessories.supply": st.sampled_from(["dcdc", "alternator"]),
                                              "battery.cells_parallel": st.integers(1, 6),
                                              "battery.cell_capacity_ah": st.floats(1.0, 40.0, **finite),
                                              "chassis.mass_kg": st.floats(50.0, 30000.0, **finite)}))
def test_invalid_combinations_are_refused_with_an_input_error(preset, ov):
    """Drawn without regard to validity: a vehicle either loads or is refused with a one-line InputError
    (a motorless car or an alternator supply outside CS, a pack too small for its currents, a mass out of
    bounds), never with another exception."""
    try:
        cfg = phevsim.load_vehicle(preset, ov)
    except InputError as e:
        assert "\n" not in str(e) and str(e), repr(e)
        return
    assert cfg.controller.mode == "cs" or (cfg.controller.motor_enabled and cfg.accessories.supply == "dcdc")
    assert 100 < cfg.chassis.mass_kg < 20000
    assert _pack_should_be_valid(preset, ov)


# ---------------------------------------------------------------- findings (model bugs, now fixed)
# Each test below searches harder for an invariant the model once broke; its @example is the bug's
# minimal reproduction, so it is tried under every hypothesis profile.
any_cycle = st.one_of(st.sampled_from(ALL_CYCLES), random_segments)


@_settings(30)
@example(veh=("thesis", {"controller.mode": "cs"}), cycle="ramps", soc0=0.0, dt=0.005)
@example(veh=("thesis", {"controller.mode": "auto"}), cycle="descent", soc0=1.0, dt=0.005)
@example(veh=("thesis", {"controller.mode": "auto", "accessories.load_w": 0.0}), cycle="steps", soc0=1.192092896e-07,
         dt=0.05)   # found by a 1500-example search before the mean-speed estimate: 5.1e-9 kWh (now 3.4e-11)
@given(veh=vehicles(presets=["thesis", "original"]), cycle=any_cycle, soc0=edge_soc0s, dt=dts)
def test_no_energy_from_nowhere_at_the_pack_limits(veh, cycle, soc0, dt):
    note(f"cycle {cycle}, soc0 {soc0!r}, dt {dt}")
    check_no_energy_from_nowhere(run(load(*veh), make_cycle(cycle), soc0, dt))


@_settings(30)
@example(veh=("thesis", {"controller.mode": "cs"}), cycle="steps", soc0=0.9, dt=0.01)
@given(veh=vehicles(), cycle=any_cycle, soc0=soc0s, dt=dts)
def test_engine_stays_below_its_red_line(veh, cycle, soc0, dt):
    note(f"cycle {cycle}, soc0 {soc0!r}, dt {dt}")
    check_engine_red_line(run(load(*veh), make_cycle(cycle), soc0, dt))


def test_converter_slip_reversal_surplus_vanishes_with_the_step():
    """The open converter's torque is solved at the step's end speeds and its powers booked at the mean; where
    the slip reverses within a step (coasting to a stop, the car slowing faster than the free-revving engine)
    the backdriven direction books a little more out than in. A discretisation error, not a source: it falls
    faster than the step (about dt^2.5) and is gone at 5 ms, while the converter's loss stays the same."""
    cfg = load("stock", {"controller.mode": "cs"})
    cyc = make_cycle(((1, 0.0, 0.0), (1, 12.0, 0.0), (1, 0.0, 0.0625)))
    surplus_j, loss_j = [], []
    for dt in (0.04, 0.02, 0.01, 0.005):
        row = next(x for x in run(cfg, cyc, 0.0, dt).audit.as_dict()["components"] if x["component"] == "clutch")
        surplus_j.append((row["out_neg_kwh"] - row["in_neg_kwh"]) * 3.6e6)
        loss_j.append(row["loss_kwh"] * 3.6e6)
    msg = f"surplus J {surplus_j}, loss J {loss_j}"
    assert surplus_j[0] > 0.0, msg   # the reproduction still reverses its slip within a step
    assert all(b < 0.5 * a for a, b in zip(surplus_j, surplus_j[1:]) if a > 0.0), msg
    assert surplus_j[-1] <= 1e-3, msg
    assert max(loss_j) - min(loss_j) < 0.01 * max(loss_j), msg
    assert max(surplus_j) < SURPLUS_TOL_KWH * 3.6e6, msg


# the fuzz campaign's worst cases (make fuzz, 10 000 cases): an empty pack's shortfall, and the step-bounded
# converter surplus
FUZZ_EMPTY_PACK = (("original", {"controller.cs_shift_torque_fill": False, "accessories.load_w": 224.1166653544278,
                                 "chassis.rolling_coefficient": 0.016, "motor.peak_torque_nm": 375.0751903059988,
                                 "battery.rating_limit": False, "transmission.upshift_sync": True,
                                 "transmission.shift_map": "eco", "controller.mode": "cd",
                                 "torque_converter.enabled": True, "brakes.split_from_load": True,
                                 "transmission.downshift_sync": False, "transmission.sport_follows_pedal": True,
                                 "battery.peak_duration_s": 7.491079666628533, "advancements.complete_model": False,
                                 "advancements.all": False, "motor.use_loss_map": True,
                                 "chassis.mass_kg": 2999.87783617031, "battery.cells_parallel": 4}),
                   ((8, 0.06242030780219626, -0.047098918294481595), (4, 0.20549484299791895, 0.06242030780219626),
                    (8, 0.06242030780219626, -0.047098918294481595)), 1.192092896e-07)
FUZZ_SLIP_REVERSAL = (("stock", {"chassis.frontal_area_m2": 2.393983465523434, "torque_converter.enabled": True,
                                 "engine.torque_response_s": 0.5268092797880056,
                                 "chassis.drag_coefficient": 0.3573197329921356, "transmission.sport_follows_pedal": True,
                                 "chassis.rolling_coefficient": 0.012470239923924362,
                                 "advancements.complete_model": False, "transmission.shift_map": "eco",
                                 "accessories.load_w": 634.0791430243457, "transmission.upshift_sync": True,
                                 "engine.engine_braking": True, "controller.mode": "cs"}),
                      ((25, 0.0, 0.04723083211992894), (2, 26.527507534784647, 0.06804713851848644),
                       (2, 0.20739232337253008, 0.0), (14, 0.8909843026286917, 0.033893254087882546),
                       (7, 0.0, 0.0), (14, 0.8909843026286917, 0.033893254087882546)), 0.9830761335405469)
STEP_HALVINGS = (0.1, 0.05, 0.02)


def _vanishes(values_kwh, what):
    """Each value (at the steps of STEP_HALVINGS) within step_bound_kwh, falling at least 4x from 0.1 to
    0.05 s (faster than the bound's dt^2), and within the audit's floor at 0.02 s."""
    msg = f"{what} kWh at dt {STEP_HALVINGS}: {values_kwh}"
    assert values_kwh[0] > SURPLUS_TOL_KWH, msg   # (the reproduction still shows it at 0.1 s)
    assert values_kwh[1] < 0.25 * values_kwh[0], msg
    assert values_kwh[2] <= SURPLUS_TOL_KWH, msg
    assert all(v < step_bound_kwh(dt) for v, dt in zip(values_kwh, STEP_HALVINGS)), msg


@pytest.mark.parametrize("rolling", [0.016, 0.006])
def test_empty_pack_creeping_downhill_takes_nothing_from_nowhere(rolling):
    """The fuzz campaign's worst cases of an empty pack's shortfall (a 3-tonne car creeping at 0.3 m/s on
    grades, its loss-map motor at 7 rad/s, where a generating torque barely pays the motor's no-load loss):
    33 J and 160 J at dt 0.1 when the own-loss torque was found at the step's expected mean speed from the
    last acceleration, which its own braking then undercut. Found at the lowest speed the step is expected to
    reach, they are within the audit's floor at every step."""
    (preset, ov), cyc, soc0 = FUZZ_EMPTY_PACK
    cfg, c = load(preset, dict(ov, **{"chassis.rolling_coefficient": rolling})), make_cycle(cyc)
    for dt in STEP_HALVINGS:
        check_no_energy_from_nowhere(run(cfg, c, soc0, dt))


def test_converter_slip_reversal_surplus_within_the_step_bound():
    """The converter's backdriven surplus (test_converter_slip_reversal_surplus_vanishes_with_the_step) in the
    fuzz campaign's worst case: 1.5e-6 kWh at 0.1 s, 1.6e-7 at 0.05 s, none at 0.02 s."""
    (preset, ov), cyc, soc0 = FUZZ_SLIP_REVERSAL
    cfg, c = load(preset, ov), make_cycle(cyc)
    surplus = []
    for dt in STEP_HALVINGS:
        row = next(x for x in run(cfg, c, soc0, dt).audit.as_dict()["components"] if x["component"] == "clutch")
        surplus.append(max(row["out_neg_kwh"] - row["in_neg_kwh"], 0.0))
    _vanishes(surplus, "backdriven surplus")


def test_engine_braking_cut_decided_within_a_free_rotors_step():
    """The fuzz campaign's case of a fuel cut recorded below the resume speed: a converter's free rotor cut
    above it, its speed lowered within the step by the traction limit (mu 0.3); the recorded mean lies 0.12 rpm
    below the resume speed, within the step's change. check_engine accepts it, and still holds the floor of
    every row whose speed did not change so."""
    cfg = load("stock", {"traction.friction_coefficient": 0.3, "engine.torque_response_s": 0.548987156347732,
                         "torque_converter.enabled": True, "chassis.frontal_area_m2": 1.8,
                         "chassis.drag_coefficient": 0.4451594261600819, "advancements.all": True,
                         "transmission.upshift_sync": True, "trailer.enabled": True, "engine.engine_braking": True,
                         "chassis.rolling_coefficient": 0.01587943354898297, "transmission.downshift_sync": True,
                         "traction.enabled": True, "chassis.mass_kg": 1000.0, "accessories.load_w": 2717.547497788904,
                         "transmission.sport_follows_pedal": True, "advancements.complete_model": False,
                         "traction.pitch_gradient_deg_per_g": 0.7872671796024433, "transmission.shift_map": "sport",
                         "brakes.split_from_load": False, "controller.mode": "cs"})
    r = run(cfg, make_cycle("ramps"), 1.9210826241061294e-195, 0.02)
    check_engine(r)
    # the row itself: cut (no fuel, a braking torque) at a recorded mean just below the resume speed
    ts = r.timeseries
    resume = cfg.engine.fuel_cutoff_resume_rpm
    below = ts[(ts.engine_on == 1) & (ts.engine_speed_rpm < resume) & (ts.engine_torque_nm < 0.0)
               & (ts.engine_coupled == 0)]
    assert len(below) >= 1 and (resume - below.engine_speed_rpm).max() < 1.0, below
