"""The E&EC event, CD -> CS, thermal, faults, metrics, UF curves and unit conversions."""
import functools
import json

import pytest

import phevsim
from phevsim import units
from phevsim.events.eec import four_cycle, run_eec
from phevsim.events.metrics import utility_factor, uf_weighted


@functools.lru_cache(maxsize=None)
def eec(vehicle="thesis", fault=None, trailer=True):
    return run_eec(vehicle, fault=fault, trailer=trailer)


def test_calibrated_figures_in_band():
    m, _ = eec()
    assert m["cd_range_km"] == pytest.approx(48.7, rel=0.03)
    assert m["cd_battery_energy_kwh"] == pytest.approx(15.85, rel=0.03)
    assert m["soc_used_pct"][0] == pytest.approx(36.9, abs=3.0)
    assert m["soc_used_pct"][1] == pytest.approx(38.9, abs=3.0)
    assert m["cd_fuel_l"] == 0.0
    assert len(m["soc_used_pct"]) == 7


def test_thesis_no_overtemperature_and_follows_the_trace():
    m, _ = eec()
    assert m["motor_derated_s"] == 0 and m["motor_shutdowns"] == 0
    assert m["trace_miss_pct_per_period"][0] <= 0.5
    assert m["trace_miss_pct_per_period"][6] <= 1.0


def test_original_overheats_and_misses_the_trace():
    o, ro = eec("original")
    t, _ = eec()
    assert o["motor_derated_s"] > 0 or o["motor_shutdowns"] > 0
    assert ro.timeseries.motor_derate.min() < 1.0
    assert o["trace_miss_pct"] >= 3 * max(t["trace_miss_pct"], 0.05)


def test_cs_behaviour():
    m, r = eec()
    df = r.timeseries
    sw = m["cd_cs_switch_time_s"]
    assert sw is not None
    assert df[df.time_s < sw - 1].engine_on.sum() == 0, "engine off in CD"
    cs = df[(df.time_s > sw + 5) & (df.key == 2)]
    assert cs.engine_on.mean() > 0.99, "engine runs in CS (idles at stops)"
    assert df.soc.min() >= 0.19
    assert 0.36 <= df.soc.iloc[-1] <= 0.41, "charged toward the CS target"
    stopped = cs[(cs.speed_mps < 0.01)]
    assert (stopped.engine_speed_rpm.between(700, 800)).mean() > 0.95, "idles at stops"


def test_key_off_soak():
    m, r = eec()
    df = r.timeseries
    name, a, b = r.cycle.segments[4]
    assert name == "key_off_soak"
    off = df[(df.time_s > a + 2) & (df.time_s < b - 10)]
    assert (off.key == 0).all()
    assert (off.accessory_power_kw == 0).all() and (off.motor_torque_nm == 0).all()
    assert (off.engine_on == 0).all()
    assert off.motor_temp_c.iloc[-1] < off.motor_temp_c.iloc[0], "thermal states cool"


def test_fault_disables_motor_until_next_key_cycle():
    m, r = eec(fault="inverter@7922")
    df = r.timeseries
    assert df.time_s.iloc[-1] == pytest.approx(r.cycle.duration_s, abs=0.2), "the event completes"
    next_key_off = min(a for n, a, b in r.cycle.segments if a > 7922)
    during = df[(df.time_s >= 7922.1) & (df.time_s < next_key_off)]
    assert (during.motor_torque_nm == 0).all() and (during.motor_available == 0).all()
    assert m["motor_fault_s"] > 1000
    after = df[df.time_s > next_key_off + 60]
    assert (after.motor_torque_nm != 0).any(), "back after the key cycle"
    m2, r2 = run_eec("thesis", fault="inverter@7922!")
    late = r2.timeseries[r2.timeseries.time_s >= 7922.1]
    assert (late.motor_torque_nm == 0).all(), "with '!' it stays off for the rest of the event"


def test_audit_closes_over_the_event():
    m, _ = eec()
    assert abs(m["audit_residual_pct"]) < 0.1


def test_trailer_option():
    with_t, _ = eec()
    without, _ = eec(trailer=False)
    assert without["cd_range_km"] > with_t["cd_range_km"] * 1.1


def test_utility_factor_curves():
    assert utility_factor(10) == pytest.approx(0.228, abs=0.002)
    assert utility_factor(30) == pytest.approx(0.523, abs=0.002)
    assert utility_factor(50) == pytest.approx(0.689, abs=0.002)
    assert 0 < utility_factor(30, "multiday") < 1
    assert utility_factor(0) == 0.0
    assert uf_weighted(0.25, 4.0, 8.0) == pytest.approx(7.0)


