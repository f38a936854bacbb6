"""Property tests of the component models (docs/spec.md, 4-10), called one by one through their kernel functions.

Every test asserts a physical invariant over many inputs (hypothesis) or a figure the specification gives (docs/spec.md);
the component functions are the numba-compiled ones the simulation loop calls.
"""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import phevsim
from phevsim.components import battery, brakes, chassis, dcdc, driver, engine, gearing, inverter, motor
from phevsim.components import transmission, wheels
from phevsim.units import J_PER_KWH, MPH_TO_MPS, RPM_TO_RADPS
from phevsim.vehicle.pack import build

PROPS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
FEW = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])

finite = dict(allow_nan=False, allow_infinity=False)


@pytest.fixture(scope="module")
def thesis_cfg():
    return phevsim.load_vehicle("thesis")


@pytest.fixture(scope="module")
def thesis(thesis_cfg):
    return build(thesis_cfg)


_THESIS_CFG = phevsim.load_vehicle("thesis")
_THESIS = build(_THESIS_CFG)
_ORIGINAL = build(phevsim.load_vehicle("original"))


# ------------------------------------------------------------------------------------------------ gearing
ratios = st.floats(0.2, 15.0, **finite)
effs = st.floats(0.5, 1.0, **finite)
torques = st.floats(-2000.0, 2000.0, **finite).filter(lambda t: abs(t) > 1e-6)
speeds_in = st.floats(1.0, 1500.0, **finite)


@PROPS
@given(ratio=ratios, eff=effs, t_in=torques, w_in=speeds_in)
def test_gear_stage_losses_never_negative(ratio, eff, t_in, w_in):
    """With reverse_flow_loss the stage removes energy both ways (docs/spec.md, 6)."""
    t_out = gearing.output_torque(ratio, eff, True, t_in)
    p_in = t_in * w_in                 # source side
    p_out = t_out * (w_in / ratio)     # wheel side
    tol = 1e-9 * abs(p_in)
    if t_in > 0:   # driving: source -> wheels
        assert p_out > 0
        assert p_in >= p_out - tol
        assert p_out == pytest.approx(eff * p_in, rel=1e-12)
    else:          # back-driven: wheels -> source; the wheel side gives more than the source receives
        assert p_out < 0
        assert abs(p_out) >= abs(p_in) - tol
        assert abs(p_in) == pytest.approx(eff * abs(p_out), rel=1e-12)
    assert p_in - p_out >= -tol  # loss >= 0 whichever way power flows


@PROPS
@given(ratio=ratios, eff=effs, t_in=torques, flag=st.booleans())
def test_gear_stage_input_torque_inverts_output_torque(ratio, eff, t_in, flag):
    t_out = gearing.output_torque(ratio, eff, flag, t_in)
    assert gearing.input_torque(ratio, eff, flag, t_out) == pytest.approx(t_in, rel=1e-12, abs=1e-12)
    t_back = gearing.input_torque(ratio, eff, flag, t_in)
    assert gearing.output_torque(ratio, eff, flag, t_back) == pytest.approx(t_in, rel=1e-12, abs=1e-12)


@PROPS
@given(ratio=ratios, eff=st.floats(0.5, 0.999, **finite), t_in=st.floats(-2000.0, -1e-3, **finite),
       w_in=speeds_in)
def test_gear_stage_original_bug_backdriven_efficiency_above_one(ratio, eff, t_in, w_in):
    """reverse_flow_loss False: ratio*eff*T both ways, so back-driven 'efficiency' is 1/eff > 1."""
    t_out = gearing.output_torque(ratio, eff, False, t_in)
    p_source = t_in * w_in
    p_wheel = t_out * w_in / ratio
    backdriven_eff = p_source / p_wheel  # share of the wheel-side energy that reaches the source
    assert backdriven_eff == pytest.approx(1.0 / eff, rel=1e-12)
    assert backdriven_eff > 1.0


def test_gear_stage_kernel_wrappers_match_the_rule(thesis):
    fd = thesis.front_differential
    assert gearing.stage_out(fd, 100.0) == pytest.approx(fd.ratio * fd.efficiency * 100.0)
    assert gearing.stage_out(fd, -100.0) == pytest.approx(-fd.ratio * 100.0 / fd.efficiency)
    assert gearing.stage_in(fd, gearing.stage_out(fd, -37.0)) == pytest.approx(-37.0)
    j = gearing.stage_inertia(fd, 0.3)
    assert j == pytest.approx(fd.inertia_out_kgm2 + fd.ratio ** 2 * (fd.inertia_in_kgm2 + 0.3))


def test_rear_driveline_ratio_and_efficiency_spec(thesis):
    """docs/spec.md, 7: reducer 2.474 x rear diff 2.77 = 6.853 at 94.1 %."""
    red, rd = thesis.reducer, thesis.rear_differential
    assert red.ratio * rd.ratio == pytest.approx(6.853, abs=0.002)
    assert red.efficiency * rd.efficiency == pytest.approx(0.941, abs=0.001)


# ------------------------------------------------------------------------------------------ transmission
TR = _THESIS.transmission
FD = _THESIS.front_differential
R_F = _THESIS.wheels.front_radius_m


def _w_out(v):
    """Transmission output speed for a vehicle speed, as the kernel computes it."""
    return v / R_F * FD.ratio


def _drive_schedule(tr, gear, v, pedal, steps, dt=0.25):
    """Call select_gear as the kernel does for constant pedal and speed; return the gear sequence."""
    t_in_gear = 5.0
    seq = [gear]
    for _ in range(steps):
        new = transmission.select_gear(tr, gear, t_in_gear, True, v, pedal, _w_out(v))
        t_in_gear = 0.0 if new != gear else t_in_gear + dt
        gear = new
        seq.append(gear)
    return seq


@PROPS
@given(v=st.floats(0.0, 60.0, **finite), pedal=st.floats(0.0, 1.0, **finite), g0=st.integers(0, 6))
def test_shift_schedule_does_not_chatter(v, pedal, g0):
    """Constant pedal and speed: the gear moves one way only, then settles (hysteresis)."""
    seq = _drive_schedule(TR, g0, v, pedal, steps=60)
    moving = [g for g in seq if g > 0]
    steps = np.diff(moving)
    assert not (np.any(steps > 0) and np.any(steps < 0)), f"up and down shifts at constant input: {seq}"
    assert len(set(seq[-20:])) == 1, f"gear does not settle: {seq}"
    assert all(1 <= g <= TR.n_gears for g in seq[1:])


@PROPS
@given(v=st.floats(0.5, 60.0, **finite), pedal=st.floats(0.0, 0.89, **finite), g0=st.integers(0, 6),
       frac=st.floats(0.0, 0.95, **finite))
def test_shift_schedule_hysteresis_small_speed_drop(v, pedal, g0, frac):
    """In a gear reached past its upshift speed, a speed drop smaller than the down-shift offset
    does not shift back down (the band between the up- and down-shift lines)."""
    g = _drive_schedule(TR, g0, v, pedal, steps=40)[-1]
    assume(g > 1 and v > transmission.upshift_speed(TR, g - 1, pedal))
    v2 = v - frac * TR.down_offset_mps
    assert set(_drive_schedule(TR, g, v2, pedal, steps=12)) == {g}


@PROPS
@given(v=st.floats(0.0, 60.0, **finite), pedal=st.floats(0.0, 1.0, **finite), g=st.integers(0, 6),
       t_in_gear=st.floats(0.0, 10.0, **finite))
def test_neutral_when_engine_off(v, pedal, g, t_in_gear):
    assert transmission.select_gear(TR, g, t_in_gear, False, v, pedal, _w_out(v)) == 0


def _tr(shift_map):
    return build(phevsim.load_vehicle("thesis", {"transmission.shift_map": shift_map})).transmission


@PROPS
@given(g=st.integers(1, 5), pedal=st.floats(0.0, 1.0, **finite))
def test_eco_shifts_up_earlier_and_sport_later(g, pedal):
    eco, normal, sport = (transmission.upshift_speed(_TRS[m], g, pedal) for m in ("eco", "normal", "sport"))
    assert eco < normal < sport or (pedal >= 1.0 and eco < normal <= sport)
    # sport mode shifts on the sport map whatever map is chosen for normal driving
    for m in ("eco", "normal", "sport"):
        assert transmission.upshift_speed(_TRS[m], g, pedal, True) == pytest.approx(
            transmission.upshift_speed(_TRS["sport"], g, pedal))


_TRS = {m: _tr(m) for m in ("eco", "normal", "sport")}


def test_shift_maps_on_the_stock_car():
    """docs/model.md, "Eco and sport shift-map pairs": the mpg of each map, and the launch unchanged."""
    from phevsim.events.performance import run_performance
    mpg = {}
    for m in ("normal", "eco", "sport"):
        r = phevsim.simulate(phevsim.load_vehicle("stock", {"transmission.shift_map": m}), "udds")
        mpg[m] = r.summary["fuel_mpg"]
        assert r.summary["trace_miss_pct"] < 0.05
        assert abs(r.audit.residual_kwh) < 1e-6 * r.audit.road["required_pos_kwh"]
    assert mpg == pytest.approx({"normal": 27.02, "eco": 27.58, "sport": 25.34}, abs=0.01)
    eco, _ = run_performance("thesis", "hybrid", {"transmission.shift_map": "eco"})
    base, _ = run_performance("thesis", "hybrid")
    assert eco["accel_0_60_mph_s"] == pytest.approx(base["accel_0_60_mph_s"], abs=1e-9)


def test_light_throttle_upshift_speeds_match_spec():
    """docs/spec.md, 6: light-throttle upshifts at about 12 / 20 / 28 / 37 / 45 mph."""
    spec = [12.0, 20.0, 28.0, 37.0, 45.0]
    for g, mph in enumerate(spec, start=1):
        assert transmission.upshift_speed(TR, g, 0.1) / MPH_TO_MPS == pytest.approx(mph, abs=1.5)
        below = transmission.schedule_gear(TR, (mph - 1.0) * MPH_TO_MPS, 0.1)
        above = transmission.schedule_gear(TR, (mph + 1.0) * MPH_TO_MPS, 0.1)
        assert (below, above) == (g, g + 1)


def test_full_pedal_upshifts_near_red_line():
    """docs/spec.md, 6: at full pedal each upshift happens near the 6500 rpm limit."""
    for g in range(1, TR.n_gears):
        v_up = transmission.upshift_speed(TR, g, 1.0)
        rpm = _w_out(v_up) * TR.ratios[g - 1] / RPM_TO_RADPS
        if v_up > transmission.upshift_speed(TR, g, 0.0) + 1e-9:  # not clamped to the light schedule
            assert rpm == pytest.approx(6500.0, rel=0.02)
        assert rpm <= 6700.0 + 1e-6
    # upshift speed rises with the pedal
    for g in range(1, TR.n_gears):
        vals = [transmission.upshift_speed(TR, g, p) for p in np.linspace(0, 1, 11)]
        assert np.all(np.diff(vals) >= -1e-12)


