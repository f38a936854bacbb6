"""Torque converter with lock-up (components/torque_converter.py; off in every preset): the component's
laws, and a vehicle driven with it (the books close, the pump never below idle, torque multiplication
at launch, lock-up in the higher gears without chatter)."""
import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import phevsim
from phevsim.components import torque_converter as tcm
from phevsim.errors import InputError
from phevsim.events.performance import run_performance
from phevsim.units import RPM_TO_RADPS
from phevsim.vehicle.pack import build

finite = dict(allow_nan=False, allow_infinity=False)
# the stock car with its converter alone (no engine braking: the converter's own laws; the fuel cut has its test)
VEH = build(phevsim.load_vehicle("stock", {"advancements.complete_model": False, "torque_converter.enabled": True}))
CV, EN = VEH.torque_converter, VEH.engine
PROPS = settings(max_examples=200, deadline=None)


def test_on_in_the_complete_model_and_the_stock_car_off_in_the_reference_models():
    from phevsim.vehicle.config import preset_names
    assert {"thesis", "original", "stock", "pttr"} <= set(preset_names())
    for p in ("thesis", "original"):
        assert phevsim.load_vehicle(p).torque_converter.enabled is False
    for p in ("pttr", "stock"):
        assert phevsim.load_vehicle(p).torque_converter.enabled is True


def test_stall_torque_follows_the_capacity_factor():
    cfg = phevsim.load_vehicle("stock").torque_converter
    t_p, tr = tcm.pump_torque(CV, 2000 * RPM_TO_RADPS, 0.0)
    assert t_p == pytest.approx((2000 / cfg.k_factor_rpm_per_sqrt_nm[0]) ** 2)
    assert tr == pytest.approx(cfg.torque_ratio[0])


@PROPS
@given(w_t=st.floats(0.0, 600.0, **finite), w0=st.floats(0.0, 700.0, **finite), t_req=st.floats(0.0, 300.0, **finite),
       t_alt=st.floats(0.0, 20.0, **finite), dt=st.sampled_from([0.005, 0.01, 0.05]))
def test_solve_balances_the_engine_and_never_makes_energy(w_t, w0, t_req, t_alt, dt):
    from phevsim.components import engine
    w1, t_own, t_p, t_t = tcm.solve(CV, EN, w_t, w0, t_req, t_alt, dt)
    assert all(math.isfinite(x) for x in (w1, t_own, t_p, t_t))
    assert w1 >= EN.idle_radps - 1e-9
    w_mean = 0.5 * (max(w0, EN.idle_radps) + w1)   # the engine's limit holds at the step's mean speed
    assert 0.0 <= t_own <= max(engine.max_torque(EN, w_mean) - t_alt, 0.0) + 1e-6
    # loss >= 0 whichever way the torque goes: driving SR x TR <= 1, overrun T (w_p - w_t) with T < 0
    assert t_t * w_t <= t_p * w1 + 1e-9 * (abs(t_p * w1) + 1.0)
    g = np.linspace(0, 1, tcm.N_GRID)
    if w_t <= w1:
        assert t_p >= -1e-6 and t_t >= t_p - 1e-6               # torque ratio >= 1 (at SR 1: zero, to round-off)
        assert t_p == pytest.approx(np.interp(w_t / w1, g, CV.cap) * w1 ** 2, rel=1e-6, abs=1e-6)
    else:
        assert t_p <= 1e-6 and t_t == t_p                       # a coupling the other way, at the coast capacity
        assert -t_p == pytest.approx(CV.coast_factor * np.interp(w1 / w_t, g, CV.cap) * w_t ** 2, rel=1e-6, abs=1e-6)
    j_dt = EN.inertia_kgm2 / dt
    if w1 > EN.idle_radps + 1e-9 and w1 < EN.max_radps:
        # the pump's inertia: J (w1 - w0) / dt = T_engine - T_pump, at the bisection's tolerance (the law
        # is continuous: no torque at SR = 1 from either side)
        assert j_dt * (w1 - max(w0, EN.idle_radps)) == pytest.approx(t_own - t_p, abs=1e-6 * j_dt * EN.max_radps + 1e-6)
        assert t_own == pytest.approx(min(t_req, engine.max_torque(EN, w_mean) - t_alt), rel=1e-9, abs=1e-9)
    elif w1 <= EN.idle_radps + 1e-9 and t_own < max(engine.max_torque(EN, w_mean) - t_alt, 0.0) - 1e-9:
        assert j_dt * (w1 - max(w0, EN.idle_radps)) == pytest.approx(t_own - t_p, rel=1e-9, abs=1e-9)   # governor