def test_energy_units():
    assert units.KWH_PER_LGE == pytest.approx(8.90, abs=0.005)
    # E85 as configured: about 6.33 kWh per litre, so the 34.2 L tank holds about 24.3 Lge
    f = phevsim.load_vehicle("thesis").engine.fuel
    kwh_per_l = f.lower_heating_value_j_per_kg * f.density_kg_per_l / units.J_PER_KWH
    assert kwh_per_l == pytest.approx(6.33, abs=0.02)
    assert 34.2 * kwh_per_l / units.KWH_PER_LGE == pytest.approx(24.3, abs=0.1)


def test_four_cycle_runs():
    r = four_cycle("thesis")
    assert [c["cycle"] for c in r["cycles"]] == ["505", "hwfet", "us06_city", "us06_highway"]
    assert sum(c["weight"] for c in r["cycles"]) == pytest.approx(1.0)
    assert r["cd_electric_wh_per_km"] > 100 and r["cs_fuel_lge_per_100km"] > 3


def test_on_road_driver_bias_drives_the_measured_share_of_the_schedule():
    from phevsim.events.eec import EEC_DRIVER_SPEED_BIAS_PCT, EVENT_SCHEDULE_MI, MEASURED_DISTANCE_MI
    m, r = eec()
    assert r.vehicle.driver.speed_bias_pct == EEC_DRIVER_SPEED_BIAS_PCT
    ratio = m["distance_km"] / m["cycle_distance_km"]
    assert ratio == pytest.approx(MEASURED_DISTANCE_MI / EVENT_SCHEDULE_MI, abs=2e-4)   # tuned, residual ~0


def test_eec_driver_bias_is_a_default_the_user_can_override():
    from phevsim.events.eec import eec_vehicle
    assert eec_vehicle("thesis").driver.speed_bias_pct < 0
    assert eec_vehicle("thesis", {"driver.speed_bias_pct": 0.0}).driver.speed_bias_pct == 0.0
    assert eec_vehicle("thesis", {"driver.speed_bias_pct": -2.5}).driver.speed_bias_pct == -2.5
    m0, r0 = run_eec("thesis", {"driver.speed_bias_pct": 0.0})
    # an unbiased driver drives the schedule itself (to 0.05 %) and still follows it
    assert m0["distance_km"] / m0["cycle_distance_km"] == pytest.approx(1.0, abs=5e-4)
    assert r0.summary["trace_miss_pct"] <= 0.5


def test_shipped_eec_calibration_hits_its_targets():
    """The tuned values in the presets reproduce what docs/calibration.md says they were tuned to."""
    from phevsim.calibration import calibrate as cal
    with_t = cal.cd_wh_per_mi("thesis", trailer=True)
    without = cal.cd_wh_per_mi("thesis", trailer=False)
    assert with_t == pytest.approx(cal.MEASURED_CD_WH_PER_MI_TRAILER, rel=2e-3)
    assert with_t / without == pytest.approx(cal.MEASURED_CD_WH_PER_MI_TRAILER / cal.PROJECTED_CD_WH_PER_MI_NO_TRAILER,
                                             rel=2e-3)
    m, _ = eec()
    assert m["cd_battery_energy_kwh"] == pytest.approx(cal.MEASURED_CD_BATTERY_KWH, rel=2e-3)


def test_dyno_point_residual_is_the_maps():
    """The dyno check is the chain the simulation uses (the interpolated map, then the inverter) at the
    dyno's points; the loss model when motor.use_loss_map is on."""
    import numpy as np
    import phevsim
    from phevsim.calibration.calibrate import dyno_point_efficiencies
    from phevsim.components.motor import efficiency_map, loss_model_w
    d = dyno_point_efficiencies("thesis")
    v = phevsim.load_vehicle("thesis")
    assert len(d["points"]) == 8 and d["min"] <= d["max"] < 1.0
    w = 2000 * np.pi / 30
    exact = float(efficiency_map(v.motor, w, 50.0)) * v.inverter.efficiency
    assert d["points"]["2000rpm_50Nm"] == pytest.approx(exact, abs=0.01)   # the table's interpolation only
    lm = dyno_point_efficiencies("thesis", {"motor.use_loss_map": True})
    p_mech = 50.0 * w
    assert lm["points"]["2000rpm_50Nm"] == pytest.approx(
        p_mech / ((p_mech + float(loss_model_w(v.motor, w, 50.0))) / v.inverter.efficiency), rel=1e-3)
    # a more efficient map moves every point up
    up = dyno_point_efficiencies("thesis", {"motor.efficiency_scale": 0.95})
    assert all(up["points"][k] > d["points"][k] for k in d["points"])