def test_downshift_three_to_five_mph_below_upshift():
    for g in range(2, TR.n_gears + 1):
        up = transmission.upshift_speed(TR, g - 1, 0.1)
        stay = transmission.select_gear(TR, g, 5.0, True, up - 2.9 * MPH_TO_MPS, 0.1, _w_out(up - 2.9 * MPH_TO_MPS))
        down = transmission.select_gear(TR, g, 5.0, True, up - 5.1 * MPH_TO_MPS, 0.1, _w_out(up - 5.1 * MPH_TO_MPS))
        assert stay == g
        assert down == g - 1


def test_min_gear_time_blocks_shifts():
    v = 40.0 * MPH_TO_MPS  # far above the 1-2 upshift
    assert transmission.select_gear(TR, 1, 0.0, True, v, 0.1, _w_out(v)) == 1
    assert transmission.select_gear(TR, 1, TR.min_gear_time_s + 0.01, True, v, 0.1, _w_out(v)) == 2


def _isolated_kickdown_tr(**kw):
    """Thesis transmission whose ordinary down-shifts never fire, so a down-shift is a kick-down."""
    cfg = _THESIS_CFG.transmission.model_copy(update={"downshift_offset_mph": 1000.0, **kw})
    return transmission.pack(cfg, FD.ratio, R_F)


@PROPS
@given(gear=st.integers(2, 6), mph=st.floats(5.0, 80.0, **finite), pedal=st.floats(0.0, 0.89, **finite))
def test_a_schedule_downshift_goes_straight_to_the_schedule_gear(gear, mph, pedal):
    v = mph * MPH_TO_MPS
    g = transmission.select_gear(TR, gear, 5.0, True, v, pedal, _w_out(v))
    if g < gear:   # below the kick-down pedal: a schedule downshift, as far as the schedule asks, no further
        assert g == 1 or v >= transmission.downshift_speed(TR, g - 1, pedal)
        assert v < transmission.downshift_speed(TR, g, pedal)


def test_kickdown_at_high_pedal():
    tr = _isolated_kickdown_tr()
    v = 40.0 * MPH_TO_MPS
    # at 40 mph the engine turns below the kick-down limit in 3rd and in 2nd, not in 1st: the kick-down
    # skips straight to 2nd, the lowest gear that keeps it below
    assert _w_out(v) * tr.ratios[1] < tr.kickdown_max_radps < _w_out(v) * tr.ratios[0]
    assert transmission.select_gear(tr, 4, 5.0, True, v, 0.95, _w_out(v)) == 2
    assert transmission.select_gear(tr, 4, 5.0, True, v, tr.kickdown_pedal, _w_out(v)) == 2
    assert transmission.select_gear(tr, 6, 5.0, True, v, tr.kickdown_pedal, _w_out(v)) == 2   # 6 -> 2 at once
    # below the kick-down pedal nothing happens
    assert transmission.select_gear(tr, 4, 5.0, True, v, tr.kickdown_pedal - 0.05, _w_out(v)) == 4
    # not within the minimum time in gear
    assert transmission.select_gear(tr, 4, 0.0, True, v, 0.95, _w_out(v)) == 4


def test_no_kickdown_that_would_overspeed_the_engine():
    tr = _isolated_kickdown_tr()
    v = 45.0 * MPH_TO_MPS
    assert _w_out(v) * tr.ratios[0] > tr.kickdown_max_radps
    assert transmission.select_gear(tr, 2, 5.0, True, v, 1.0, _w_out(v)) == 2


def test_full_pedal_at_cruise_downshifts_with_the_thesis_schedule():
    """With the shipped schedule a full-pedal request at cruise drops gears, within the engine's limit."""
    v = 40.0 * MPH_TO_MPS
    seq = _drive_schedule(TR, 5, v, 1.0, steps=40)
    assert seq[-1] < 5
    rpm = _w_out(v) * TR.ratios[seq[-1] - 1] / RPM_TO_RADPS
    assert rpm <= 6500.0


_CT = _THESIS.controller
_EN = _THESIS.engine


def _state_with_motor_force(f_motor_n):
    from phevsim.components import controller
    s = controller.initial_state(_CT, 0.5)
    s[controller.S_F_MOTOR_MAX] = f_motor_n
    return s


@PROPS
@given(v=st.floats(5.0, 45.0, **finite), pedal=st.floats(0.01, 1.0, **finite), g=st.integers(1, 5),
       f_motor=st.floats(0.0, 6000.0, **finite))
def test_pedal_in_gear_asks_for_the_same_wheel_force(v, pedal, g, f_motor):
    """controller.pedal_in_gear: the pedal in the next gear asks, by the CS demand law, for the force the
    present pedal asks for in the present gear (or is 1 when the next gear cannot give it)."""
    from phevsim.components import controller
    w_out = _w_out(v)
    s = _state_with_motor_force(f_motor)
    p_new = controller.pedal_in_gear(_CT, TR, FD, _EN, R_F, s, pedal, g, g + 1, w_out)
    assert 0.0 < p_new <= 1.0

    def available(gear):
        w_e = max(w_out * TR.ratios[gear - 1], _EN.idle_radps)
        return f_motor + controller.engine_wheel_force(TR, FD, R_F, gear, engine.max_torque(_EN, w_e))

    asked = pedal ** _CT.pedal_exponent * available(g)
    if p_new < 1.0:
        assert p_new ** _CT.pedal_exponent * available(g + 1) == pytest.approx(asked, rel=1e-9)
    else:
        assert available(g + 1) <= asked * (1 + 1e-12)
    assert controller.pedal_in_gear(_CT, TR, FD, _EN, R_F, s, 0.0, g, g + 1, w_out) == 0.0


@PROPS
@given(v=st.floats(3.0, 45.0, **finite), pedal=st.floats(0.0, 1.0, **finite), p_new=st.floats(0.0, 1.0, **finite),
       g=st.integers(1, 5))
def test_an_upshift_the_guard_keeps_is_not_undone(v, pedal, p_new, g):
    """transmission.keeps_upshift: when it lets a schedule upshift through, the schedule neither shifts
    back down nor kicks down at the pedal the new gear needs; over-speed upshifts always pass."""
    w_out = _w_out(v)
    new = transmission.select_gear(TR, g, 5.0, True, v, pedal, w_out)
    assume(new == g + 1)
    kept = transmission.keeps_upshift(TR, g, new, v, p_new, w_out)
    if transmission.over_speed(TR, g, v):
        assert kept
    elif kept:
        assert transmission.select_gear(TR, new, 5.0, True, v, p_new, w_out) >= new
    # at the same pedal (a driver who needs no more pedal in the new gear) the guard never objects
    assert transmission.keeps_upshift(TR, g, new, v, pedal, w_out) or pedal >= TR.kickdown_pedal


def test_the_guard_holds_an_upshift_the_schedule_would_undo():
    tr_off = build(phevsim.load_vehicle("thesis", {"transmission.anti_hunting": False})).transmission
    v = 45.0 * MPH_TO_MPS
    w_out = _w_out(v)
    assert transmission.select_gear(TR, 4, 5.0, True, v, 0.28, w_out) == 5
    # if in 5th the driver needs 0.52, the 5 -> 4 downshift line at 0.52 (about 48 mph) lies above 45 mph
    assert transmission.downshift_speed(TR, 4, 0.52) > v
    assert transmission.select_gear(TR, 5, 5.0, True, v, 0.52, w_out) == 4
    assert not transmission.keeps_upshift(TR, 4, 5, v, 0.52, w_out)
    assert transmission.keeps_upshift(tr_off, 4, 5, v, 0.52, w_out)
    # at 0.45 the downshift line is at about 39 mph: the upshift is kept
    assert transmission.keeps_upshift(TR, 4, 5, v, 0.45, w_out)


@PROPS
@given(v=st.floats(0.0, 60.0, **finite), pedal=st.floats(0.0, 1.0, **finite), g=st.integers(1, 5))
def test_the_downshift_line_lies_below_the_upshift_line_in_speed_and_pedal(v, pedal, g):
    """The schedule's hysteresis: at any pedal the downshift line is at least ``downshift_offset_mph``
    below the upshift line, and at light pedal exactly that far (docs/spec.md, 6: 3-5 mph); above it the
    downshift line is the upshift line of ``downshift_pedal_offset`` less pedal."""
    up = transmission.upshift_speed(TR, g, pedal)
    down = transmission.downshift_speed(TR, g, pedal)
    assert down <= up - TR.down_offset_mps + 1e-12
    assert down == pytest.approx(transmission.upshift_speed(TR, g, pedal - TR.down_pedal_offset)
                                 - TR.down_offset_mps)
    if pedal <= TR.light_pedal:
        assert up - down == pytest.approx(TR.down_offset_mps)


@PROPS
@given(p1=st.floats(0.0, 1.0, **finite), p2=st.floats(0.0, 1.0, **finite))
def test_shift_cut_rises_with_pedal_between_its_light_and_full_values(p1, p2):
    lo, hi = TR.shift_torque_cut_light, TR.shift_torque_cut
    c1, c2 = transmission.shift_cut(TR, p1), transmission.shift_cut(TR, p2)
    assert min(lo, hi) <= c1 <= max(lo, hi)
    if p1 <= p2:
        assert c1 <= c2 + 1e-12
    assert transmission.shift_cut(TR, TR.light_pedal) == pytest.approx(lo)
    assert transmission.shift_cut(TR, 1.0) == pytest.approx(hi)
    assert transmission.shift_torque_factor(TR, 0.1, True, c1) == pytest.approx(1.0 - c1)
    assert transmission.shift_torque_factor(TR, TR.shift_time_s + 0.01, True, c1) == 1.0


@PROPS
@given(j=st.floats(0.0, 2.0, **finite), g=st.integers(1, 6))
def test_output_inertia_engine_only_in_gear(j, g):
    assert transmission.output_inertia(TR, 0, j) == TR.inertia_out_kgm2
    assert transmission.output_inertia(TR, 0, j) == transmission.output_inertia(TR, 0, 0.0)
    r = TR.ratios[g - 1]
    assert transmission.output_inertia(TR, g, j) == pytest.approx(
        TR.inertia_out_kgm2 + r * r * (TR.inertia_in_kgm2 + j))
    assert transmission.output_inertia(TR, g, j + 0.1) > transmission.output_inertia(TR, g, j)


@PROPS
@given(t=torques, g=st.integers(1, 6), w=speeds_in)
def test_transmission_torque_and_losses(t, g, w):
    assert transmission.output_torque(TR, 0, t) == 0.0
    assert transmission.input_torque(TR, 0, t) == 0.0
    t_out = transmission.output_torque(TR, g, t)
    assert transmission.input_torque(TR, g, t_out) == pytest.approx(t)
    r = transmission.ratio(TR, g)
    assert t * w - t_out * w / r >= -1e-9 * abs(t * w)
    assert transmission.ratio(TR, 0) == 0.0


def test_transmission_ratios_spec():
    assert list(TR.ratios) == pytest.approx([4.58, 2.96, 1.91, 1.45, 1.00, 0.75])
    assert TR.efficiency == pytest.approx(0.945)


