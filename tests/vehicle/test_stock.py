"""The conventional `stock` preset: engine only, gasoline, 12 V loads on an alternator."""
import functools

import numpy as np

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import phevsim
from phevsim.cli import app
from phevsim.components import alternator
from phevsim.errors import InputError
from phevsim.units import J_PER_KWH
from phevsim.events.performance import run_performance

runner = CliRunner()


@functools.lru_cache(maxsize=None)
def run(cycle, load_w=None):
    over = {} if load_w is None else {"accessories.load_w": load_w}
    return phevsim.simulate(phevsim.load_vehicle("stock", over), cycle)


def test_stock_is_data_only_and_listed():
    v = phevsim.load_vehicle("stock")
    assert v.chassis.mass_kg == 1640 and v.engine.fuel.tank_l == 59.8 and v.engine.fuel.name == "gasoline"
    assert v.accessories.supply == "alternator" and not v.controller.motor_enabled and v.controller.mode == "cs"
    assert "stock" in phevsim.vehicle.config.preset_names()


@pytest.mark.parametrize("cycle", ["udds", "hwfet", "us06"])
def test_stock_drives_on_fuel_alone_and_the_books_close(cycle):
    r = run(cycle)
    s = r.summary
    assert s["battery_net_kwh"] == 0.0 and s["soc_end"] == pytest.approx(r.timeseries.soc.iloc[0])
    assert s["fuel_kg"] > 0 and r.account("cd_distance_m") == 0.0
    assert (r.timeseries.motor_torque_nm == 0).all()
    assert abs(s["audit_residual_pct"]) < 0.1
    assert abs(s["distance_km"] / s["cycle_distance_km"] - 1) < 0.005
    if cycle != "us06":
        assert s["trace_miss_pct"] <= 0.5


def test_alternator_carries_the_accessories_from_the_engine():
    r = run("hwfet")
    rows = {x["component"]: x for x in r.audit.as_dict()["components"]}
    alt, dc = rows["alternator"], rows["dcdc"]
    assert alt["efficiency_driving"] == pytest.approx(0.60)
    assert dc["in_pos_kwh"] == 0.0 and dc["out_pos_kwh"] == pytest.approx(0.0, abs=1e-12)
    # the loads are served all the time the engine runs (the engine runs all the time the key is on)
    on_h = r.account("engine_on_s") / 3600.0
    assert r.audit.road["accessories_kwh"] == pytest.approx(0.600 * on_h, rel=0.01)
    # the engine's output covers the clutch, the alternator and, while the launch clutch slips or a
    # downshift synchronises, what spins its rotor up (J -> kWh); net flows, since a coasting downshift's
    # clutch drives the rotor (a negative flow into the clutch's input)
    rotor_kwh = r.account("engine_rotor_steps") / J_PER_KWH
    eng, clutch = rows["engine"], rows["clutch"]
    assert eng["out_pos_kwh"] + eng["out_neg_kwh"] == pytest.approx(
        clutch["in_pos_kwh"] + clutch["in_neg_kwh"] + alt["in_pos_kwh"] + rotor_kwh, rel=1e-9)


def test_more_accessory_load_burns_more_fuel():
    fuel = [run("udds", w).summary["fuel_kg"] for w in (0.0, 600.0, 1200.0)]
    assert fuel[0] < fuel[1] < fuel[2]
    # the extra fuel is at least the extra shaft energy: the engine is no better than 45 % efficient
    extra_shaft_j = 600.0 / 0.60 * run("udds").account("engine_on_s")
    assert (fuel[2] - fuel[1]) * 43.0e6 > extra_shaft_j / 0.45


@settings(max_examples=60, deadline=None)
@given(p=st.floats(0.0, 5000.0), w=st.floats(50.0, 700.0), eff=st.floats(0.3, 1.0), t_max=st.floats(0.0, 300.0))
def test_alternator_power_balance(p, w, eff, t_max):
    al = alternator.Alternator(True, eff, 2100.0)
    t = alternator.load_torque(al, p, w, t_max)
    assert 0.0 <= t <= t_max + 1e-12                         # never more than the engine's full load
    served = alternator.output_power(al, t * w)
    assert served <= min(p, 2100.0) * (1 + 1e-12) + 1e-9      # never more than asked, nor than rated
    if t < t_max:
        assert served == pytest.approx(min(p, 2100.0), rel=1e-12, abs=1e-9)
    assert t * w >= served - 1e-9   # the loss is never negative
    assert alternator.load_torque(alternator.Alternator(False, eff, 2100.0), p, w, t_max) == 0.0