@pytest.fixture(scope="module")
def energy():
    from typer.testing import CliRunner

    from phevsim.cli import app
    r = CliRunner().invoke(app, ["calibrate", "energy", "--json"])
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def test_calibrate_energy_breakdown_of_the_cd_driving(energy):
    """docs/calibration.md, "Why the motor map is scaled": the figures quoted there."""
    b = energy["cd_drive"]
    assert b["wh_per_mi"] == pytest.approx(523.1, abs=0.5)                 # the calibrated figure
    assert energy["no_trailer_wh_per_mi"] == pytest.approx(434.7, abs=0.5)
    assert abs(b["audit_residual_pct"]) < 1e-6
    assert b["positive_tractive_wh_per_km"] == pytest.approx(226.0, abs=0.5)
    assert b["motor_loss_wh_per_mi"] == pytest.approx(148.9, abs=0.5)
    assert b["friction_brakes_wh_per_mi"] < 1.0                           # nearly all braking regenerates
    assert b["motor_inverter_efficiency_motoring"] == pytest.approx(0.695, abs=0.001)
    # the pack's net energy = what the inverter drew - what it returned + the DC-DC's input + the wiring's loss
    bus = (b["motor_bus_wh_per_mi"] - b["regen_to_bus_wh_per_mi"] + b["accessories_wh_per_mi"]
           + b["dcdc_loss_wh_per_mi"] + b["hv_wiring_loss_wh_per_mi"])
    assert bus == pytest.approx(b["wh_per_mi"], rel=1e-9)
    assert b["regen_to_bus_wh_per_mi"] < b["regen_at_wheels_wh_per_mi"]    # regeneration loses on its way


def test_the_breakdown_books_the_wiring():
    from phevsim.calibration.calibrate import cd_energy_breakdown
    b = cd_energy_breakdown("thesis", {"battery.bus_resistance_ohm": 0.05})
    assert b["hv_wiring_loss_wh_per_mi"] > 5.0
    bus = (b["motor_bus_wh_per_mi"] - b["regen_to_bus_wh_per_mi"] + b["accessories_wh_per_mi"]
           + b["dcdc_loss_wh_per_mi"] + b["hv_wiring_loss_wh_per_mi"])
    assert bus == pytest.approx(b["wh_per_mi"], rel=1e-9)


def test_calibrate_energy_sensitivities_have_the_physical_sign(energy):
    base = energy["cd_drive"]["wh_per_mi"]
    d = {s["change"]: s for s in energy["sensitivity"]}
    for s in d.values():
        assert s["delta_wh_per_mi"] == pytest.approx(s["wh_per_mi"] - base)
    caps = [d[k]["wh_per_mi"] for k in ("no regeneration", "regeneration capped at 30 %",
                                        "regeneration capped at 50 % of the generating torque")]
    assert caps[0] > caps[1] > caps[2] > base                              # less regeneration, more energy
    assert d["motor map unscaled (efficiency_scale 1.0)"]["delta_wh_per_mi"] == pytest.approx(-111.5, abs=0.5)
    for k in ("rolling coefficient 0.011 (+0.001)", "accessories 1400 W (+250 W)", "HV wiring 0.05 ohm",
              "inverter 90 %", "drag coefficient 0.32", "mass +100 kg"):
        assert d[k]["delta_wh_per_mi"] > 0.0, k                            # more loss or load, more energy


def test_the_dyno_consistent_set_keeps_the_measured_energies(energy):
    """docs/calibration.md: the complete model (pttr) is the dyno-consistent calibration: its motor inside the
    dyno's range, the measured CD energies kept, at the cost of the friction brakes' and the parasitic drag's share."""
    a = energy["dyno_consistent_set"]
    assert a["vehicle"] == "pttr"
    assert a["cd_drive"]["wh_per_mi"] == pytest.approx(523.1, abs=0.5)
    assert a["no_trailer_wh_per_mi"] == pytest.approx(434.7, abs=0.5)
    assert 0.80 - 1e-6 <= a["dyno_min"] <= a["dyno_max"] <= 0.97           # inside the dyno's range
    assert energy["dyno"]["max"] < 0.80                                    # the thesis's map is not
    assert a["cd_drive"]["motor_inverter_efficiency_motoring"] > 0.85
    assert a["cd_drive"]["positive_tractive_wh_per_km"] == pytest.approx(250.3, abs=0.5)
    assert a["cd_drive"]["friction_brakes_wh_per_mi"] == pytest.approx(80.8, abs=0.5)