# ------------------------------------------------------------------------------------------------ engine
EN = _THESIS.engine


def _grid_efficiency(en):
    best = 0.0
    for w in np.linspace(1000 * RPM_TO_RADPS, 6500 * RPM_TO_RADPS, 56):
        tmax = engine.max_torque(en, w)
        for t in np.linspace(5.0, tmax, 40):
            m = engine.fuel_rate(en, w, t)
            best = max(best, t * w / (m * en.lhv_j_per_kg))
    return best


def test_peak_brake_efficiency_realistic():
    assert 0.35 <= _grid_efficiency(EN) <= 0.37


def test_idle_fuel_flow_plausible(thesis_cfg):
    mdot = engine.fuel_rate(EN, EN.idle_radps, 0.0)
    l_per_h = mdot * 3600.0 / thesis_cfg.engine.fuel.density_kg_per_l
    assert 0.5 <= l_per_h <= 1.6, l_per_h
    assert EN.idle_radps / RPM_TO_RADPS == pytest.approx(750.0, abs=50)


@PROPS
@given(w=st.floats(750 * RPM_TO_RADPS, 6600 * RPM_TO_RADPS, **finite), a=st.floats(0.0, 1.0, **finite),
       b=st.floats(0.0, 1.0, **finite))
def test_fuel_flow_increases_with_torque(w, a, b):
    tmax = engine.max_torque(EN, w)
    t1, t2 = sorted((a * tmax, b * tmax))
    assume(t2 - t1 > 0.5)
    assert engine.fuel_rate(EN, w, t2) > engine.fuel_rate(EN, w, t1)


@PROPS
@given(w=st.floats(750 * RPM_TO_RADPS, 6700 * RPM_TO_RADPS, **finite), t=st.floats(-100.0, 240.0, **finite))
def test_fuel_flow_positive_wherever_the_engine_runs(w, t):
    m = engine.fuel_rate(EN, w, min(t, engine.max_torque(EN, w)))
    assert math.isfinite(m) and m > 0.0
    # a brake torque below zero (closed throttle) burns the zero-torque flow, not less; with engine
    # braking (the driveline turns the engine) the fuel is cut
    assert engine.fuel_rate(EN, w, -abs(t) - 1e-6) == pytest.approx(engine.fuel_rate(EN, w, 0.0))
    assert engine.fuel_rate(EN._replace(engine_braking=True), w, -abs(t) - 1e-6) == 0.0


@PROPS
@given(rpm=st.floats(300.0, 6700.0, **finite), resume=st.floats(800.0, 3000.0, **finite))
def test_engine_braking_torque(rpm, resume):
    """Closed-throttle torque: 0 without engine braking or below the fuel cut-off's resume speed; above it
    minus the motoring torque (friction + closed-throttle pumping), which grows with speed."""
    w = rpm * RPM_TO_RADPS
    assert engine.min_torque(EN, w) == 0.0
    eb = EN._replace(engine_braking=True, resume_radps=resume * RPM_TO_RADPS)
    t = engine.min_torque(eb, w)
    if rpm < resume:
        assert t == 0.0
    else:
        assert -70.0 < t < -15.0   # a 2.4 L engine: about 27 N m at 1100 rpm to 60 N m at 6600 rpm
        assert engine.min_torque(eb, w * 1.05) <= t + 1e-9 or w * 1.05 > eb.max_radps


def test_engine_braking_motoring_torque_is_friction_plus_pumping(thesis_cfg):
    cfg = thesis_cfg.engine
    k = 1e5 * cfg.displacement_l * 1e-3 / (4 * math.pi)
    n = 2.0   # krpm
    fmep = cfg.fmep_bar[0] + cfg.fmep_bar[1] * n + cfg.fmep_bar[2] * n * n
    assert float(engine.motoring_torque_nm(cfg, 2000.0)) == pytest.approx((fmep + cfg.pmep_bar) * k)
    # the figures docs/model.md quotes: about 27 N m at the 1100 rpm resume speed, 60 N m at 6600 rpm
    assert float(engine.motoring_torque_nm(cfg, 1100.0)) == pytest.approx(27.2, abs=0.1)
    assert float(engine.motoring_torque_nm(cfg, 6600.0)) == pytest.approx(59.9, abs=0.1)
    assert cfg.engine_braking is False and cfg.fuel_cutoff_resume_rpm == 1100.0


def test_fuel_map_model_matches_kernel(thesis_cfg):
    """The packed table the kernel interpolates is the documented model."""
    for rpm, t in [(1000, 50), (2000, 120), (3000, 180), (4500, 200)]:
        ref = float(engine.fuel_map_model(thesis_cfg.engine, rpm, t))
        assert engine.fuel_rate(EN, rpm * RPM_TO_RADPS, t) == pytest.approx(ref, rel=0.01)


def test_wot_curve_spec():
    """docs/spec.md, 6: about 165 N m at 1000 rpm, about 230 at 4900, about 185 at 6700; about 130 kW."""
    assert engine.max_torque(EN, 1000 * RPM_TO_RADPS) == pytest.approx(165, rel=0.05)
    assert engine.max_torque(EN, 4900 * RPM_TO_RADPS) == pytest.approx(230, rel=0.05)
    assert engine.max_torque(EN, 6690 * RPM_TO_RADPS) == pytest.approx(185, rel=0.05)
    w = np.linspace(EN.idle_radps, EN.max_radps * 0.999, 400)
    p = max(engine.max_torque(EN, x) * x for x in w)
    assert p / 1e3 == pytest.approx(130, rel=0.05)
    assert engine.max_torque(EN, EN.max_radps * 1.01) == 0.0


@PROPS
@given(p_mech=st.floats(-2e5, 2e5, **finite), p_fuel=st.floats(-1e3, 5e5, **finite))
def test_engine_efficiency_bounded(p_mech, p_fuel):
    e = engine.efficiency(EN, p_mech, p_fuel)
    assert 0.0 <= e <= 1.0
    if p_fuel > 0 and 0 <= p_mech <= p_fuel:
        assert e == pytest.approx(p_mech / p_fuel)


def test_engine_efficiency_original_goes_negative():
    en = _ORIGINAL.engine
    assert not en.efficiency_bound
    assert engine.efficiency(en, -1000.0, 5000.0) < 0.0
    assert engine.efficiency(EN, -1000.0, 5000.0) == 0.0


# ------------------------------------------------------------------------------------------------- motor
MO = _THESIS.motor
motor_w = st.floats(0.0, 12000 * RPM_TO_RADPS, **finite)


@PROPS
@given(a=motor_w, b=motor_w)
def test_motor_peak_torque_non_increasing(a, b):
    w1, w2 = sorted((a, b))
    assert motor.max_torque(MO, w2) <= motor.max_torque(MO, w1) + 1e-9


@PROPS
@given(w=st.floats(1.0, 13000 * RPM_TO_RADPS, **finite))
def test_motor_peak_torque_within_power_limit(w):
    t = motor.max_torque(MO, w)
    assert 0.0 <= t <= MO.peak_torque_nm
    assert t * w <= MO.max_power_w * (1 + 1e-9)


@PROPS
@given(vehicle=st.sampled_from(["pttr", "thesis"]), w=st.floats(1.0, 12000 * RPM_TO_RADPS, **finite),
       share=st.floats(0.0, 1.2, **finite), sign=st.sampled_from([1.0, -1.0]))
def test_the_torque_at_a_power_limit_is_the_largest_within_it(vehicle, w, share, sign):
    """controller._torque_at_power (regula falsi where the bus power rises with the torque: motoring, and
    generating below the loss model's generating peak): the torque's bus power is within p_max and 2e-6 N m
    more would not be; 0 when even no torque stays within (motoring: the loss model's no-load loss)."""
    from phevsim.components import controller
    veh = build(phevsim.load_vehicle(vehicle))
    mo, inv = veh.motor, veh.inverter
    t_hi = motor.max_torque(mo, w)
    if sign < 0.0:
        assume(mo.use_loss_map)
        t_hi = motor.generating_peak_torque(mo, w, t_hi)
    p_top = controller._bus_power(mo, inv, w, t_hi, sign)
    p_max = share * p_top
    assume(p_top > p_max)
    t = controller._torque_at_power(mo, inv, w, t_hi, p_top, p_max, sign)
    assert 0.0 <= t < t_hi
    if controller._bus_power(mo, inv, w, 0.0, sign) > p_max:
        assert t == 0.0
    else:
        assert controller._bus_power(mo, inv, w, t, sign) <= p_max
        assert controller._bus_power(mo, inv, w, t + 2e-6, sign) > p_max


def test_motor_torque_curve_shape(thesis_cfg):
    c = thesis_cfg.motor
    assert motor.max_torque(MO, 0.0) == pytest.approx(c.peak_torque_nm)
    assert motor.max_torque(MO, 0.5 * MO.base_radps) == pytest.approx(c.peak_torque_nm)
    assert motor.max_torque(MO, MO.max_radps * 1.001) == 0.0
    ref = motor.peak_torque_curve_nm(c, [500, 2000, 4000, 8000, 11000])
    got = [motor.max_torque(MO, r * RPM_TO_RADPS) for r in (500, 2000, 4000, 8000, 11000)]
    assert got == pytest.approx(list(ref), rel=1e-9)


@PROPS
@given(scale=st.floats(0.31, 1.0, **finite))
def test_motor_efficiency_map_bounds(scale, thesis_cfg):
    cfg = thesis_cfg.motor.model_copy(update={"efficiency_scale": scale})
    mo = motor.pack(cfg)
    assert np.all(mo.eff > 0.0)
    assert np.all(mo.eff <= scale + 1e-12)
    assert mo.eff.max() > 0.8 * scale  # a real map, not the floor


def test_motor_efficiency_map_shipped_bounds(thesis_cfg):
    for veh in (_THESIS, _ORIGINAL):
        assert np.all(veh.motor.eff > 0.0)
    assert _THESIS.motor.eff.max() <= thesis_cfg.motor.efficiency_scale + 1e-12
    assert thesis_cfg.motor.efficiency_scale < 1.0  # the thesis scaled the map down (docs/spec.md, 7)
    assert _ORIGINAL.motor.eff.max() <= 1.0


@PROPS
@given(w=motor_w, t=st.floats(-400.0, 400.0, **finite), which=st.sampled_from(["thesis", "original", "lossmap"]))
def test_motor_losses_always_positive(w, t, which):
    mo = {"thesis": MO, "original": _ORIGINAL.motor, "lossmap": MO._replace(use_loss_map=True)}[which]
    t = max(min(t, motor.max_torque(mo, w)), -motor.max_torque(mo, w))
    p_mech = t * w
    p_elec = motor.electrical_power(mo, w, t)
    assert math.isfinite(p_elec)
    assert p_elec >= p_mech - 1e-9 * abs(p_mech)   # loss = p_elec - p_mech >= 0
    if p_mech > 0:
        assert p_elec >= p_mech
    elif p_mech < 0 and not mo.use_loss_map:
        assert p_elec <= 0.0
        assert abs(p_elec) <= abs(p_mech)