@pytest.mark.parametrize("load_w", [3000.0, 9000.0, 19000.0])
def test_a_huge_accessory_load_never_makes_energy(load_w):
    """Loads beyond the alternator's rating or the engine's torque are not served: no component shows a
    negative loss, the engine stays within its efficiency, and the car still drives."""
    r = run("udds", load_w)
    rows = r.audit.as_dict()["components"]
    assert all(x["loss_kwh"] >= -1e-9 for x in rows), rows
    eng = next(x for x in rows if x["component"] == "engine")
    assert eng["efficiency_driving"] < 0.40
    assert abs(r.summary["audit_residual_pct"]) < 0.1
    assert r.summary["distance_km"] > 0.95 * r.summary["cycle_distance_km"]
    assert r.audit.road["accessories_kwh"] <= 2.1 * r.account("engine_on_s") / 3600.0 + 1e-9


def test_alternator_loads_survive_a_pack_brownout():
    """A pack at its limit browns out the DC-DC, never loads the engine carries."""
    v = phevsim.load_vehicle("thesis", {"accessories.supply": "alternator", "controller.mode": "cs"})
    r = phevsim.simulate(v, "us06", soc0=0.0)
    alt = next(x for x in r.audit.as_dict()["components"] if x["component"] == "alternator")
    assert alt["efficiency_driving"] == pytest.approx(v.alternator.efficiency, rel=1e-9)


def test_alternator_needs_the_engine():
    for mode in ("cd", "auto"):
        with pytest.raises(InputError, match=r"accessories\.supply"):
            phevsim.load_vehicle("stock", {"controller.mode": mode})
    with pytest.raises(InputError, match=r"accessories\.supply"):
        phevsim.load_vehicle("thesis", {"accessories.supply": "alternator"})     # thesis runs auto
    with pytest.raises(InputError, match=r"controller\.motor_enabled"):
        phevsim.load_vehicle("thesis", {"controller.motor_enabled": False})    # no motor, engine off in CD
    r = runner.invoke(app, ["run", "--vehicle", "stock", "--set", "controller.mode=cd"])
    assert r.exit_code == 2 and "accessories.supply" in r.output and "Traceback" not in r.output


def test_thesis_books_nothing_on_an_alternator():
    r = phevsim.simulate("thesis", "udds")
    assert r.account("alternator_in") == 0.0 and r.account("alternator_out") == 0.0


def test_stock_event_is_all_charge_sustaining_on_its_own_tank():
    from phevsim.events.eec import run_eec
    m, _ = run_eec("stock")
    assert m["cd_range_km"] == 0.0 and m["utility_factor"] == 0.0
    assert m["tank_l"] == 59.8
    assert m["uf_fuel_lge_per_100km"] == pytest.approx(m["cs_fuel_lge_per_100km"])
    assert m["total_range_km"] == pytest.approx(m["tank_lge"] / (m["cs_fuel_lge_per_100km"] / 100.0))


def test_stock_performance_engine_only():
    figs, _ = run_performance("stock", "hybrid")
    eng, _ = run_performance("stock", "engine")
    thesis_eng, _ = run_performance("thesis", "engine")
    # no motor: the hybrid variant is the engine alone; lighter than the converted car, so quicker
    assert figs["accel_0_60_mph_s"] == pytest.approx(eng["accel_0_60_mph_s"], rel=0.01)
    assert eng["accel_0_60_mph_s"] < thesis_eng["accel_0_60_mph_s"]
    assert figs["braking_60_0_mph_m"] is not None


def test_fuel_economy_keys():
    from phevsim import units
    s = run("hwfet").summary
    assert s["fuel_l_per_100km"] == pytest.approx(100 * s["fuel_l"] / s["distance_km"])
    mi, gal = s["distance_km"] / 1.609344, s["fuel_l"] / 3.785411784
    assert s["fuel_mpg"] == pytest.approx(mi / gal)
    assert units.l_per_100km_to_mpg(100 / (1.609344 * 30 / 3.785411784)) == pytest.approx(30.0)
    assert phevsim.simulate("thesis", "udds").summary["fuel_mpg"] is None   # CD: no fuel


