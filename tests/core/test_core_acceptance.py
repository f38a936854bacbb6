"""The core acceptance checks (simulate, its summary, time series and audit), through the Python API."""
import numpy as np
import pytest

import phevsim
from phevsim.units import mph_to_mps

CD_CYCLES = ["udds", "hwfet"]


@pytest.mark.parametrize("cycle", CD_CYCLES)
def test_thesis_follows_the_trace_and_stops(sim, cycle):
    s = sim("thesis", cycle).summary
    assert s["trace_miss_pct"] <= 0.5
    assert s["stop_creep_mph"] < 0.1, "the vehicle must come to rest at every stop"
    assert s["stop_drift_mph"] < 0.1, "and stay there"
    assert abs(s["distance_km"] / s["cycle_distance_km"] - 1) <= 0.005
    assert s["cd_cs_switch_time_s"] is None and s["fuel_kg"] == 0.0, "CD from 90 % SOC: no engine"
    assert s["pedal_overlap_steps"] == 0


def test_thesis_rests_at_every_udds_stop(sim):
    r = sim("thesis", "udds")
    df = r.timeseries
    stopped = df.target_speed_mps <= 0
    # every stop interval of the cycle (>= 2 s) reaches < 0.1 mph
    edges = np.flatnonzero(np.diff(stopped.astype(int)) != 0) + 1
    bounds = np.split(np.arange(len(df)), edges)
    n = 0
    for idx in bounds:
        if stopped.iloc[idx[0]] and df.time_s.iloc[idx[-1]] - df.time_s.iloc[idx[0]] >= 2:
            n += 1
            assert df.speed_mph.iloc[idx].min() < 0.1
    assert n == r.summary["stops"] >= 10


def test_us06_runs_to_the_end(sim):
    r = sim("thesis", "us06")
    assert r.timeseries.time_s.iloc[-1] == pytest.approx(600.0, abs=0.11)
    df = r.timeseries
    driving = df.target_speed_mps > 0
    miss = driving & ((df.speed_mph - df.target_speed_mph).abs() > 2.0)
    # the reported figure is the one the driven trace shows (10 Hz samples vs the 100 Hz count)
    assert r.summary["trace_miss_pct"] == pytest.approx(100.0 * miss.sum() / driving.sum(), abs=0.5)
    assert r.summary["driving_time_s"] == pytest.approx(0.1 * driving.sum(), rel=0.01)


def test_original_driver_faults(sim):
    t = sim("thesis", "udds").summary
    o = sim("original", "udds").summary
    assert o["stop_creep_mph"] >= 0.3, "the original driver creeps at stops"
    assert o["mean_abs_speed_error_mph"] > 3 * t["mean_abs_speed_error_mph"]
    assert o["trace_miss_pct"] >= 3 * max(t["trace_miss_pct"], 0.05), "and misses the trace"


def test_motor_speed_at_60_mph():
    v = mph_to_mps(60.0)
    cyc = phevsim.Cycle("steady60", np.array([0.0, 60.0]), np.array([v, v]))
    r = phevsim.simulate("thesis", cyc, v0_mps=v, soc0=0.9)
    rpm = r.timeseries.motor_speed_rpm.iloc[-50:].mean()
    assert rpm == pytest.approx(5439, rel=0.03)


@pytest.mark.parametrize("vehicle", ["thesis", "original"])
@pytest.mark.parametrize("cycle", ["udds", "hwfet", "us06"])
def test_audit_closes(sim, vehicle, cycle):
    assert abs(sim(vehicle, cycle).summary["audit_residual_pct"]) < 0.1


def test_step_halving_converges(sim):
    a = sim("thesis", "udds", 0.01).summary
    b = sim("thesis", "udds", 0.005).summary
    for k in ("distance_km", "battery_energy_out_kwh", "battery_net_kwh"):
        assert a[k] == pytest.approx(b[k], rel=0.01), k


def test_reverse_flow_bug_visible_in_original_audit(sim):
    rows = {r.component: r for r in sim("original", "udds").audit.rows}
    assert rows["rear_differential"].efficiency_backdriven > 1.0
    assert rows["inverter"].efficiency_backdriven > 1.0
    rows = {r.component: r for r in sim("thesis", "udds").audit.rows}
    for name in ("rear_differential", "reducer", "inverter", "motor"):
        assert rows[name].efficiency_backdriven < 1.0, name


def test_step_halving_converges_with_the_engine_running(sim):
    a = sim("thesis", "udds", 0.01, 0.2).summary
    b = sim("thesis", "udds", 0.005, 0.2).summary
    assert a["fuel_kg"] > 0.5, "CS from 20 % SOC: the engine runs"
    for k in ("fuel_kg", "distance_km", "battery_net_kwh"):
        assert a[k] == pytest.approx(b[k], rel=0.01), k