def test_motor_speed_at_60_mph_kinematics(thesis):
    """docs/spec.md, 7: 5439 rpm at 60 mph (90.7 rpm per mph) through the rear driveline."""
    v = 60 * MPH_TO_MPS
    w = v / thesis.wheels.rear_radius_m * thesis.reducer.ratio * thesis.rear_differential.ratio
    assert w / RPM_TO_RADPS == pytest.approx(5439, rel=0.02)


def test_the_loss_map_draws_current_at_stall_and_drives_udds():
    """docs/model.md, motor: the loss map represents stall; UDDS 247.3 / 193.0 / 190.9 Wh/km."""
    lm = MO._replace(use_loss_map=True)
    assert motor.electrical_power(lm, 0.0, 100.0) > 0.0          # torque at rest costs current
    assert motor.electrical_power(MO, 0.0, 100.0) == 0.0         # the efficiency map cannot show it
    wh = {}
    for name, ov in (("shipped", {}), ("loss_map", {"motor.use_loss_map": True}),
                     ("unscaled", {"motor.efficiency_scale": 1.0})):
        r = phevsim.simulate(phevsim.load_vehicle("thesis", ov), "udds")
        wh[name] = r.summary["electric_wh_per_km"]
        assert abs(r.audit.residual_kwh) < 1e-6 * r.audit.road["required_pos_kwh"]
    assert wh == pytest.approx({"shipped": 247.3, "loss_map": 193.0, "unscaled": 190.9}, abs=0.05)


# ---------------------------------------------------------------------------------------------- inverter


@PROPS
@given(eff=st.floats(0.31, 1.0, **finite), p_ac=st.floats(-2e5, 2e5, **finite))
def test_inverter_losses_always_positive(eff, p_ac):
    inv = inverter.Inverter(eff, True)
    p_dc = inverter.dc_power(inv, p_ac)
    assert p_dc - p_ac >= -1e-9 * abs(p_ac)
    assert abs(p_dc - p_ac) == pytest.approx(abs(p_ac) * (1 / eff - 1) if p_ac >= 0 else abs(p_ac) * (1 - eff),
                                             rel=1e-9, abs=1e-9)


@PROPS
@given(eff=st.floats(0.31, 0.999, **finite), p_ac=st.floats(-2e5, -1.0, **finite))
def test_inverter_original_accounting_regen_above_ac(eff, p_ac):
    inv = inverter.Inverter(eff, False)
    p_dc = inverter.dc_power(inv, p_ac)
    assert abs(p_dc) > abs(p_ac)           # more DC power back than the motor delivered
    assert p_dc - p_ac < 0.0               # i.e. a negative loss


def test_inverter_presets():
    assert _THESIS.inverter.efficiency == pytest.approx(0.92) and _THESIS.inverter.loss_always_positive
    assert _ORIGINAL.inverter.efficiency == pytest.approx(0.97) and not _ORIGINAL.inverter.loss_always_positive


# ----------------------------------------------------------------------------------------------- battery
BA = _THESIS.battery
socs = st.floats(0.0, 1.0, **finite)


BA_WIRED = build(phevsim.load_vehicle("thesis", {"battery.bus_resistance_ohm": 0.05})).battery


@PROPS
@given(soc=st.floats(0.04, 0.96, **finite), p=st.floats(-1.2e5, 1.6e5, allow_subnormal=False, **finite),
       wired=st.booleans())
def test_battery_current_solves_power(soc, p, wired):
    ba = BA_WIRED if wired else BA
    i, clipped = battery.current(ba, soc, p)
    v = battery.terminal_voltage(ba, soc, i)
    p_bus = v * i - battery.wiring_loss_power(ba, i)   # what reaches the inverter's end of the wiring
    i_dis, i_chg = battery.current_limits(ba, soc)
    assert -i_chg - 1e-9 <= i <= i_dis + 1e-9
    if not clipped:
        assert p_bus == pytest.approx(p, rel=1e-9, abs=1e-6)
        assert np.sign(i) == np.sign(p) or p == 0
    else:
        assert abs(p_bus) <= abs(p) + 1e-6
        assert abs(i) == pytest.approx(i_dis if p > 0 else i_chg)
    p_dis, p_chg = battery.power_limits(ba, soc)        # the limits are bus powers too
    assert p_dis == pytest.approx(battery.terminal_voltage(ba, soc, i_dis) * i_dis
                                  - battery.wiring_loss_power(ba, i_dis), rel=1e-9, abs=1e-6)
    assert battery.wiring_loss_power(ba, i) >= 0.0 and (wired or battery.wiring_loss_power(ba, i) == 0.0)


@PROPS
@given(soc=st.floats(0.0, 1.0, **finite), r_bus=st.floats(0.0, 0.99, **finite))
def test_the_discharge_limit_never_passes_the_bus_maximum_power(soc, r_bus):
    ba = BA._replace(r_bus=r_bus)
    i_dis, _ = battery.current_limits(ba, soc)
    e = battery.ocv(ba, soc)
    r_tot = battery.resistance(ba, soc, True) + r_bus
    assert i_dis <= e / (2.0 * r_tot) + 1e-9
    p_dis, _ = battery.power_limits(ba, soc)
    assert p_dis >= -1e-9                         # never a negative available power
    # the power at the limit is the most the bus can get at or below that current
    for i in np.linspace(0.0, i_dis, 7):
        assert (e - i * r_tot) * i <= p_dis + 1e-6 * (1.0 + p_dis)


def test_a_large_wiring_resistance_leaves_the_car_power_limited_not_stalled():
    r = phevsim.simulate(phevsim.load_vehicle("thesis", {"battery.bus_resistance_ohm": 0.5}), "udds")
    assert r.summary["trace_miss_pct"] == pytest.approx(1.13, abs=0.05)       # docs/model.md: 1.1 %
    assert r.summary["battery_limit_clipped_s"] == 0.0
    assert abs(r.audit.residual_kwh) < 1e-6 * r.audit.road["required_pos_kwh"]


def test_the_wiring_loss_is_its_own_audit_row():
    """HV wiring I^2 R (battery.bus_resistance_ohm; 0 in every preset) in the audit: it equals the sum of
    i^2 R dt, the pack delivers more for the same driving and the books close."""
    r_bus = 0.05
    plain = phevsim.simulate("thesis", "udds", soc0=0.9)
    wired = phevsim.simulate(phevsim.load_vehicle("thesis", {"battery.bus_resistance_ohm": r_bus}), "udds",
                             soc0=0.9, output_dt_s=0.01)
    rows = {r.component: r for r in wired.audit.rows}
    i = wired.timeseries.battery_current_a.to_numpy()
    assert rows["hv_wiring"].loss_kwh == pytest.approx(float(np.sum(i * i)) * r_bus * 0.01 / 3.6e6, rel=1e-3)
    assert rows["hv_wiring"].loss_kwh == pytest.approx(0.042, abs=0.0005)   # docs/model.md, "HV wiring"
    assert {r.component: r for r in plain.audit.rows}["hv_wiring"].loss_kwh == 0.0
    assert wired.summary["battery_energy_out_kwh"] > plain.summary["battery_energy_out_kwh"]
    assert abs(wired.audit.residual_kwh) < 1e-6 * wired.audit.road["required_pos_kwh"]
    # the inverter sees the same bus energy whatever the wiring: the losses come from the pack
    assert rows["inverter"].in_pos_kwh == pytest.approx(
        {r.component: r for r in plain.audit.rows}["inverter"].in_pos_kwh, rel=0.01)


@PROPS
@given(soc=socs, i=st.floats(1e-3, 500.0, **finite))
def test_terminal_voltage_sides_of_ocv(soc, i):
    e = battery.ocv(BA, soc)
    assert battery.terminal_voltage(BA, soc, i) < e      # discharging
    assert battery.terminal_voltage(BA, soc, -i) > e     # charging
    assert battery.terminal_voltage(BA, soc, 0.0) == e


@PROPS
@given(soc=socs, i=st.floats(-400.0, 500.0, **finite))
def test_battery_loss_and_energy_balance(soc, i):
    loss = battery.loss_power(BA, soc, i)
    assert loss >= 0.0
    # energy out of (into) the chemistry = terminal power + internal loss
    chem = -battery.ocv(BA, soc) * battery.soc_rate(BA, i) * BA.capacity_c
    assert chem == pytest.approx(battery.terminal_voltage(BA, soc, i) * i + loss, rel=1e-9, abs=1e-9)


@PROPS
@given(i=st.floats(1e-3, 500.0, **finite))
def test_soc_rate_sign(i):
    assert battery.soc_rate(BA, i) < 0.0      # discharging lowers SOC
    assert battery.soc_rate(BA, -i) > 0.0     # charging raises it
    assert battery.soc_rate(BA, 0.0) == 0.0
    # coulombic efficiency: a charge stores less than the same discharge removes
    assert abs(battery.soc_rate(BA, -i)) < abs(battery.soc_rate(BA, i))


def test_battery_power_limits_taper_to_zero():
    p_dis0, p_chg0 = battery.power_limits(BA, 0.0)
    p_dis1, p_chg1 = battery.power_limits(BA, 1.0)
    assert p_dis0 == 0.0 and p_chg1 == 0.0
    assert p_chg0 > 0.0 and p_dis1 > 0.0
    mid_dis, mid_chg = battery.power_limits(BA, 0.5)
    for s in np.linspace(0.0, 1.0, 201):
        d, c = battery.power_limits(BA, s)
        assert d >= 0.0 and c >= 0.0
    lo = [battery.power_limits(BA, s)[0] for s in np.linspace(0.0, BA.taper, 10)]
    hi = [battery.power_limits(BA, s)[1] for s in np.linspace(1.0 - BA.taper, 1.0, 10)]
    assert np.all(np.diff(lo) >= 0) and np.all(np.diff(hi) <= 0)
    assert battery.power_limits(BA, 0.001)[0] < 0.1 * mid_dis
    assert battery.power_limits(BA, 0.999)[1] < 0.1 * mid_chg


def test_ocv_increasing_in_soc(thesis_cfg):
    assert np.all(np.diff(BA.ocv_v) > 0)
    s = np.linspace(0, 1, 2001)
    assert np.all(np.diff(battery.cell_ocv_v(thesis_cfg.battery, s)) > 0)
    vals = [battery.ocv(BA, x) for x in np.linspace(0, 1, 301)]
    assert np.all(np.diff(vals) > 0)


def test_battery_pack_spec(thesis_cfg):
    """docs/spec.md, 8: nominal 340 V, 19-20 kWh, 60 Ah."""
    c = thesis_cfg.battery
    assert battery.ocv(BA, 0.5) == pytest.approx(340.0, rel=0.02)
    assert BA.capacity_c / 3600.0 == pytest.approx(c.cells_parallel * c.cell_capacity_ah)
    assert 55.0 <= BA.capacity_c / 3600.0 <= 66.0  # about 60 Ah (the specification lets the capacity absorb the +4 %)
    kwh = np.trapezoid(BA.ocv_v, np.linspace(0.0, 1.0, len(BA.ocv_v))) * BA.capacity_c / 3.6e6
    assert 18.5 <= kwh <= 22.0
    assert BA.coulombic_efficiency == pytest.approx(0.99)