def test_no_torque_at_coupling_and_none_back_on_a_power_on_downshift():
    w = 3000 * RPM_TO_RADPS
    assert tcm.pump_torque(CV, w, w) == (0.0, 1.0)
    assert tcm.pump_torque(CV, 0.9 * w, w)[0] < 0.0                      # overrun drags the pump
    assert tcm.pump_torque(CV, 0.9 * w, w, False) == (0.0, 1.0)          # ... unless under power
    w1, t_own, t_p, t_t = tcm.solve(CV, EN, w, 0.6 * w, 200.0, 0.0, 0.01, False)
    assert t_p == 0.0 and t_t == 0.0 and w1 > 0.6 * w and t_own > 0.0   # the engine flares on its own


def test_a_kick_down_never_brakes_the_car():
    """Full pedal through a downshift with the converter open: the drive force may dip, never go negative."""
    for vehicle in ("stock", "thesis"):
        ov = {"torque_converter.enabled": True}
        if vehicle == "thesis":
            ov["controller.mode"] = "cs"
        ts = phevsim.simulate(phevsim.load_vehicle(vehicle, ov), "us06", soc0=0.4).timeseries
        hard = ts.accel_pedal > 0.8
        assert (ts.front_force_n[hard] > -500.0).all(), ts.front_force_n[hard].min()


def test_after_a_downshift_the_turbine_drags_the_pump_up_over_several_steps():
    w_t = 2500 * RPM_TO_RADPS
    w, ws = 1500 * RPM_TO_RADPS, []
    for _ in range(40):
        w, t_own, t_p, t_t = tcm.solve(CV, EN, w_t, w, 0.0, 0.0, 0.01)
        ws.append(w)
        assert t_p <= 0.0 and t_own == 0.0
    assert ws[0] < 0.5 * (1500 + 2500) * RPM_TO_RADPS and ws[-1] > 0.95 * w_t and all(np.diff(ws) >= -1e-9)


def test_the_pump_spins_up_at_a_rate_its_inertia_allows():
    """From idle at a standstill with full torque asked, the pump takes about half a second to reach
    stall (not one step, as a quasi-static converter would)."""
    w, speeds = EN.idle_radps, []
    for _ in range(100):
        w, t_own, t_p, _ = tcm.solve(CV, EN, 0.0, w, 250.0, 0.0, 0.01)
        speeds.append(w)
    stall = speeds[-1]
    assert 1800 * RPM_TO_RADPS < stall < 2600 * RPM_TO_RADPS
    assert speeds[1] < EN.idle_radps + 0.2 * (stall - EN.idle_radps)
    assert speeds[20] < EN.idle_radps + 0.9 * (stall - EN.idle_radps)
    assert speeds[60] > EN.idle_radps + 0.9 * (stall - EN.idle_radps)


def test_lockup_rules():
    idle = EN.idle_radps
    w = 2000 * RPM_TO_RADPS
    assert not tcm.update_lockup(CV, False, 2, w, w, 0.2, idle)                 # below the lock-up gear
    assert tcm.update_lockup(CV, False, 3, w, w / 0.9, 0.2, idle)               # SR 0.9 >= 0.85
    assert not tcm.update_lockup(CV, False, 3, w, w / 0.9, 0.85, idle)          # pedal inside the band
    assert tcm.update_lockup(CV, True, 3, w, w / 0.9, 0.85, idle)               # ... which keeps it locked
    assert not tcm.update_lockup(CV, False, 3, w, w / 0.5, 0.2, idle)           # still slipping
    assert not tcm.update_lockup(CV, True, 3, w, w, 0.95, idle)                 # pedal past 0.9: opens
    assert not tcm.update_lockup(CV, True, 4, 1.05 * idle, idle, 0.2, idle)     # engine near idle: opens
    assert tcm.update_lockup(CV, True, 4, w, w, 0.2, idle)


