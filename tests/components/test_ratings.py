"""Peak and continuous ratings (components/rating.py; ``motor.rating_limit`` and ``battery.rating_limit``,
off in every preset): the budget's law, the motor's and the pack's limits, and a vehicle driven with them
(the limit falls after the peak duration, never below the continuous rating, the books close, the
result does not depend on the step)."""
import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import phevsim
from phevsim.components import battery, motor, rating
from phevsim.errors import InputError
from phevsim.events.performance import run_performance
from phevsim.units import MPH_TO_MPS, RPM_TO_RADPS
from phevsim.vehicle.pack import build

finite = dict(allow_nan=False, allow_infinity=False)
PROPS = settings(max_examples=200, deadline=None)
RATED = {"motor.rating_limit": True, "battery.rating_limit": True}
MO = build(phevsim.load_vehicle("thesis", RATED)).motor
BA = build(phevsim.load_vehicle("thesis", RATED)).battery


def test_on_in_the_complete_model_off_in_the_reference_models():
    from phevsim.vehicle.config import preset_names
    assert {"thesis", "original", "stock", "pttr"} <= set(preset_names())
    for p in ("thesis", "original"):
        v = phevsim.load_vehicle(p)
        assert v.motor.rating_limit is False and v.battery.rating_limit is False
    v = phevsim.load_vehicle("pttr")
    assert v.motor.rating_limit is True and v.battery.rating_limit is True


@PROPS
@given(h=st.floats(0.0, 3.0, **finite), x=st.floats(0.0, 2.0, **finite), tau=st.floats(0.5, 500.0, **finite),
       dt1=st.floats(1e-4, 5.0, **finite), dt2=st.floats(1e-4, 5.0, **finite))
def test_the_step_is_exact_whatever_the_step_size(h, x, tau, dt1, dt2):
    one = rating.step(h, x, tau, dt1 + dt2)
    two = rating.step(rating.step(h, x, tau, dt1), x, tau, dt2)
    assert two == pytest.approx(one, rel=1e-9, abs=1e-12)
    lo, hi = min(h, x * x), max(h, x * x)          # it moves toward (x / x_cont)^2 and never past it
    assert lo - 1e-12 <= one <= hi + 1e-12


def test_the_documented_time_constants():   # docs/model.md, "Peak and continuous ratings"
    assert MO.rating_tau_s == pytest.approx(29.9, abs=0.05)
    assert BA.rating_tau_s == pytest.approx(39.2, abs=0.05)
    # above base speed the peak / continuous ratio is 115 / 95 kW: the time at peak from cold is 28.5 s
    r = MO.max_power_w / MO.cont_power_w
    t = -MO.rating_tau_s * math.log(1.0 - rating.KNEE / r ** 2)
    assert t == pytest.approx(28.5, abs=0.05)
    w = 6000 * RPM_TO_RADPS                      # well above base speed: both curves power-limited
    assert motor.max_torque(MO, w) / motor.continuous_torque(MO, w) == pytest.approx(r)


@pytest.mark.parametrize("t_p, ratio", [(30.0, 343.4 / 288.0), (10.0, 2.0), (1.0, 5.0)])
def test_the_limit_starts_to_fall_after_the_peak_duration(t_p, ratio):
    tau = rating.time_constant_s(t_p, ratio)
    assert rating.step(0.0, ratio, tau, t_p) == pytest.approx(rating.KNEE, rel=1e-12)
    assert rating.peak_share(rating.step(0.0, ratio, tau, 0.99 * t_p)) == 1.0
    assert rating.peak_share(rating.step(0.0, ratio, tau, 1.01 * t_p)) < 1.0


@PROPS
@given(h1=st.floats(0.0, 2.0, **finite), h2=st.floats(0.0, 2.0, **finite), cont=st.floats(1.0, 500.0, **finite),
       extra=st.floats(0.0, 500.0, **finite))
def test_the_limit_lies_between_continuous_and_peak_and_falls_with_the_state(h1, h2, cont, extra):
    peak = cont + extra
    lo, hi = min(h1, h2), max(h1, h2)
    l_lo, l_hi = rating.limit(lo, cont, peak), rating.limit(hi, cont, peak)
    assert cont - 1e-9 <= l_hi <= l_lo <= peak + 1e-9
    if lo <= rating.KNEE:
        assert l_lo == peak
    if hi >= 1.0:
        assert l_hi == pytest.approx(cont)


@PROPS
@given(w=st.floats(0.0, 1300.0, **finite), h=st.floats(0.0, 2.0, **finite))
def test_motor_available_torque_between_its_continuous_and_peak_curves(w, h):
    t_pk = motor.max_torque(MO, w)
    t_c = motor.continuous_torque(MO, w)
    assert 0.0 <= t_c <= t_pk + 1e-9
    assert t_c <= MO.cont_torque_nm + 1e-9 and t_c * w <= MO.cont_power_w + 1e-6
    t_av = motor.rating_factor(MO, w, h) * t_pk
    assert t_c - 1e-9 <= t_av <= t_pk + 1e-9
    off = build(phevsim.load_vehicle("thesis")).motor
    assert motor.rating_factor(off, w, h) == 1.0 and motor.rating_step(off, 0.0, w, 400.0, 1.0) == 0.0