def test_battery_resistance_charging_and_low_soc():
    assert battery.resistance(BA, 0.5, True) > 0 and battery.resistance(BA, 0.5, False) > 0
    assert battery.resistance(BA, 0.02, True) > battery.resistance(BA, 0.5, True)


# ------------------------------------------------------------------------------------------------ driver
DR = _THESIS.driver
DR_ORIG = _ORIGINAL.driver
step_dt = st.sampled_from([0.005, 0.01, 0.02])
mps = st.floats(0.0, 40.0, **finite)


@PROPS
@given(seq=st.lists(st.tuples(mps, mps, mps), min_size=1, max_size=40), dt=step_dt,
       which=st.sampled_from(["thesis", "original"]), p0=st.floats(-1.0, 1.0, **finite),
       i0=st.floats(-15.0, 15.0, **finite))
def test_driver_pedals_exclusive_and_rate_limited(seq, dt, which, p0, i0):
    dr = DR if which == "thesis" else DR_ORIG
    s = driver.initial_state()
    s[driver.S_PEDAL] = p0
    s[driver.S_INTEGRAL] = i0
    prev = p0
    for vt, va, v in seq:
        acc, brk = driver.step(dr, s, vt, va, v, dt)
        assert 0.0 <= acc <= 1.0 and 0.0 <= brk <= 1.0
        assert acc == 0.0 or brk == 0.0, "both pedals pressed"
        signed = acc - brk
        assert abs(signed - prev) <= dt * dr.rate + 1e-12, "pedal moved faster than full travel allows"
        assert abs(signed - s[driver.S_PEDAL]) < 1e-12
        prev = signed


def test_driver_full_travel_time():
    cfg = phevsim.load_vehicle("thesis").driver
    assert cfg.pedal_full_travel_s == pytest.approx(0.3)
    s = driver.initial_state()
    n = 0
    while s[driver.S_PEDAL] < 1.0 - 1e-12 and n < 1000:
        driver.step(DR, s, 30.0, 30.0, 0.0, 0.01)
        n += 1
    assert n * 0.01 == pytest.approx(0.3, abs=0.011)


@PROPS
@given(frac=st.floats(-0.99, 0.99, **finite), v=st.floats(0.0, 30.0, **finite))
def test_driver_dead_zone(frac, v):
    """|command| below the dead zone (1 %) gives no pedal at all; just above it the pedal moves."""
    dr = DR._replace(ki=0.0, kff=0.0, hold_at_stop=False)
    gain = dr.kp + dr.kla
    e = frac * dr.dead_zone / gain
    s = driver.initial_state()
    acc, brk = driver.step(dr, s, v + e, v + e, v, 0.01)
    assert (acc, brk) == (0.0, 0.0)
    s = driver.initial_state()
    big = 1.5 * dr.dead_zone / gain  # 1.5 % command
    acc, brk = driver.step(dr, s, v + big, v + big, v, 0.01)
    assert acc > 0.0


def test_driver_dead_zone_is_one_percent():
    assert DR.dead_zone == pytest.approx(1.0)
    assert DR_ORIG.dead_zone == 0.0


def test_driver_holds_the_vehicle_at_stops():
    s = driver.initial_state()
    s[driver.S_PEDAL] = -1.0
    for _ in range(200):  # stopped, target zero now and ahead: full brake held
        acc, brk = driver.step(DR, s, 0.0, 0.0, 0.0, 0.01)
        assert (acc, brk) == (0.0, 1.0)
    # without the hold the PI (zero error at rest) lets the brake off
    s = driver.initial_state()
    s[driver.S_PEDAL] = -1.0
    dr = DR._replace(hold_at_stop=False)
    for _ in range(50):
        acc, brk = driver.step(dr, s, 0.0, 0.0, 0.0, 0.01)
    assert brk < 0.5
    # the hold ends when the target moves off 0.35 s ahead; the pedal then moves at the rate limit
    s = driver.initial_state()
    s[driver.S_PEDAL] = -1.0
    driver.step(DR, s, 0.0, 0.0, 0.0, 0.01)
    acc, brk = driver.step(DR, s, 0.0, 1.0, 0.0, 0.01)
    assert s[driver.S_HOLD] == 0.0
    assert brk == pytest.approx(1.0 - 0.01 * DR.rate)


def test_driver_hold_engages_near_rest_even_without_full_brake():
    s = driver.initial_state()
    s[driver.S_PEDAL] = -0.2
    driver.step(DR, s, 0.0, 0.0, 0.3 * DR.v_hold, 0.01)
    assert s[driver.S_HOLD] == 1.0
    s = driver.initial_state()
    s[driver.S_PEDAL] = -0.2
    driver.step(DR, s, 0.0, 0.0, 3.0 * max(DR.v_hold, 0.1), 0.01)  # still rolling, brake not full
    assert s[driver.S_HOLD] == 0.0


@PROPS
@given(errs=st.lists(st.floats(-40.0, 40.0, **finite), min_size=1, max_size=80),
       which=st.sampled_from(["thesis", "original"]))
def test_driver_integral_limit(errs, which):
    dr = DR if which == "thesis" else DR_ORIG
    s = driver.initial_state()
    for e in errs:
        for _ in range(20):
            driver.step(dr, s, 20.0 + e, 20.0 + e, 20.0, 0.05)
            assert abs(s[driver.S_INTEGRAL]) <= dr.i_lim + 1e-12
    assert DR.i_lim == pytest.approx(15.0)
    assert DR_ORIG.i_lim == pytest.approx(100.0)


def test_driver_integral_reset_when_stopped_not_when_target_zero():
    # (speeds small enough that the command is not saturated, so the integral also takes its increment)
    # thesis: stopped -> reset (then this step's increment)
    s = driver.initial_state()
    s[driver.S_INTEGRAL] = 10.0
    driver.step(DR, s, 0.0, 0.0, 0.0, 0.01)
    assert s[driver.S_INTEGRAL] == pytest.approx(0.0)
    # thesis: target zero but still rolling -> no reset
    s = driver.initial_state()
    s[driver.S_INTEGRAL] = 10.0
    driver.step(DR, s, 0.0, 0.0, 0.2, 0.01)
    assert s[driver.S_INTEGRAL] == pytest.approx(10.0 - DR.ki * 0.2 * 0.01)
    # original: reset on a zero target, even while rolling; not when stopped with a target
    s = driver.initial_state()
    s[driver.S_INTEGRAL] = 10.0
    driver.step(DR_ORIG, s, 0.0, 0.0, 0.5, 0.01)
    assert s[driver.S_INTEGRAL] == pytest.approx(-DR_ORIG.ki * 0.5 * 0.01)
    s = driver.initial_state()
    s[driver.S_INTEGRAL] = 10.0
    driver.step(DR_ORIG, s, 1.0, 1.0, 0.0, 0.01)
    assert s[driver.S_INTEGRAL] == pytest.approx(10.0 + DR_ORIG.ki * 1.0 * 0.01)


def test_driver_anti_windup_holds_the_integral_at_full_pedal():
    """Conditional integration: a wide-open command (error pushing further) leaves I where it is; an
    unsaturated command, or an error that would unwind I, integrates. anti_windup false: always."""
    for dr in (DR, DR_ORIG):
        s = driver.initial_state()
        s[driver.S_INTEGRAL] = 5.0
        driver.step(dr, s, 30.0, 30.0, 10.0, 0.01)            # far below the target: u >> 100 %
        assert s[driver.S_INTEGRAL] == 5.0
        driver.step(dr, s, 0.0, 0.0, 25.0, 0.01)              # far above a zero target: u << -100 %
        assert s[driver.S_INTEGRAL] in (5.0, 0.0)              # held (thesis) or reset by the target (original)
        wound = dr._replace(anti_windup=False)
        s = driver.initial_state()
        s[driver.S_INTEGRAL] = 5.0
        driver.step(wound, s, 30.0, 30.0, 10.0, 0.01)
        assert s[driver.S_INTEGRAL] == pytest.approx(min(5.0 + dr.ki * 20.0 * 0.01, dr.i_lim))
    # saturated, but the error has the other sign (overshoot with I at its limit): it unwinds
    s = driver.initial_state()
    s[driver.S_INTEGRAL] = DR_ORIG.i_lim
    driver.step(DR_ORIG, s, 20.0, 20.0, 20.1, 0.01)           # u = 65 (-0.1) + 100 = 93.5 %: not saturated
    assert s[driver.S_INTEGRAL] < DR_ORIG.i_lim
    assert DR.anti_windup and DR_ORIG.anti_windup


@PROPS
@given(steps=st.lists(st.tuples(st.floats(0.5, 45.0, **finite), st.floats(0.5, 45.0, **finite)),
                      min_size=1, max_size=60),
       which=st.sampled_from(["thesis", "original"]), dt=step_dt)
def test_driver_integral_never_grows_at_saturation(steps, which, dt):
    """Property: whenever the command is saturated in the direction of the error, |I| does not grow."""
    dr = DR if which == "thesis" else DR_ORIG
    s = driver.initial_state()
    for vt, v in steps:
        i0 = s[driver.S_INTEGRAL]
        e = vt - v
        u = dr.kp * e + dr.kla * (vt - v) + dr.kff * v + i0
        driver.step(dr, s, vt, vt, v, dt)
        if abs(u) >= 100.0 and u * e > 0.0:
            assert s[driver.S_INTEGRAL] == i0
        else:
            assert s[driver.S_INTEGRAL] == pytest.approx(max(-dr.i_lim, min(dr.i_lim, i0 + dr.ki * e * dt)))


def test_driver_gains_spec():
    """docs/spec.md, 10: 50 + 100 + 1.1 v (thesis) vs 65 (original); ki 0.3 vs 1."""
    assert (DR.kp, DR.kla, DR.kff, DR.ki) == pytest.approx((50.0, 100.0, 1.1, 0.3))
    assert (DR_ORIG.kp, DR_ORIG.kla, DR_ORIG.kff, DR_ORIG.ki) == pytest.approx((65.0, 0.0, 0.0, 1.0))
    assert DR.lookahead_s == pytest.approx(0.35)
    assert 1.0 / DR_ORIG.rate == pytest.approx(0.1)


@PROPS
@given(bias=st.floats(-10.0, 10.0, **finite), vt=st.floats(0.0, 40.0, **finite), v=st.floats(0.0, 40.0, **finite))
def test_driver_speed_bias_is_a_scaled_target(bias, vt, v):
    """A biased driver acts exactly as an unbiased one given (1 + bias/100) x the schedule."""
    biased = DR._replace(target_scale=1.0 + bias / 100.0)
    s1, s2 = driver.initial_state(), driver.initial_state()
    a = driver.step(biased, s1, vt, vt, v, 0.01)
    b = driver.step(DR, s2, vt * biased.target_scale, vt * biased.target_scale, v, 0.01)
    assert a == pytest.approx(b) and np.allclose(s1, s2)