@pytest.mark.parametrize("field, value, words", [
    ("torque_converter.torque_ratio", [2.0, 1.0], "same length"),
    ("torque_converter.speed_ratio", [0.0, 0.5, 0.4, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0], "increase from 0 to 1"),
    ("torque_converter.torque_ratio", [2.0, 1.82, 1.63, 1.43, 1.32, 1.3, 1.12, 1.05, 1.0, 1.0], "at most 1"),
    ("torque_converter.k_factor_rpm_per_sqrt_nm", [150, 140, 152, 158, 165, 180, 195, 225, 300, 2000], "must not fall"),
    ("torque_converter.lockup_pedal_band", 0.95, "could never lock"),
])
def test_bad_curves_are_one_line_errors(field, value, words):
    with pytest.raises(InputError, match=f"--set: torque_converter: .*{words}"):
        phevsim.load_vehicle("stock", {field: value})


@functools.lru_cache(maxsize=None)
def _run(vehicle, cycle, on):
    ov = {"torque_converter.enabled": on}
    if vehicle == "thesis":
        ov["controller.mode"] = "cs"
    return phevsim.simulate(phevsim.load_vehicle(vehicle, ov), cycle, soc0=0.4)


@pytest.mark.parametrize("vehicle, cycle", [("stock", "udds"), ("stock", "us06"), ("thesis", "udds")])
def test_driving_with_a_converter_keeps_the_books(vehicle, cycle):
    r = _run(vehicle, cycle, True)
    a = r.audit.as_dict()
    assert abs(a["audit_residual_pct"]) < 1e-6
    assert all(c["loss_kwh"] >= -1e-9 for c in a["components"])
    conv = [c for c in a["components"] if c["component"] == "clutch"][0]
    assert conv["loss_kwh"] > _run(vehicle, cycle, False).audit.as_dict()["components"][1]["loss_kwh"]
    ts = r.timeseries
    on = (ts.engine_on > 0) & (ts.gear > 0)
    cfg = r.vehicle
    ratio = np.asarray(cfg.transmission.ratios)[np.maximum(ts.gear.to_numpy(), 1) - 1]
    w_turbine = ts.speed_mps.to_numpy() / cfg.wheels.front_radius_m * cfg.front_differential.ratio * ratio
    w_engine = ts.engine_speed_rpm.to_numpy() * RPM_TO_RADPS
    assert (w_engine[on] >= cfg.engine.idle_speed_rpm * RPM_TO_RADPS * (1 - 1e-9)).all()
    assert ts.engine_speed_rpm.max() <= cfg.engine.max_speed_rpm + 1e-6
    locked = ts.converter_locked.to_numpy() == 1
    assert (ts.gear[locked] >= 3).all() and locked.mean() > 0.1
    coupled = locked & (ts.engine_coupled.to_numpy() == 1)   # (not while a downshift synchronises)
    assert np.allclose(w_engine[coupled], w_turbine[coupled], rtol=5e-3)   # (engine at the step's mean speed)
    assert (ts.engine_coupled.to_numpy()[~locked & on.to_numpy()] == 0).all()
    assert (_run(vehicle, cycle, False).timeseries.converter_locked == 0).all()
    # no chatter: once open, the lock-up clutch stays open at least lockup_min_open_s
    t = ts.time_s.to_numpy()
    d = np.diff(locked.astype(int))
    opened, closed = t[1:][d < 0], t[1:][d > 0]
    for tc in closed:
        before = opened[opened < tc]
        if len(before):
            assert tc - before[-1] >= cfg.torque_converter.lockup_min_open_s - 0.011
    assert r.summary["trace_miss_pct"] <= _run(vehicle, cycle, False).summary["trace_miss_pct"] + 1.5


def test_torque_multiplication_quickens_the_launch():
    for vehicle, mode in (("thesis", "hybrid"), ("stock", "engine")):
        off, _ = run_performance(vehicle, mode, {"torque_converter.enabled": False})
        on, r = run_performance(vehicle, mode, {"torque_converter.enabled": True})
        assert on["accel_0_60_mph_s"] < off["accel_0_60_mph_s"]
        assert on["braking_end_s"] is not None and on["pedal_overlap_steps"] == 0
        assert r.timeseries.engine_speed_rpm.max() <= 6700 + 1e-6


