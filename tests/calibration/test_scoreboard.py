"""`phevsim validate`: the scoreboard of the calibration set (figures, formulas, thesis vs original), and the
comparison with a measured log of the E&EC event driven off schedule (per-segment delays recovered).

``eec_log`` (used by tests/reporting/test_report.py too) writes a synthetic measured log: the thesis E&EC run
seen by a 10 Hz logger whose clock runs ahead of the schedule by a different delay in each segment
(SEGMENT_DELAYS), with speed noise, a +4 % current-sensor gain and a discharge-positive current,
as CSV in logger units (mph, %, A) with its channel map.
"""
import functools
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

import phevsim
from phevsim.calibration import scoreboard as sb
from phevsim.cli import app
from phevsim.events.eec import run_eec
from phevsim.events.performance import run_performance

runner = CliRunner()

# docs/spec.md, 16. Calibration set: the measured figures of the PTTR vehicle
CALIBRATION_SET = {"accel_0_60_hybrid_s": 6.4, "accel_0_60_motor_s": 11.3, "motor_speed_at_60_mph_rpm": 5439,
           "cd_range_km": 48.7, "cd_range_mi": 30.3, "cd_cs_switch_time_s": 2986, "cd_battery_energy_kwh": 15.85,
           "cd_battery_wh_per_mi": 523.1, "soc_used_period_1_pct": 36.9, "soc_used_period_2_pct": 38.9,
           "distance_mi": 102.7, "accessory_load_w": 1150, "charger_efficiency_pct": 73}

SEGMENT_DELAYS = {"to_track": 20.0, "city_highway_1": 20.0, "city_highway_2": 26.4, "city_highway_3": 33.1,
                  "key_off_soak": 33.1, "city_highway_4": 41.7, "city_highway_5": 41.7, "city_highway_6": 48.2,
                  "city_highway_7": 55.0, "from_track": 55.0}
CURRENT_GAIN = 1.04
ONE_SAMPLE = 0.1


@functools.lru_cache(maxsize=None)
def eec_run():
    """(metrics, Result) of the thesis vehicle on the E&EC event (as validate simulates it)."""
    return run_eec("thesis")


def eec_log(directory) -> tuple[Path, Path]:
    """Write the synthetic measured E&EC log (CSV) and its channel map; return their paths."""
    _, res = eec_run()
    ts = res.timeseries
    t = ts.time_s.to_numpy()
    rng = np.random.default_rng(5)
    parts = []
    for name, a, b in res.cycle.segments:
        d = SEGMENT_DELAYS[name]
        tm = np.round(np.arange(math.ceil((a + d) * 10 - 1e-6) / 10, b + d + 1e-9, 0.1), 6)
        src = tm - d
        parts.append(pd.DataFrame({
            "Time [s]": tm,
            "Speed [mph]": np.clip(np.interp(src, t, ts.speed_mph) + rng.normal(0, 0.1, tm.size), 0, None),
            "Pack current [A]": -CURRENT_GAIN * np.interp(src, t, ts.battery_current_a) + rng.normal(0, 0.5, tm.size),
            "SOC [%]": 100 * np.interp(src, t, ts.soc)}))
    log = pd.concat(parts, ignore_index=True)
    assert log["Time [s]"].is_monotonic_increasing
    directory = Path(directory)
    csv = directory / "eec_log.csv"
    log.to_csv(csv, index=False)
    cmap = directory / "eec_map.yaml"
    cmap.write_text(yaml.safe_dump({"time": {"column": "Time [s]", "unit": "s"},
                                    "channels": {"speed_mps": "Speed [mph]",
                                                 "battery_current_a": {"signal": "Pack current [A]", "scale": -1},
                                                 "soc": "SOC [%]"}}))
    return csv, cmap


def test_figures_are_the_spec_12_table():
    assert {f.key: f.measured for f in sb.FIGURES} == CALIBRATION_SET
    assert set(sb.figure_keys(sb.METRIC_SETS["all"])) == set(CALIBRATION_SET)
    assert sb.FIGURE["accessory_load_w"].group == sb.FIGURE["charger_efficiency_pct"].group == "parameter"