def test_driver_speed_bias_defaults_to_none_and_scales_the_distance():
    assert DR.target_scale == 1.0 and phevsim.load_vehicle("thesis").driver.speed_bias_pct is None
    base = phevsim.simulate("thesis", "hwfet")
    slow = phevsim.simulate(phevsim.load_vehicle("thesis", {"driver.speed_bias_pct": -2.0}), "hwfet")
    ratio = slow.summary["distance_km"] / base.summary["distance_km"]
    assert ratio == pytest.approx(0.98, abs=0.002)
    # trace metrics stay against the schedule: the biased driver's recorded target is the cycle's
    assert np.array_equal(slow.timeseries.target_speed_mps, base.timeseries.target_speed_mps)


# ----------------------------------------------------------------------------------------------- chassis
CH = _THESIS.chassis


@PROPS
@given(m=st.floats(500.0, 5000.0, **finite), v=st.floats(0.0, 60.0, **finite),
       f_drive=st.floats(-2e4, 2e4, **finite), f_res=st.floats(0.0, 3e4, **finite), dt=step_dt)
def test_chassis_step_never_reverses(m, v, f_drive, f_res, dt):
    v_new, share = chassis.step(m, v, f_drive, f_res, dt)
    assert v_new >= 0.0
    assert 0.0 <= share <= 1.0
    # resistive forces alone never accelerate the vehicle, in either direction
    v_r, share_r = chassis.step(m, v, 0.0, f_res, dt)
    assert 0.0 <= v_r <= v + 1e-12
    # momentum balance whenever the resistive forces did the stopping
    if v > 0.0 and (v_new > 0.0 or f_drive + m * v / dt > 0.0):
        tol = 1e-6 * (abs(f_drive) + f_res + 1.0)
        assert m * (v_new - v) / dt == pytest.approx(f_drive - share * f_res, rel=1e-6, abs=tol)


@PROPS
@given(m=st.floats(500.0, 5000.0, **finite), f_res=st.floats(0.0, 3e4, **finite), frac=st.floats(0.0, 1.0, **finite),
       dt=step_dt)
def test_chassis_stays_at_rest_below_resistance(m, f_res, frac, dt):
    assert chassis.step(m, 0.0, frac * f_res, f_res, dt) == (0.0, 0.0)
    assert chassis.step(m, 0.0, -1000.0 * frac, f_res, dt)[0] == 0.0   # e.g. uphill: held, no roll-back
    if f_res > 0:
        v_new, share = chassis.step(m, 0.0, 1.5 * f_res + 1.0, f_res, dt)
        assert v_new == pytest.approx((0.5 * f_res + 1.0) / m * dt)


def test_road_load_spec(thesis_cfg):
    c = thesis_cfg.chassis
    f_roll, f_aero, f_grade = chassis.road_load(CH, 20.0, 0.0)
    assert f_roll == pytest.approx(0.010 * c.mass_kg * 9.81)
    assert f_aero == pytest.approx(0.5 * 1.225 * 0.295 * 2.295 * 400.0)
    assert f_grade == 0.0
    f_roll4, _, f_grade4 = chassis.road_load(CH, 20.0, 0.04)
    alpha = math.atan(0.04)
    assert f_grade4 == pytest.approx(c.mass_kg * 9.81 * math.sin(alpha))
    assert f_roll4 == pytest.approx(f_roll * math.cos(alpha))
    assert chassis.road_load(CH, 20.0, -0.04)[2] == pytest.approx(-f_grade4)


def _m_eff(veh, gear, locked=True):
    """Effective mass exactly as kernel.run composes it."""
    wh, fd, tr, en, rd, red, mo = (veh.wheels, veh.front_differential, veh.transmission, veh.engine,
                                   veh.rear_differential, veh.reducer, veh.motor)
    j_front = wh.axle_inertia_kgm2 + gearing.stage_inertia(
        fd, transmission.output_inertia(tr, gear, en.inertia_kgm2 if locked else 0.0))
    j_rear = wh.axle_inertia_kgm2 + gearing.stage_inertia(rd, gearing.stage_inertia(red, mo.inertia_kgm2))
    return chassis.effective_mass(veh.chassis, j_front, wh.front_radius_m, j_rear, wh.rear_radius_m)


@pytest.mark.parametrize("gear, spec_pct", [(1, 16.8), (0, 3.6), (6, 3.9)])
def test_effective_mass_spec(gear, spec_pct):
    """docs/spec.md, 4: with the trailer, 1st gear adds about +16.8 % over static mass, neutral +3.6 %, 6th +3.9 %."""
    cfg = phevsim.load_vehicle("thesis", {"trailer.enabled": True})
    veh = build(cfg)
    static = cfg.chassis.mass_kg + cfg.trailer.mass_kg
    assert static == pytest.approx(2250.0 + 344.0)
    pct = 100.0 * (_m_eff(veh, gear) / static - 1.0)
    assert pct == pytest.approx(spec_pct, abs=1.5)


def test_effective_mass_falls_with_gear_and_neutral_excludes_engine():
    veh = build(phevsim.load_vehicle("thesis", {"trailer.enabled": True}))
    m = [_m_eff(veh, g) for g in range(1, 7)]
    assert np.all(np.diff(m) < 0)
    assert _m_eff(veh, 0) < m[-1]
    assert _m_eff(veh, 0, locked=True) == _m_eff(veh, 0, locked=False)
    heavier = veh._replace(engine=veh.engine._replace(inertia_kgm2=veh.engine.inertia_kgm2 * 4))
    assert _m_eff(heavier, 0) == _m_eff(veh, 0)
    assert _m_eff(heavier, 1) > _m_eff(veh, 1)


def test_original_leaves_trailer_out_of_inertia():
    cfg = phevsim.load_vehicle("original", {"trailer.enabled": True})
    veh = build(cfg)
    assert veh.chassis.mass_kg == pytest.approx(cfg.chassis.mass_kg + cfg.trailer.mass_kg)
    assert veh.chassis.inertial_mass_kg == pytest.approx(cfg.chassis.mass_kg)
    assert _m_eff(veh, 0) < cfg.chassis.mass_kg + cfg.trailer.mass_kg


def test_trailer_adds_road_load():
    off = build(phevsim.load_vehicle("thesis")).chassis
    on = build(phevsim.load_vehicle("thesis", {"trailer.enabled": True, "trailer.delta_cda_m2": 0.3})).chassis
    r0, a0, _ = chassis.road_load(off, 20.0, 0.0)
    r1, a1, _ = chassis.road_load(on, 20.0, 0.0)
    assert r1 == pytest.approx(r0 + 0.010 * 344.0 * 9.81)
    assert a1 == pytest.approx(a0 + 0.5 * 1.225 * 0.3 * 400.0)


# ---------------------------------------------------------------------------------------- wheels, brakes
def test_wheels_spec_and_kinematics():
    wh = _THESIS.wheels
    assert (wh.front_radius_m, wh.rear_radius_m) == pytest.approx((0.3281, 0.3262))
    assert wh.axle_inertia_kgm2 == pytest.approx(2 * 1.60)
    assert wheels.force(100.0, 0.5) == pytest.approx(200.0)
    assert wheels.speed(10.0, 0.5) == pytest.approx(20.0)
    assert _ORIGINAL.wheels.front_radius_m == pytest.approx(0.343)


@PROPS
@given(a=st.floats(0.0, 1.0, **finite), b=st.floats(0.0, 1.0, **finite))
def test_brake_demand_monotone_and_bounded(a, b):
    br = _THESIS.brakes
    p1, p2 = sorted((a, b))
    f1, f2 = brakes.demand_force(br, p1), brakes.demand_force(br, p2)
    assert 0.0 <= f1 <= f2 <= br.max_force_n
    if p1 <= br.pedal_free_travel:
        assert f1 == 0.0 and not brakes.switch_on(br, p1)


def test_brake_full_pedal_and_split():
    br = _THESIS.brakes
    assert brakes.demand_force(br, 1.0) == pytest.approx(20115.0)
    f_f, f_r = brakes.wheel_forces(br, 10000.0, 0.3281, 0.3262, br.front_share)
    assert (f_f, f_r) == pytest.approx((6000.0, 4000.0))
    ob = _ORIGINAL.brakes
    assert brakes.demand_force(ob, 1.0) == pytest.approx(15600.0)
    f_f, f_r = brakes.wheel_forces(ob, 10000.0, 0.343, 0.343, ob.front_share)
    # the original passed the force as a torque: the tyre sees force / r, all on the front
    assert f_r == 0.0
    assert f_f == pytest.approx(10000.0 / 0.343)
    assert f_f / 10000.0 == pytest.approx(2.9, abs=0.15)


TC_PITCH = build(phevsim.load_vehicle("thesis", {"traction.pitch_gradient_deg_per_g": 2.0})).traction


@PROPS
@given(x=st.floats(0.0, 1.0, **finite), mu=st.floats(0.3, 1.5, **finite), c=st.floats(5.0, 60.0, **finite),
       limit=st.floats(10.0, 2e4, **finite))
def test_the_slip_loss_share_is_the_brush_models(x, mu, c, limit):
    """traction.slip_loss_share (a table below SLIP_TABLE_X_MAX, exact above) is s / (1 + s) of the brush
    model's slip ratio within 2e-7 of the force, at any grip, stiffness and load; nothing when not driving."""
    from phevsim.components import traction
    cfg = phevsim.load_vehicle("pttr", {"traction.friction_coefficient": mu, "traction.slip_stiffness": c})
    tc = build(cfg).traction
    s = float(traction.slip_ratio_exact(cfg.traction, x))
    assert s == pytest.approx(traction.slip_ratio(tc, x * limit, limit), rel=1e-12, abs=1e-15)
    assert traction.slip_loss_share(tc, x * limit, limit) == pytest.approx(s / (1.0 + s), abs=2e-7)
    assert traction.slip_loss_share(tc, -x * limit, limit) == 0.0
    if x > traction.SLIP_TABLE_X_MAX:
        assert traction.slip_loss_share(tc, x * limit, limit) == pytest.approx(s / (1.0 + s), rel=1e-12)
BR_LOAD = build(phevsim.load_vehicle("thesis", {"brakes.split_from_load": True})).brakes


@PROPS
@given(a=st.floats(-12.0, 5.0, **finite), grade=st.floats(-0.3, 0.3, **finite), pitch=st.booleans())
def test_axle_loads_conserve_the_weight_and_move_forward_when_braking(a, grade, pitch):
    from phevsim.components import traction
    tc = TC_PITCH if pitch else _THESIS.traction
    m, g = 2250.0, 9.81
    fz_f, fz_r = traction.axle_loads(tc, m, g, grade, a)
    w = m * g * math.cos(math.atan(grade))
    assert fz_f >= 0.0 and fz_r >= 0.0
    if fz_f > 0.0 and fz_r > 0.0:
        assert fz_f + fz_r == pytest.approx(w, rel=1e-12)                  # a transfer, not a new load
    f0, _ = traction.axle_loads(tc, m, g, grade, 0.0)
    assert f0 == pytest.approx(w * tc.front_fraction)                     # at rest: the static split
    if a < 0.0:
        assert fz_f >= f0                                                 # braking loads the front
        plain = traction.axle_loads(_THESIS.traction, m, g, grade, a)[0]
        assert fz_f >= plain - 1e-9                                       # the pitch adds to it
    share = brakes.front_share(BR_LOAD, fz_f, fz_r)
    if fz_f + fz_r > 0.0:
        assert share == pytest.approx(fz_f / (fz_f + fz_r))
    assert brakes.front_share(_THESIS.brakes, fz_f, fz_r) == _THESIS.brakes.front_share   # off: fixed


