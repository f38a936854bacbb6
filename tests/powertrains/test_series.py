"""The series hybrid (preset ``series``, components/generator.py): the engine drives the generator on
the bus and never the wheels; the audit closes in charge depleting and charge sustaining; the power
follower sustains the charge; the genset runs on its operating line within the engine's limits."""
import numpy as np
import pytest

import phevsim
from phevsim.components import generator
from phevsim.errors import InputError
from phevsim.events.metrics import net_energy_change_kwh
from phevsim.units import RPM_TO_RADPS
from phevsim.vehicle.pack import build

DT = 0.02


@pytest.fixture(scope="module")
def series():
    return phevsim.load_vehicle("series")


def _row(r, name):
    return next(x for x in r.audit.as_dict()["components"] if x["component"] == name)


@pytest.mark.parametrize("cycle", ["udds", "hwfet", "us06"])
@pytest.mark.parametrize("soc0", [0.9, 0.2])
def test_the_audit_closes_and_the_engine_never_drives_the_wheels(series, cycle, soc0):
    r = phevsim.simulate(series, cycle, soc0=soc0, dt_s=DT)
    s, ts = r.summary, r.timeseries
    assert abs(s["audit_residual_pct"]) < 1e-6
    assert (ts.gear == 0).all()
    for name in ("clutch", "transmission", "front_differential"):
        row = _row(r, name)
        assert row["in_pos_kwh"] == 0.0 and row["out_pos_kwh"] == 0.0, row
    gen = _row(r, "generator")
    on = ts.engine_on == 1
    if soc0 == 0.9:   # charge depleting throughout: electric only, the genset off
        assert s["fuel_kg"] == 0.0 and not on.any() and gen["in_pos_kwh"] == 0.0
    else:             # charge sustaining from the start: the genset charges toward the target
        assert s["fuel_kg"] > 0.0 and on.all()
        assert gen["efficiency_driving"] == pytest.approx(series.generator.efficiency, rel=1e-9)
        assert gen["loss_kwh"] > 0.0
        assert s["soc_end"] > soc0
        # the engine's work is the generator's shaft energy and its rotor's change, nothing reaches the driveline
        assert ts.generator_power_kw.max() <= series.generator.max_power_kw * (1 + 1e-9)
    assert r.summary["battery_limit_clipped_s"] == 0.0


@pytest.mark.parametrize("cycle", ["udds", "hwfet", "us06"])
def test_a_cs_run_from_the_target_ends_charge_balanced(series, cycle):
    v = phevsim.load_vehicle("series", {"controller.mode": "cs"})
    r = phevsim.simulate(v, cycle, soc0=v.controller.cs_target_soc, dt_s=DT)
    s = r.summary
    nec = net_energy_change_kwh(v, s["soc_start"], s["soc_end"])
    assert abs(100.0 * nec / s["fuel_energy_kwh"]) <= 1.0          # SAE J1711's tolerance
    assert r.timeseries.soc.min() >= v.controller.cs_soc_floor
    assert s["trace_miss_pct"] < 1.0


def test_the_genset_runs_within_the_engines_limits_and_on_its_line(series):
    r = phevsim.simulate(series, "us06", soc0=0.2, dt_s=DT, output_dt_s=DT)
    ts = r.timeseries
    en = build(series).engine
    on = ts.engine_on == 1
    w = ts.engine_speed_rpm[on].to_numpy() * RPM_TO_RADPS
    t = ts.engine_torque_nm[on].to_numpy()
    assert w.min() >= en.idle_radps - 1e-9 and w.max() <= en.max_radps + 1e-9
    wot = np.interp(w, en.w0 + en.dw * np.arange(len(en.wot_nm)), en.wot_nm)
    assert (t <= wot + 1e-6).all()
    # the speed changes at most at the genset's rate
    rate = np.abs(np.diff(ts.engine_speed_rpm[on].to_numpy())) / DT
    assert rate.max() <= series.generator.speed_rate_rpm_per_s * (1 + 1e-6)
    # at a steady request the engine sits at the line's speed for the shaft power it gives
    gn = build(series).generator
    p_sh = ts.generator_power_kw[on].to_numpy() * 1e3 / gn.efficiency
    line = np.interp(p_sh, gn.line_dp * np.arange(len(gn.line_w)), gn.line_w)
    steady = np.abs(np.gradient(ts.engine_speed_rpm[on].to_numpy())) < 1e-9
    assert steady.sum() > 100
    assert np.allclose(w[steady], line[steady], rtol=0.02)


def test_the_operating_line_is_the_least_fuel_speed(series):
    """At each shaft power the line's speed burns no more than any other speed the torque margin allows."""
    en = build(series).engine
    gn = build(series).generator
    assert (np.diff(gn.line_w) >= 0.0).all() and gn.line_w[0] == pytest.approx(en.idle_radps)
    from phevsim.components import engine
    for i in (10, 30, 50):
        p = i * gn.line_dp
        w_line = gn.line_w[i]
        best = engine.fuel_rate(en, w_line, p / w_line)
        for w in np.linspace(en.idle_radps, en.max_radps * 0.98, 50):
            t = p / w
            if t <= generator.TORQUE_MARGIN * engine.max_torque(en, w):
                assert engine.fuel_rate(en, w, t) >= best * (1 - 0.01)


def test_the_eec_closes_and_its_cs_part_ends_near_the_target(series):
    from phevsim.events.eec import run_eec
    metrics, res = run_eec(series, dt_s=0.1)
    s, ts = res.summary, res.timeseries
    assert abs(s["audit_residual_pct"]) < 1e-6
    assert s["cd_cs_switch_time_s"] is not None
    cs = ts[ts["mode"] == 1]
    assert cs.soc.min() >= series.controller.cs_soc_floor
    assert abs(ts.soc.iloc[-1] - series.controller.cs_target_soc) <= 0.03
    # the event's figures: the genset burns its fuel in CS, the CD range is a part of the distance driven,
    # and the generator's row gives the bus its shaft power at the generator's efficiency
    assert 0.0 < metrics["cd_range_km"] < metrics["distance_km"]
    assert metrics["cs_fuel_l"] > 10.0 * metrics["cd_fuel_l"] >= 0.0
    row = {r["component"]: r for r in res.audit.as_dict()["components"]}["generator"]
    assert row["in_pos_kwh"] > 1.0
    assert row["efficiency_driving"] == pytest.approx(series.generator.efficiency, rel=1e-9)


def test_series_rules_are_one_line_errors():
    with pytest.raises(InputError, match=r"generator\.enabled .*dcdc"):
        phevsim.load_vehicle("series", {"accessories.supply": "alternator", "controller.mode": "cs"})
    with pytest.raises(InputError, match=r"generator\.max_power_kw is 0"):
        phevsim.load_vehicle("series", {"generator.max_power_kw": 0.0})
    with pytest.raises(InputError, match=r"generator\.efficiency, generator\.speed_rate_rpm_per_s, "
                                         r"generator\.soc_recovery_s are not given") as e:
        phevsim.load_vehicle("pttr", {"generator.enabled": True, "generator.max_power_kw": 50.0})
    assert "\n" not in str(e.value)


def test_every_other_preset_has_no_generator():
    for name in ("pttr", "thesis", "original", "stock"):
        assert not build(phevsim.load_vehicle(name)).generator.enabled