def test_converter_costs_fuel_in_town():
    """Slip and the load of the converter at idle in Drive: more fuel on UDDS than the launch clutch."""
    assert _run("stock", "udds", True).summary["fuel_l"] > _run("stock", "udds", False).summary["fuel_l"]


@PROPS
@given(w_t=st.floats(0.0, 600.0, **finite), w0=st.floats(0.0, 700.0, **finite), t_req=st.floats(0.0, 300.0, **finite),
       share=st.floats(0.0, 1.0, **finite), dt=st.sampled_from([0.005, 0.01, 0.05]))
def test_solve_within_cuts_the_request_to_fit_the_turbine_torque(w_t, w0, t_req, share, dt):
    """torque_converter.solve_within: the turbine torque within the bound whenever no request at all
    meets it; never a request above the driver's; the solution is a solve() one (the pump on its law)."""
    full = tcm.solve(CV, EN, w_t, w0, t_req, 0.0, dt)
    idle = tcm.solve(CV, EN, w_t, w0, 0.0, 0.0, dt)
    bound = idle[3] + share * (full[3] - idle[3]) if full[3] > idle[3] else full[3]
    w1, t_own, t_p, t_t = tcm.solve_within(CV, EN, w_t, w0, t_req, 0.0, dt, True, bound)
    assert t_t <= max(bound, idle[3]) + 1e-6 * (1.0 + abs(bound))
    assert t_own <= full[1] + 1e-9 and t_t <= full[3] + 1e-9
    j_dt = EN.inertia_kgm2 / dt
    if EN.idle_radps + 1e-9 < w1 < EN.max_radps:   # the rotor: J dw/dt = T_engine - T_pump
        assert j_dt * (w1 - max(w0, EN.idle_radps)) == pytest.approx(t_own - t_p, rel=1e-6, abs=1e-3)


def test_the_grip_limit_keeps_the_converter_rotor_books():
    """CHANGELOG.md, round 3 (the traction limit with an unlocked engine): the stock car's engine-only performance event with its converter
    and the grip at mu 0.5 ends at rest in 1st with the pump idling; the rotor's stored energy is exactly
    the idling rotor's (23.7 kJ when the converter's torques were scaled after the solve)."""
    over = {"torque_converter.enabled": True, "traction.enabled": True, "traction.friction_coefficient": 0.5}
    f, r = run_performance("stock", "engine", over)
    ts = r.timeseries
    assert ts.speed_mps.iloc[-1] == 0.0 and ts.gear.iloc[-1] == 1 and ts.converter_locked.iloc[-1] == 0
    idle_rotor_j = 0.5 * EN.inertia_kgm2 * EN.idle_radps ** 2
    a = r.audit.as_dict()
    assert a["stored_change_kwh"]["engine_rotor"] * 3.6e6 == pytest.approx(idle_rotor_j, abs=1e-3)   # J
    assert abs(a["audit_residual_pct"]) < 1e-8
    free, _ = run_performance("stock", "engine", {"torque_converter.enabled": True})
    assert f["accel_0_60_mph_s"] >= free["accel_0_60_mph_s"] - 1e-6   # the grip never makes it faster


@PROPS
@given(w_t=st.floats(0.0, 600.0, **finite), w0=st.floats(0.0, 700.0, **finite), t_req=st.floats(1.0, 300.0, **finite),
       dt=st.sampled_from([0.005, 0.01, 0.05]))
def test_solve_finds_the_root_an_independent_solver_finds(w_t, w0, t_req, dt):
    """solve's end speed is the root of the pump's balance g(w) that scipy's brentq finds on [idle, red line]
    (or idle, when g is already positive there), to 1e-9 of the speed: Newton's early stop loses nothing."""
    from scipy.optimize import brentq
    w0c = max(w0, EN.idle_radps)
    j_dt = EN.inertia_kgm2 / dt

    def g(w):
        return tcm._balance(CV, EN, w, w0c, w_t, t_req, 0.0, j_dt, True)[0]
    w1 = tcm.solve(CV, EN, w_t, w0, t_req, 0.0, dt)[0]
    lo, hi = EN.idle_radps, max(EN.max_radps, w0c)
    if g(lo) >= 0.0:
        assert w1 == EN.idle_radps
    elif g(hi) > 0.0:
        assert w1 == pytest.approx(brentq(g, lo, hi, xtol=1e-12, rtol=1e-14), rel=1e-9, abs=1e-9)