def test_brake_split_from_load_moves_the_stop_s_braking_to_the_front():
    from phevsim.events.performance import run_performance
    fixed, r0 = run_performance("thesis", "hybrid")
    load, r1 = run_performance("thesis", "hybrid", {"brakes.split_from_load": True})

    def front(r):
        a = r.audit.road
        return a["brake_front_kwh"] / (a["brake_front_kwh"] + a["brake_rear_kwh"])
    assert front(r0) == pytest.approx(0.60, abs=1e-6)
    assert front(r1) == pytest.approx(0.735, abs=0.001)    # docs/model.md: the 0.9 g stop loads the front
    _, r2 = run_performance("thesis", "hybrid", {"brakes.split_from_load": True,
                                                  "traction.pitch_gradient_deg_per_g": 2.0})
    assert front(r2) - front(r1) == pytest.approx(0.006, abs=0.001)    # docs/model.md: +0.6 points at 2 deg/g
    _, r3 = run_performance("thesis", "hybrid", {"brakes.split_from_load": True, "traction.enabled": True})
    assert front(r3) == pytest.approx(0.985, abs=0.001)                 # docs/model.md: 98.5 % with traction
    # the driver asks for the same total force: the stop is as long, and the books close
    assert load["braking_60_0_mph_m"] == pytest.approx(fixed["braking_60_0_mph_m"], rel=1e-3)
    assert abs(r1.audit.residual_kwh) < 1e-6 * r1.audit.road["required_pos_kwh"]


# ------------------------------------------------------------------------------------------------- dcdc
@PROPS
@given(p=st.floats(0.0, 5000.0, **finite))
def test_dcdc_draws_more_than_it_delivers(p):
    dc = _THESIS.dcdc
    assert dcdc.input_power(dc, p, True) >= p
    assert dcdc.input_power(dc, p, True) == pytest.approx(p / 0.90)


def test_accessories_only_with_key_on():
    dc = _THESIS.dcdc
    assert dcdc.accessory_power(dc, True) == pytest.approx(1150.0)
    assert dcdc.accessory_power(dc, False) == 0.0
    assert dcdc.accessory_power(_ORIGINAL.dcdc, True) == pytest.approx(900.0)


def test_driver_schedule_brake_hold():
    """The cycle's brake-hold column holds full brake while the target is zero ahead, and only then."""
    s = driver.initial_state()
    acc, brk = driver.step(DR, s, 0.0, 0.0, 0.0, 0.01, True)
    assert (acc, brk) == (0.0, 1.0)
    s = driver.initial_state()
    acc, brk = driver.step(DR, s, 0.0, 5.0, 0.0, 0.01, True)
    assert brk == 0.0 and acc > 0.0, "the target moves off ahead: the hold gives way to the PI"


def test_parasitic_drag_is_its_own_sink_and_only_opposes_motion():
    """chassis.parasitic_drag_n (0 in thesis and original): booked as the audit's 'parasitic' sink,
    F x distance when the car never stops; it never pushes a stopped car."""
    f = 105.4
    cyc = phevsim.Cycle("steady60", np.array([0.0, 60.0]), np.full(2, 60 * MPH_TO_MPS))
    r = phevsim.simulate(phevsim.load_vehicle("thesis", {"chassis.parasitic_drag_n": f}), cyc,
                         v0_mps=60 * MPH_TO_MPS)
    assert r.audit.sinks_kwh["parasitic"] == pytest.approx(f * r.summary["distance_km"] * 1000 / 3.6e6, rel=1e-9)
    assert abs(r.audit.residual_kwh) < 1e-6 * r.audit.road["required_pos_kwh"]
    assert phevsim.simulate("thesis", cyc, v0_mps=60 * MPH_TO_MPS).audit.sinks_kwh["parasitic"] == 0.0
    stop = phevsim.Cycle("rest", np.array([0.0, 20.0]), np.zeros(2))
    rest = phevsim.simulate(phevsim.load_vehicle("thesis", {"chassis.parasitic_drag_n": f}), stop)
    assert rest.timeseries.speed_mps.max() == 0.0 and rest.audit.sinks_kwh["parasitic"] < 1e-7   # held, no work
    pttr = phevsim.load_vehicle("pttr")   # the complete model carries one (assumed, docs/calibration.md)
    assert pttr.chassis.rolling_coefficient == 0.010 and pttr.chassis.parasitic_drag_n == 80.0


# ----------------------------------------------------------------------------- launch clutch rotor
@PROPS
@given(w0=st.floats(50.0, 400.0, **finite), w=st.floats(50.0, 400.0, **finite), t_drive=st.floats(0.0, 250.0, **finite),
       t_max=st.floats(0.0, 250.0, **finite), dt=st.floats(0.001, 0.1, **finite))
def test_launch_clutch_torques_pay_the_rotor_exactly(w0, w, t_drive, t_max, dt):
    """transmission.launch_clutch_torques: (engine - clutch) torque times the step's mean speed is the
    rotor's energy change; the clutch never passes negative torque; slowing down the engine gives its
    drive and no more, speeding up it stays within its full load (unless the spin-up alone needs more)."""
    j = 0.25
    t_own, t_clutch = transmission.launch_clutch_torques(j, w0, w, t_drive, t_max, dt)
    assert (t_own - t_clutch) * 0.5 * (w0 + w) * dt == pytest.approx(0.5 * j * (w * w - w0 * w0), rel=1e-9, abs=1e-9)
    assert t_clutch >= -1e-12
    if w <= w0:
        assert t_own == t_drive
    else:
        assert t_own <= max(t_max, j * (w - w0) / dt) + 1e-9
        assert t_clutch <= t_drive + 1e-9


# the launch clutch and the synchronisations are the stock car's without the complete model's torque converter
CLUTCH_STOCK = {"advancements.complete_model": False}


def test_a_launch_pays_for_its_rotor():
    """docs/model.md, "Launch clutch slip" (its figures: CHANGELOG.md, round 3): on a gentle launch to 10 mph (1st gear, the clutch slips,
    then locks) the inertia exchange is the idling rotor entering the books at the engagement and a
    few joules at the lock; the audit closes."""
    from phevsim.cycles import Cycle
    t = np.arange(0.0, 30.01, 0.1)
    v = np.interp(t, [0, 3, 8, 30], [0, 0, 10 * MPH_TO_MPS, 10 * MPH_TO_MPS])
    r = phevsim.simulate(phevsim.load_vehicle("stock", CLUTCH_STOCK), Cycle("launch10", t, v))
    a = r.audit.as_dict()
    en = phevsim.load_vehicle("stock").engine
    idle_rotor_j = 0.5 * en.inertia_kgm2 * (en.idle_speed_rpm * RPM_TO_RADPS) ** 2
    exchange_j = a["road"]["shift_inertia_exchange_kwh"] * J_PER_KWH
    assert set(r.timeseries.gear.unique()) == {1}
    assert r.timeseries.accel_pedal.max() > 0.1
    assert exchange_j == pytest.approx(-idle_rotor_j, abs=10.0)
    assert abs(a["stored_change_kwh"]["engine_rotor"]) * J_PER_KWH < 1e-6   # locked at the end: back in m_eff
    assert abs(a["audit_residual_pct"]) < 1e-8


def test_the_traction_limit_cuts_the_drive_not_the_rotor():
    """With the front at its grip on a slipping launch (stock, engine only, mu 0.5) the engine's drive is
    cut but its rotor still follows the slip speed: at the end, at rest in 1st with the clutch slipping at
    idle, the rotor's stored energy is exactly the idling rotor's (it was 10 J short when the cut scaled
    the rotor's share too)."""
    from phevsim.events.performance import run_performance
    _, r = run_performance("stock", "engine", {**CLUTCH_STOCK, "traction.enabled": True,
                                               "traction.friction_coefficient": 0.5})
    en = phevsim.load_vehicle("stock").engine
    ts = r.timeseries
    assert ts.gear.iloc[-1] == 1 and ts.speed_mps.iloc[-1] == 0.0
    idle_rotor_j = 0.5 * en.inertia_kgm2 * (en.idle_speed_rpm * RPM_TO_RADPS) ** 2
    assert r.audit.as_dict()["stored_change_kwh"]["engine_rotor"] * J_PER_KWH == pytest.approx(idle_rotor_j, rel=1e-9)


# ----------------------------------------------------------------------------- downshift synchronisation
@PROPS
@given(w0=st.floats(50.0, 400.0, **finite), dw=st.floats(0.0, 300.0, **finite), t_drive=st.floats(-40.0, 250.0, **finite),
       t_max=st.floats(0.0, 250.0, **finite), dt=st.floats(0.001, 0.1, **finite), power_on=st.booleans())
def test_sync_torques_pay_the_rotor_exactly(w0, dw, t_drive, t_max, dt, power_on):
    """transmission.sync_torques: (engine - clutch) torque times the step's mean speed is the rotor's
    energy change, powered or coasting; coasting the engine gives its own torque and no more (the clutch,
    the car, spins the rotor up); powered the clutch never passes more than the drive, nor less than 0."""
    j = 0.25
    w = w0 + dw
    t_own, t_clutch = transmission.sync_torques(j, w0, w, t_drive, t_max, dt, power_on)
    assert (t_own - t_clutch) * 0.5 * (w0 + w) * dt == pytest.approx(0.5 * j * (w * w - w0 * w0), rel=1e-9, abs=1e-9)
    if power_on:
        assume(t_drive >= 0.0)
        t_own, t_clutch = transmission.sync_torques(j, w0, w, t_drive, t_max, dt, power_on)
        assert -1e-12 <= t_clutch <= t_drive + 1e-9
    else:
        assert t_own == t_drive and t_clutch <= t_drive


@PROPS
@given(t_in=st.floats(0.0, 0.6, **finite), w0=st.floats(50.0, 400.0, **finite), dw=st.floats(0.0, 300.0, **finite),
       floor=st.floats(0.0, 800.0, **finite), dt=st.floats(0.001, 0.05, **finite))
def test_sync_speed_closes_the_gap_by_the_shift_end(t_in, w0, dw, floor, dt):
    """transmission.sync_speed: between the start speed (or the floor) and the new gear's speed, never
    beyond it; the gap closes evenly over the shift time left, so the last step of the shift arrives."""
    tr = transmission.pack(_THESIS_CFG.transmission, 2.64, 0.3281)
    w_c = w0 + dw
    w = transmission.sync_speed(tr, t_in, w0, w_c, floor, dt)
    assert min(max(w0, floor), w_c) - 1e-9 <= w <= w_c + 1e-9
    if tr.shift_time_s - t_in <= dt:
        assert w == pytest.approx(w_c)
    elif floor <= w0:
        assert w == pytest.approx(w0 + dw * dt / (tr.shift_time_s - t_in))