def test_motor_only_figures_of_a_car_without_a_motor():
    with pytest.raises(InputError, match="no motor"):
        run_performance("stock", "motor")
    r = runner.invoke(app, ["performance", "--vehicle", "stock", "--mode", "motor"])
    assert r.exit_code == 2 and "no motor" in r.output
    r = runner.invoke(app, ["calibrate", "eec", "--vehicle", "stock"])
    assert r.exit_code == 2 and "no motor" in r.output


def test_stock_scoreboard_and_four_cycle():
    from phevsim.events.eec import four_cycle
    from phevsim.calibration.scoreboard import simulate_figures
    run_ = simulate_figures("stock", groups=("performance", "steady"))
    assert run_.values["accel_0_60_motor_s"] is None and run_.values["accel_0_60_hybrid_s"] > 0
    assert run_.values["motor_speed_at_60_mph_rpm"] is None
    fc = four_cycle("stock")
    assert fc["cd_electric_wh_per_km"] is None and all(c["cd_electric_wh_per_km"] is None for c in fc["cycles"])
    assert fc["cs_fuel_lge_per_100km"] > 0
    r = runner.invoke(app, ["four-cycle", "--vehicle", "stock"])
    assert r.exit_code == 0, r.output


# ---- engine braking with deceleration fuel cut-off (engine.engine_braking, off in every preset) ------
@functools.lru_cache(maxsize=None)
def _eb(vehicle, cycle, on):
    ov = {"engine.engine_braking": on}
    if vehicle == "thesis":
        ov["controller.mode"] = "cs"
    return phevsim.simulate(phevsim.load_vehicle(vehicle, ov), cycle, soc0=0.4)


@pytest.mark.parametrize("vehicle, cycle", [("stock", "udds"), ("stock", "hwfet"), ("thesis", "udds")])
def test_engine_braking_cuts_fuel_and_keeps_the_books(vehicle, cycle):
    off, on = _eb(vehicle, cycle, False), _eb(vehicle, cycle, True)
    ts = on.timeseries
    braking = (ts.engine_on > 0) & (ts.engine_torque_nm < -1e-9)
    assert braking.mean() > 0.03, "the engine brakes on a closed throttle"
    assert (off.timeseries.engine_torque_nm >= 0).all()
    # the fuel is cut whenever the engine brakes (the thesis has no alternator: exactly zero)
    if vehicle == "thesis":
        assert (ts.fuel_rate_gps[braking] == 0.0).all()
    # only above the resume speed, never below
    resume = on.vehicle.engine.fuel_cutoff_resume_rpm
    assert (ts.engine_speed_rpm[braking] >= resume * 0.97).all()
    assert on.summary["fuel_l"] < off.summary["fuel_l"]
    assert on.summary["trace_miss_pct"] <= off.summary["trace_miss_pct"] + 0.5
    audit = on.audit.as_dict()
    assert abs(audit["audit_residual_pct"]) < 1e-6
    assert all(r["loss_kwh"] >= -1e-9 for r in audit["components"])
    eng = [r for r in audit["components"] if r["component"] == "engine"][0]
    assert eng["loss_kwh"] > 0.0 and eng["out_neg_kwh"] < 0.0   # the driveline turned the engine


def test_engine_braking_takes_from_regeneration_in_a_hybrid():
    """In CS the engine's braking comes first; regeneration gets the rest of the brake demand, so the
    pack recovers less: fuel and battery energy move in opposite directions."""
    off, on = _eb("thesis", "udds", False), _eb("thesis", "udds", True)
    assert on.summary["battery_net_kwh"] > off.summary["battery_net_kwh"]


def test_engine_braking_never_lengthens_a_stop():
    """The engine's braking is taken off the brake demand, and a braking downshift's torque cut does not
    reduce it, so a full-pedal stop is no longer with engine braking than without."""
    for vehicle, mode in (("thesis", "hybrid"), ("stock", "engine")):
        off, _ = run_performance(vehicle, mode)
        on, _ = run_performance(vehicle, mode, {"engine.engine_braking": True})
        assert on["braking_60_0_mph_m"] <= off["braking_60_0_mph_m"] + 0.05


def test_fuel_cutoff_resume_speed_must_exceed_idle():
    with pytest.raises(InputError, match="--set: engine: .*fuel_cutoff_resume_rpm .* must be above idle_speed_rpm"):
        phevsim.load_vehicle("stock", {"engine.fuel_cutoff_resume_rpm": 500, "engine.engine_braking": True})
    # without engine braking the resume speed plays no part: a higher idle alone is accepted
    assert phevsim.load_vehicle("thesis", {"engine.idle_speed_rpm": 1200}).engine.idle_speed_rpm == 1200