@PROPS
@given(soc=st.floats(0.0, 1.0, **finite), h=st.floats(0.0, 2.0, **finite))
def test_pack_discharge_limit_between_continuous_and_peak(soc, h):
    i_peak, i_chg_peak = battery.current_limits(BA, soc, 0.0)
    i_h, i_chg = battery.current_limits(BA, soc, h)
    assert i_h <= i_peak + 1e-9 and i_chg == i_chg_peak           # charging is not derated
    assert i_h >= min(BA.i_dis_cont, i_peak) * min(1.0, soc / BA.taper) - 1e-9
    if h >= 1.0:
        assert i_h <= BA.i_dis_cont + 1e-9


def test_the_rules_are_checked_only_when_the_limit_is_on():
    phevsim.load_vehicle("thesis", {"motor.continuous_torque_nm": 400.0})   # accepted: the limit is off
    with pytest.raises(InputError, match="continuous_torque_nm .* must be below peak_torque_nm"):
        phevsim.load_vehicle("thesis", {"motor.rating_limit": True, "motor.continuous_torque_nm": 400.0})
    with pytest.raises(InputError, match="continuous_power_kw"):
        phevsim.load_vehicle("thesis", {"motor.rating_limit": True, "motor.continuous_power_kw": 120.0})
    with pytest.raises(InputError, match="continuous_discharge_current_a"):
        phevsim.load_vehicle("thesis", {"battery.rating_limit": True,
                                        "battery.continuous_discharge_current_a": 700.0})


def _closes(r):
    return abs(r.audit.residual_kwh) < 1e-6 * max(1.0, r.audit.road["required_pos_kwh"])


def _climb(grade=0.30, speed_mph=15.0, duration_s=100.0):
    t = np.arange(0.0, duration_s + 1.0, 1.0)
    v = np.minimum(t / 10.0, 1.0) * speed_mph * MPH_TO_MPS
    return phevsim.Cycle("climb", t, v, np.full_like(t, grade))


@functools.lru_cache(maxsize=None)
def _run_climb(rated: bool, dt: float = 0.01):
    ov = {"motor.rating_limit": True, "motor.peak_duration_s": 10.0} if rated else {}
    return phevsim.simulate(phevsim.load_vehicle("thesis", ov), _climb(), dt_s=dt, soc0=0.95)


def test_a_long_steep_climb_settles_on_the_continuous_torque():
    # a 30 % grade needs more than the motor's continuous 288 N m: on peak torque the car climbs at
    # 13.7 mph; once the 10 s budget is spent it is held to continuous and cannot climb
    off, on = _run_climb(False), _run_climb(True)
    late_off = off.timeseries[off.timeseries.time_s > 40]
    late_on = on.timeseries[on.timeseries.time_s > 40]
    w = late_on.motor_speed_rpm.to_numpy() * RPM_TO_RADPS
    t_cont = np.array([motor.continuous_torque(MO, x) for x in w])
    assert late_off.motor_torque_nm.min() > 1.05 * t_cont.max()      # the climb needs more than continuous
    assert late_off.speed_mph.iloc[-1] == pytest.approx(13.7, abs=0.05)       # docs/model.md: 13.7 mph
    assert late_off.motor_torque_nm.iloc[-1] == pytest.approx(332.5, abs=0.5)  # on 332 N m
    assert np.all(late_on.motor_torque_nm.to_numpy() <= t_cont * 1.001 + 0.5)
    assert late_on.motor_overload.iloc[-1] == pytest.approx(1.0, abs=0.01)
    assert on.summary["motor_rating_limited_s"] > 80.0 and off.summary["motor_rating_limited_s"] == 0.0
    assert off.summary["motor_derated_s"] == 0.0                        # not the thermal derate
    assert late_on.speed_mps.iloc[-1] < 0.2 * late_off.speed_mps.iloc[-1]
    assert _closes(on)


def test_the_climb_does_not_depend_on_the_step():
    a, b = _run_climb(True, 0.01), _run_climb(True, 0.005)
    assert b.summary["distance_km"] == pytest.approx(a.summary["distance_km"], rel=0.005)
    assert b.summary["motor_rating_limited_s"] == pytest.approx(a.summary["motor_rating_limited_s"], rel=0.02)


def test_a_four_second_budget_slows_the_motor_only_launch():   # docs/model.md quotes 12.8 s
    figs, _ = run_performance("thesis", "motor", {"motor.rating_limit": True, "motor.peak_duration_s": 4.0})
    assert figs["accel_0_60_mph_s"] == pytest.approx(12.79, abs=0.01)