def _kickdown(over):
    """The stock car at a steady 50 mph, then a step to 70 mph it will not reach in 2 s: only downshifts
    (6 -> 5 settling into the cruise, then the kick-down)."""
    from phevsim.cycles import Cycle
    t = np.arange(0.0, 13.01, 0.1)
    cyc = Cycle("kickdown", t, np.where(t < 10.0, 50.0, 70.0) * MPH_TO_MPS)
    cfg = phevsim.load_vehicle("stock", {**CLUTCH_STOCK, "transmission.inertia_in_kgm2": 0.0, **over})
    return cfg, phevsim.simulate(cfg, cyc, v0_mps=50 * MPH_TO_MPS, output_dt_s=0.01)


def test_a_downshift_pays_for_the_engine_spin_up():
    """docs/model.md, "Downshift synchronisation": with ``downshift_sync`` the engine's speed rises to
    the new gear's over the 0.5 s shift instead of jumping, its spin-up paid by the engine's own torque
    (under power) through a slipping clutch: with the transmission's input inertia set to zero the
    inertia exchange of a run of downshifts is a few joules, where without the sync it books each
    spin-up as energy from nowhere."""
    cfg, r = _kickdown({})
    _, r_off = _kickdown({"transmission.downshift_sync": False})
    ts = r.timeseries
    g = ts.gear.to_numpy()
    shifts = np.nonzero(np.diff(g))[0]
    assert len(shifts) >= 2 and all(g[i + 1] < g[i] for i in shifts)
    assert min(g) <= 3   # a kick-down
    a, a_off = r.audit.as_dict(), r_off.audit.as_dict()
    ex = a["road"]["shift_inertia_exchange_kwh"] * J_PER_KWH
    ex_off = a_off["road"]["shift_inertia_exchange_kwh"] * J_PER_KWH
    assert abs(ex) < 100.0
    assert ex_off < -10e3
    assert a["losses_kwh"]["clutch"] > 0.0 and a_off["losses_kwh"]["clutch"] == 0.0
    assert abs(a["audit_residual_pct"]) < 1e-8 and abs(a["stored_change_kwh"]["engine_rotor"]) * J_PER_KWH < 1e-6
    # the kick-down: the engine climbs over the shift, no step larger than a tenth of the climb
    i = shifts[-1]
    w = ts.engine_speed_rpm.to_numpy()[i:i + 52]
    assert w[-1] - w[0] > 1500.0
    assert np.all(np.diff(w) >= -1e-6) and np.max(np.diff(w)) < 0.1 * (w[-1] - w[0])


def test_a_coasting_downshift_is_paid_by_the_car():
    """Coasting (thesis in CS, decelerating from 50 mph, no accelerator) the on-coming clutch drags the
    engine up: the front axle brakes the car while the engine's own torque stays zero."""
    from phevsim.cycles import Cycle
    t = np.arange(0.0, 25.01, 0.1)
    cyc = Cycle("coast", t, np.interp(t, [0, 2, 22, 25], [50, 50, 12, 12]) * MPH_TO_MPS)
    r = phevsim.simulate(phevsim.load_vehicle("thesis", {"controller.mode": "cs"}), cyc, v0_mps=50 * MPH_TO_MPS,
                         output_dt_s=0.01)
    ts = r.timeseries
    g = ts.gear.to_numpy()
    shifts = [i for i in np.nonzero(np.diff(g))[0] if g[i + 1] < g[i] and ts.accel_pedal.iloc[i + 1] == 0.0]
    assert len(shifts) >= 3
    for i in shifts:
        win = ts.iloc[i + 2:i + 40]
        assert (win.engine_torque_nm.abs() < 1e-9).all()
        assert (win.front_force_n < -50.0).all()
        assert win.engine_speed_rpm.iloc[-1] > win.engine_speed_rpm.iloc[0] + 50.0
    a = r.audit.as_dict()
    # 5.7 Wh of positive tractive energy: below the 10 Wh a % of it needs, the % is null, so the closure
    # is checked in kWh (round-off)
    assert a["losses_kwh"]["clutch"] > 0.0 and a["audit_residual_pct"] is None and abs(a["residual_kwh"]) < 1e-12


@PROPS
@given(w0=st.floats(50.0, 700.0, **finite), t_own=st.floats(-60.0, 250.0, **finite), t_clutch=st.floats(-400.0, 250.0, **finite),
       dt=st.floats(0.001, 0.05, **finite))
def test_a_free_rotor_takes_the_torque_difference_exactly(w0, t_own, t_clutch, dt):
    """engine.rotor_speed_after: booked at the step's mean speed, (own - clutch) torque is the rotor's
    energy change (what keeps the audit's engine_rotor term equal to 1/2 J w^2 when the grip cuts a
    clutch's or a pump's torque)."""
    en = build(phevsim.load_vehicle("thesis")).engine
    w = engine.rotor_speed_after(en, w0, t_own, t_clutch, dt)
    assert (t_own - t_clutch) * 0.5 * (w0 + w) * dt == pytest.approx(0.5 * en.inertia_kgm2 * (w * w - w0 * w0),
                                                                      rel=1e-9, abs=1e-9)
    assert (w > w0) == (t_own > t_clutch) or w == w0


@PROPS
@given(t_in=st.floats(0.0, 0.6, **finite), w_c=st.floats(50.0, 400.0, **finite), dw=st.floats(0.0, 300.0, **finite),
       floor=st.floats(0.0, 800.0, **finite), dt=st.floats(0.001, 0.05, **finite))
def test_an_upshift_inertia_phase_slows_the_engine_to_the_new_gear(t_in, w_c, dw, floor, dt):
    """transmission.sync_speed going down (an upshift, w_coupled below the start): never below the new
    gear's speed nor the floor, at most the start unless the floor is above it; the gap closes evenly
    over the shift time left."""
    tr = transmission.pack(_THESIS_CFG.transmission, 2.64, 0.3281)
    w0 = w_c + dw + 1e-6
    w = transmission.sync_speed(tr, t_in, w0, w_c, floor, dt)
    assert w >= max(w_c, floor) - 1e-9
    assert w <= max(w0, floor) + 1e-9
    if floor <= w_c and tr.shift_time_s - t_in <= dt:
        assert w == pytest.approx(w_c)


def test_an_upshift_inertia_phase_passes_the_rotor_energy_to_the_wheels():
    """docs/model.md, "Upshift inertia phase" (``upshift_sync``, off in every preset; figures: CHANGELOG.md): the stock car's
    engine-only performance event (with the launch clutch), whose upshifts booked over 100 kJ of rotor energy
    as a loss, books a few kJ (the launches' idling rotor and the input shaft's jumps); the engine slows over each shift
    instead of jumping; the clutch's slip loss grows; the launch is quicker; the audit closes."""
    from phevsim.events.performance import run_performance
    off, r_off = run_performance("stock", "engine", {**CLUTCH_STOCK})
    on, r_on = run_performance("stock", "engine", {**CLUTCH_STOCK, "transmission.upshift_sync": True})
    a_off, a_on = r_off.audit.as_dict(), r_on.audit.as_dict()
    ex_off = a_off["road"]["shift_inertia_exchange_kwh"] * J_PER_KWH
    ex_on = a_on["road"]["shift_inertia_exchange_kwh"] * J_PER_KWH
    assert ex_off > 90e3 and abs(ex_on) < 10e3
    assert a_on["losses_kwh"]["clutch"] > a_off["losses_kwh"]["clutch"]
    assert on["accel_0_60_mph_s"] < off["accel_0_60_mph_s"] and abs(a_on["audit_residual_pct"]) < 1e-8
    ts = r_on.timeseries
    g = ts.gear.to_numpy()
    w = ts.engine_speed_rpm.to_numpy()
    ups = [i for i in np.nonzero(np.diff(g))[0] if g[i] > 0 and g[i + 1] == g[i] + 1]
    assert len(ups) >= 3
    for i in ups:
        drop = w[i] - w[i + 50]
        assert drop > 500.0 and np.max(-np.diff(w[i:i + 52])) < 0.1 * drop


_PTTR = build(phevsim.load_vehicle("pttr"))   # the motor's loss model: generating power rises, then falls with torque


@PROPS
@given(w=st.floats(1.0, 3000 * RPM_TO_RADPS, **finite), p_chg=st.floats(0.0, 60000.0, **finite),
       soc=st.floats(0.5, 1.0, **finite))
def test_the_generating_limit_never_gives_the_pack_more_than_it_takes(w, p_chg, soc):
    """Every generating torque up to the controller's limit charges the pack within its charge power: at
    low speed a moderate torque returns more than a high one (the copper loss), so the limit is the first
    crossing, not the torque at the end of the curve (a full pack braking slowly, once beyond its limit)."""
    from phevsim.components import controller
    mo, inv, ba, dc = _PTTR.motor, _PTTR.inverter, _PTTR.battery, _PTTR.dcdc
    _, t_gen = controller.motor_torque_limits(mo, inv, ba, dc, soc, w, 0.0, 1.0)
    _, p_max = battery.power_limits(ba, soc)
    for t in np.linspace(0.0, t_gen, 41):
        p_in = -inverter.dc_power(inv, motor.electrical_power(mo, w, -t))
        assert p_in <= p_max * (1 + 1e-6) + 1e-6, (t, p_in, p_max)
    assume(p_chg >= 0.0)
    t_lim = controller._torque_within_power(mo, inv, w, motor.max_torque(mo, w), p_chg, -1.0)
    for t in np.linspace(0.0, t_lim, 41):
        assert -inverter.dc_power(inv, motor.electrical_power(mo, w, -t)) <= p_chg * (1 + 1e-6) + 1e-6


@PROPS
@given(w=st.floats(0.0, 12000 * RPM_TO_RADPS, **finite), frac=st.floats(0.0, 1.2, **finite),
       k_cu=st.floats(0.0, 0.2, **finite))
def test_the_generating_peak_is_the_most_the_motor_generates(w, frac, k_cu):
    """motor.generating_peak_torque (a bisection over the loss table's segments) gives the generating torque
    in [0, t_max] at which the AC side receives the most: no torque of a dense sweep does better, at any
    speed, torque range and copper loss (zero copper loss included: then the end of the range)."""
    mo = build(phevsim.load_vehicle("pttr", {"motor.copper_loss_w_per_nm2": k_cu})).motor
    t_max = frac * mo.peak_torque_nm
    t_pk = motor.generating_peak_torque(mo, w, t_max)
    assert 0.0 <= t_pk <= t_max
    best = -motor.electrical_power(mo, w, -t_pk)
    sweep = np.linspace(0.0, t_max, 2001)
    got = np.array([-motor.electrical_power(mo, w, -t) for t in sweep])
    assert best >= got.max() - 1e-9 * max(1.0, abs(got.max())), (t_pk, sweep[got.argmax()])