def _shifts(ts, t0, t1):
    g = ts.gear.values[(ts.time_s.values >= t0) & (ts.time_s.values < t1)]
    return int(np.count_nonzero(np.diff(g)))


# the stock car these shift-logic figures were measured on: before the complete model (launch clutch, no
# engine braking) with the converted car's pedal map and its linear shift schedule
CLUTCH_STOCK = {"advancements.complete_model": False, "controller.pedal_exponent": 1.46,
                "transmission.upshift_pedal_exponent": 1.0, "chassis.parasitic_drag_n": 0.0,
                "traction.front_weight_fraction": 0.56, "engine.torque_response_s": 0.0}
# the shift logic before the schedule's pedal hysteresis, the shift-back guard and the load-dependent cut
# (and before the downshift synchronisation)
OLD_SHIFTING = {"transmission.downshift_pedal_offset": 0.0, "transmission.anti_hunting": False,
                "transmission.shift_torque_cut_light": 0.9, "transmission.downshift_sync": False}


@functools.lru_cache(maxsize=None)
def _cruise_with_converter(new_logic):
    old = {} if new_logic else OLD_SHIFTING
    _, r = run_performance("stock", "engine", {**CLUTCH_STOCK, "torque_converter.enabled": True, **old})
    return r.timeseries


def test_steady_cruise_does_not_hunt_between_gears():
    """The stock car with its converter at a steady 50 and 60 mph (the performance cycle's holds before
    the pass and the stop): with the earlier shift logic it hunts 4 <-> 5 every 1-2 s (the upshift
    lowers the wheel force at the pedal, the driver presses, the pressed pedal calls the downshift);
    now it settles."""
    from phevsim.events.performance import event_times, performance_cycle
    _, t_pass, t_stop = event_times(performance_cycle())
    windows = [(t_pass - 14.0, t_pass - 2.0), (t_stop - 14.0, t_stop - 2.0)]   # before the driver sees the step
    assert [_shifts(_cruise_with_converter(True), *w) for w in windows] == [0, 0]
    assert all(_shifts(_cruise_with_converter(False), *w) >= 4 for w in windows)


def _hwfet_shifts(over):
    return _shifts(phevsim.simulate(phevsim.load_vehicle("stock", {**CLUTCH_STOCK, **over}), "hwfet").timeseries,
                   0.0, 1e9)


def test_each_remedy_calms_the_highway_cycle():
    """CHANGELOG.md, round 3, shift busyness: stock HWFET shifts with each remedy on its own, and with all."""
    old = _hwfet_shifts(OLD_SHIFTING)
    guard_only = _hwfet_shifts({**OLD_SHIFTING, "transmission.anti_hunting": True})
    cut_only = _hwfet_shifts({**OLD_SHIFTING, "transmission.shift_torque_cut_light": 0.3})
    shipped = _hwfet_shifts({})
    assert (old, guard_only, cut_only, shipped) == (376, 163, 337, 98)
    # the production car (its own pedal map and fuel-economy schedule, the converter): fewer still
    assert _shifts(run("hwfet").timeseries, 0.0, 1e9) <= 80   # (70 measured)


def _shift_backs(ts, within_s=2.5):
    """Gear changes undone within ``within_s`` (n -> m -> n, both in gear)."""
    g, t = ts.gear.values, ts.time_s.values
    idx = np.nonzero(np.diff(g))[0]
    return sum(1 for a, b in zip(idx[:-1], idx[1:])
               if g[a] > 0 and g[a + 1] > 0 and g[b + 1] == g[a] and t[b] - t[a] < within_s)


def test_the_thesis_in_cs_no_longer_shifts_back_on_the_highway():
    """CHANGELOG.md, round 3, shift busyness: the thesis in CS on HWFET, 42 shifts (11 undone within 2.5 s)
    with the earlier shift logic, 18 (none undone) now."""
    def hwfet(over):
        return phevsim.simulate(phevsim.load_vehicle("thesis", {"controller.mode": "cs", **over}), "hwfet").timeseries
    new, old = hwfet({}), hwfet(OLD_SHIFTING)
    assert (_shifts(new, 0.0, 1e9), _shift_backs(new)) == (18, 0)
    assert (_shifts(old, 0.0, 1e9), _shift_backs(old)) == (42, 11)