def test_a_step_too_long_for_the_budget_is_refused():
    ov = {"battery.rating_limit": True, "battery.peak_duration_s": 0.2, "battery.continuous_discharge_current_a": 150.0}
    veh = phevsim.load_vehicle("thesis", ov)
    with pytest.raises(InputError, match=r"battery.peak_duration_s 0.2 s is too short for the 0.25 s time step"
                                         r".* shorten the time step .* to 0.0571 s"):
        phevsim.simulate(veh, "udds", dt_s=0.25)
    with pytest.raises(InputError, match="motor.peak_duration_s"):
        phevsim.simulate(phevsim.load_vehicle("thesis", {"motor.rating_limit": True, "motor.peak_duration_s": 0.05}),
                         "udds", dt_s=0.1)
    # a budget no allowed step can follow: only lengthening it helps, and the message says so
    with pytest.raises(InputError, match=r"lengthen it \(no allowed step is short enough: at least 0.0005 s\)"):
        phevsim.simulate(phevsim.load_vehicle("thesis", {"motor.rating_limit": True, "motor.peak_duration_s": 0.001}),
                         "udds")
    # the documented bounds of the shipped values: far above any allowed step
    assert rating.max_step_s(MO.rating_tau_s, 343.4 / 288.0) == pytest.approx(6.9, abs=0.05)
    assert rating.max_step_s(BA.rating_tau_s, 2.0) == pytest.approx(1.9, abs=0.05)


@PROPS
@given(tau=st.floats(0.05, 100.0, **finite), ratio=st.floats(1.01, 20.0, **finite), frac=st.floats(0.05, 1.0, **finite),
       c=st.floats(0.8, 1.0, **finite))
def test_within_the_step_bound_the_budget_settles_without_chatter(tau, ratio, frac, c):
    # the device driven at a share c of its limit (the controller keeps a reserve): from the knee the
    # state settles on its fixed point, at most once changing direction (one overshoot of a long first
    # step), never oscillating
    dt = frac * rating.max_step_s(tau, ratio)
    h, hs = rating.KNEE, []
    for _ in range(400):
        h = rating.step(h, c * rating.limit(h, 1.0, ratio), tau, dt)
        hs.append(h)
    d = np.diff(hs)
    d = d[np.abs(d) > 1e-12]
    assert np.count_nonzero(np.diff(np.sign(d))) <= 1
    # and the limit ends between continuous and peak, where c x limit is continuous-rated: c^2 x^2 = h
    if abs(hs[-1] - hs[-2]) < 1e-12:                  # settled: on its fixed point
        assert (c * rating.limit(hs[-1], 1.0, ratio)) ** 2 == pytest.approx(hs[-1], abs=1e-6)


def test_a_continuous_rating_far_below_the_peak_is_refused_not_a_traceback():
    phevsim.simulate(phevsim.load_vehicle("thesis", {"motor.continuous_torque_nm": 1e-6}), "505")   # limit off: runs
    with pytest.raises(InputError, match="at least 0.05 of it"):
        phevsim.load_vehicle("thesis", {"battery.rating_limit": True, "battery.continuous_discharge_current_a": 1e-200})
    with pytest.raises(InputError, match="at least 0.05 of it"):
        phevsim.load_vehicle("thesis", {"motor.rating_limit": True, "motor.continuous_torque_nm": 1.0})


def test_a_short_peak_duration_derates_the_launch_after_it():
    t_p = 3.0
    figs, res = run_performance("thesis", "motor", {"motor.rating_limit": True, "motor.peak_duration_s": t_p})
    base, _ = run_performance("thesis", "motor")
    df = res.timeseries
    start = figs["accel_0_60_start_s"]
    first = df.time_s[df.motor_overload > rating.KNEE].iloc[0]
    # the pedal takes 0.3 s to reach full travel and the torque is at peak after it
    assert start + t_p <= first <= start + t_p + 0.6
    assert figs["accel_0_60_mph_s"] > base["accel_0_60_mph_s"] + 0.5
    default, _ = run_performance("thesis", "motor", dict(RATED))   # the 30 s default: the launch is untouched
    assert default["accel_0_60_mph_s"] == pytest.approx(base["accel_0_60_mph_s"], abs=1e-9)


def test_the_pack_limit_holds_the_current_to_continuous():
    ov = {"battery.rating_limit": True, "battery.peak_duration_s": 2.0,
          "battery.continuous_discharge_current_a": 150.0}
    res = phevsim.simulate(phevsim.load_vehicle("thesis", ov), _climb(0.10, 40.0, 200.0), soc0=0.95)
    df = res.timeseries
    late = df[df.time_s > 100]
    assert late.battery_current_a.min() >= -150.0 * 1.01          # discharge is negative in the output
    assert df.battery_current_a.min() < -200.0                    # above continuous before the budget is spent
    assert late.battery_overload.max() <= 1.0 + 0.02
    assert res.summary["battery_rating_limited_s"] > 50.0
    assert res.summary["battery_limit_clipped_s"] < 1.0           # the controller asks within the limit
    assert _closes(res)
    assert math.isfinite(res.summary["electric_wh_per_km"])