def test_scoreboard_formulas_on_hand_values():
    vals = {"accel_0_60_hybrid_s": 6.72, "soc_used_period_1_pct": 36.0, "cd_range_km": None, "accessory_load_w": 900}
    rows = {r["metric"]: r for r in sb.scoreboard_rows(vals)}
    r = rows["accel_0_60_hybrid_s"]
    assert r["measured"] == 6.4 and r["simulated"] == 6.72
    assert r["error"] == pytest.approx(0.32) and r["error_pct"] == pytest.approx(5.0)
    assert r["abs_error_pct"] == pytest.approx(5.0) and r["error_points"] is None
    s = rows["soc_used_period_1_pct"]
    assert s["error_points"] == pytest.approx(-0.9) and s["error_pct"] == pytest.approx(-0.9 / 36.9 * 100)
    assert sb.fmt_error(s) == "-0.90 points"
    c = rows["cd_range_km"]
    assert c["simulated"] is None and c["error_pct"] is None and c["error"] is None
    assert rows["accessory_load_w"]["error_pct"] == pytest.approx(-250 / 1150 * 100)


def _validate_json(vehicle):
    r = runner.invoke(app, ["validate", "--vehicle", vehicle, "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["vehicle"] == vehicle
    dyno = sb.dyno_check(vehicle)
    assert d["motor_dyno"]["points"] == pytest.approx(dyno["points"])
    assert (d["motor_dyno"]["inside"], d["motor_dyno"]["n_points"]) == (dyno["inside"], dyno["n_points"])
    return {row["metric"]: row for row in d["scoreboard"]}


@pytest.fixture(scope="module")
def boards():
    return {v: _validate_json(v) for v in ("thesis", "original")}


def test_validate_json_has_every_figure_and_matches_the_simulations(boards):
    th = boards["thesis"]
    assert list(th) == list(CALIBRATION_SET)
    for k, row in th.items():
        assert row["measured"] == CALIBRATION_SET[k]
        assert row["simulated"] is not None, k
        assert row["error"] == pytest.approx(row["simulated"] - row["measured"])
        assert row["error_pct"] == pytest.approx((row["simulated"] - row["measured"]) / row["measured"] * 100)
    # the values are those of the simulations the brief names, run by hand
    figs, _ = run_performance("thesis", "motor")
    assert th["accel_0_60_motor_s"]["simulated"] == pytest.approx(figs["accel_0_60_mph_s"], rel=1e-12)
    m, _ = eec_run()
    assert th["cd_range_km"]["simulated"] == pytest.approx(m["cd_range_km"], rel=1e-12)
    assert th["soc_used_period_2_pct"]["simulated"] == pytest.approx(m["soc_used_pct"][1], rel=1e-12)
    assert th["cd_cs_switch_time_s"]["simulated"] == pytest.approx(m["cd_cs_switch_time_s"], rel=1e-12)
    v = phevsim.load_vehicle("original")
    assert boards["original"]["accessory_load_w"]["simulated"] == v.accessories.load_w
    assert boards["original"]["charger_efficiency_pct"]["simulated"] == pytest.approx(100 * v.charger.efficiency)


def test_thesis_is_no_worse_than_original(boards):
    # every figure, distance driven included (both presets drive the event with its on-road driver)
    for k in CALIBRATION_SET:
        assert boards["thesis"][k]["abs_error_pct"] <= boards["original"][k]["abs_error_pct"] + 1e-9, k
    mean = {v: np.mean([r["abs_error_pct"] for r in boards[v].values()]) for v in boards}
    assert mean["thesis"] < 0.2 * mean["original"]


def test_the_dyno_check_reports_the_maps_against_the_measured_range():
    # docs/calibration.md: the thesis's tuned map lies below the dyno's 80-97 % at every point
    th = sb.dyno_check("thesis")
    assert (round(100 * th["min"], 1), round(100 * th["max"], 1), th["inside"]) == (57.3, 71.8, 0)
    assert th["n_points"] == 8 and th["measured_range"] == (0.80, 0.97)
    org = sb.dyno_check("original")
    assert org["inside"] == sum(1 for x in org["points"].values() if 0.80 <= x <= 0.97) == 6
    assert sb.dyno_check("stock") is None                                   # no motor
    assert sb.dyno_check("thesis", ["motor.efficiency_scale=1.0"])["min"] > th["min"]


def test_validate_table_output():
    r = runner.invoke(app, ["validate", "--vehicle", "original", "--set", "accessories.load_w=1150"])
    assert r.exit_code == 0, r.output
    assert "calibration-set scoreboard: original" in r.stdout
    for label in ("0-60 mph, hybrid", "motor speed at 60 mph", "CD -> CS switch", "SOC used, period 2",
                  "AC charging efficiency"):
        assert label in r.stdout
    assert "points" in r.stdout
    line = next(ln for ln in r.stdout.splitlines() if "accessory load" in ln)
    assert "+0.0 %" in line          # the override reached the parameter row
    assert "motor dyno" in r.stdout and "6 of 8 points inside" in r.stdout


@pytest.mark.parametrize("args, message", [
    (["--map", "x.yaml"], "--map: only with a measured log"),
    (["--filter", "moving_average:21"], "--filter: only with a measured log"),
    (["--set", "nosuch.field=1"], "no field 'nosuch'"),
    (["--data", "/nonexistent/log.csv"], "log.csv"),
])
def test_validate_bad_input_is_one_line_exit_2(args, message):
    r = runner.invoke(app, ["validate", *args])
    assert r.exit_code == 2, r.output
    assert message in r.output and len(r.output.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def log_files(tmp_path_factory):
    return eec_log(tmp_path_factory.mktemp("eec_log"))


def test_validate_data_recovers_each_segment_delay(log_files):
    csv, cmap = log_files
    r = runner.invoke(app, ["validate", "--vehicle", "thesis", "--data", str(csv), "--map", str(cmap), "--segments", "eec",
                            "--filter", "moving_average:3", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["cycle"] == "eec" and d["filter"] == "moving_average:3"
    segs = {s["name"]: s for s in d["alignment"]["segments"]}
    assert list(segs) == list(SEGMENT_DELAYS)
    for name, delay in SEGMENT_DELAYS.items():
        if name == "key_off_soak":
            assert segs[name]["method"] == "global"      # flat speed: keeps the global offset
            continue
        assert segs[name]["method"] == "xcorr"
        assert abs(segs[name]["offset_s"] - delay) < ONE_SAMPLE, (name, segs[name]["offset_s"], delay)
    sig = d["signals"]
    assert set(sig) == {"speed_mps", "battery_current_a", "soc"}
    assert sig["speed_mps"]["r2"] > 0.99 and sig["speed_mps"]["trace_miss_pct"] < 0.5
    assert sig["battery_current_a"]["scale"] == pytest.approx(CURRENT_GAIN, abs=0.01)
    assert abs(sig["soc"]["mean_error"]) < 0.002
    per = {s["segment"]: s for s in d["segments"]}
    assert per["city_highway_2"]["soc_used_meas_pct"] == pytest.approx(per["city_highway_2"]["soc_used_sim_pct"],
                                                                       abs=0.05)


def test_validate_data_global_and_table(log_files):
    csv, cmap = log_files
    r = runner.invoke(app, ["validate", "--data", str(csv), "--map", str(cmap), "--segments", "none", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["alignment"]["segments"] == [] and d["segments"] == []
    g = d["alignment"]["global"]["offset_s"]
    assert 20.0 - ONE_SAMPLE < g < 55.0 + ONE_SAMPLE
    # one offset cannot fit a log driven off schedule: the per-segment alignment fits it better
    assert d["signals"]["speed_mps"]["r2"] < 0.99
    r = runner.invoke(app, ["validate", "--data", str(csv), "--map", str(cmap),
                            "--segment-offset", "city_highway_3=33.0"])
    assert r.exit_code == 0, r.output
    assert "alignment of" in r.stdout and "city_highway_7" in r.stdout and "manual" in r.stdout
    assert "battery_current_a" in r.stdout
    r = runner.invoke(app, ["validate", "--data", str(csv), "--map", str(cmap), "--segment-offset", "nosuch=3"])
    assert r.exit_code == 2 and "no segment" in r.output
