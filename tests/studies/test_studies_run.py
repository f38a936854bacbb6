"""Studies through the dask pipeline (in-process workers): the table equals phevsim's own runs, failed
samples are recorded, and the analyses give known answers."""
import copy
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

import phevsim
from phevsim.studies import StudyError, load_results, run_study
from phevsim.studies.analysis import pareto_mask
from phevsim.studies.events import ishigami_indices

from entry_point import cli
from studies_common import COMPARED, UDDS_STUDY, client  # noqa: F401


@pytest.fixture(scope="module")
def udds(client, tmp_path_factory):  # noqa: F811
    out = tmp_path_factory.mktemp("udds") / "out"
    return run_study(copy.deepcopy(UDDS_STUDY), client=client, out=out)


def test_the_table_has_one_row_per_sample_with_every_column(udds):
    t = udds.table
    assert list(t.columns) == ["sample", *UDDS_STUDY["inputs"], *UDDS_STUDY["outputs"], "status", "error",
                               "run_time_s", "worker"]
    assert list(t["sample"]) == list(range(24)) and (t["status"] == "ok").all() and t["error"].isna().all()
    assert (t["run_time_s"] > 0).all() and t["worker"].str.startswith("inproc://").all()
    assert len(set(t["worker"])) == 2
    assert load_results(udds.out_dir)[COMPARED].equals(t[COMPARED])
    assert (udds.out_dir / "results.parquet").exists() and (udds.out_dir / "_analysis" / "report.html").exists()


def test_samples_equal_phevsim_simulate_and_phevsim_run(udds):
    t = udds.table
    rng = np.random.default_rng(0)
    for i in rng.choice(len(t), 3, replace=False):
        row = t.iloc[int(i)]
        ov = {p: float(row[p]) for p in UDDS_STUDY["inputs"]}
        s = phevsim.simulate(phevsim.load_vehicle("thesis", ov), "udds", dt_s=0.1, soc0=0.9).summary
        for o in UDDS_STUDY["outputs"]:
            assert row[o] == s[o.split(".", 1)[1]], o
    row = t.iloc[5]
    args = ["run", "--vehicle", "thesis", "--cycle", "udds", "--dt", "0.1", "--soc0", "0.9", "--json"]
    for p in UDDS_STUDY["inputs"]:
        args += ["--set", f"{p}={float(row[p])!r}"]
    rc, out, err = cli(*args)
    assert rc == 0, err
    s = json.loads(out)
    for o in UDDS_STUDY["outputs"]:
        assert row[o] == s[o.split(".", 1)[1]], o


def test_a_rule_breaking_sample_is_recorded_failed_and_the_study_goes_on(client, tmp_path):  # noqa: F811
    d = copy.deepcopy(UDDS_STUDY)
    d["events"] = [{"type": "cycle", "cycle": "505", "dt_s": 0.1}]
    d["outputs"] = ["505.electric_wh_per_km"]
    d["inputs"] = {"inverter.efficiency": {"low": 0.9, "high": 1.1},
                   "transmission.full_pedal_upshift_rpm": {"low": 5000, "high": 7000}}
    d["sampling"] = {"method": "lhs", "samples": 12, "seed": 2}
    r = run_study(d, client=client, out=tmp_path / "o")
    t = r.table
    over = (t["inverter.efficiency"] > 1.0)
    red_line = phevsim.load_vehicle("thesis").engine.max_speed_rpm
    rule = t["transmission.full_pedal_upshift_rpm"] > red_line
    bad = over | rule
    assert bad.any() and (~bad).any()
    assert (t.loc[bad, "status"] == "failed").all() and (t.loc[~bad, "status"] == "ok").all()
    assert t.loc[bad, "505.electric_wh_per_km"].isna().all() and t.loc[~bad, "505.electric_wh_per_km"].notna().all()
    for _, row in t[bad].iterrows():
        assert "inverter.efficiency" in row["error"] or "red line" in row["error"], row["error"]
        assert "\n" not in row["error"]
    assert r.failed == int(bad.sum())


def test_monte_carlo_statistics_and_convergence(client, tmp_path):  # noqa: F811
    d = copy.deepcopy(UDDS_STUDY)
    d["events"] = [{"type": "cycle", "cycle": "505", "dt_s": 0.1}]
    d["outputs"] = ["505.electric_wh_per_km"]
    d["inputs"] = {"chassis.mass_kg": {"dist": "normal", "mean": 2250, "sd": 60},
                   "chassis.rolling_coefficient": {"dist": "triangular", "low": 0.008, "mode": 0.010, "high": 0.012}}
    d["sampling"] = {"method": "random", "samples": 30, "seed": 5}
    d["analysis"] = ["monte_carlo"]
    d["monte_carlo"] = {"percentiles": [10, 90]}
    r = run_study(d, client=client, out=tmp_path / "o")
    mc = r.analyses["monte_carlo"]["505.electric_wh_per_km"]
    x = r.table["505.electric_wh_per_km"].to_numpy()
    assert mc["n"] == 30 and mc["mean"] == pytest.approx(x.mean()) and mc["std"] == pytest.approx(x.std(ddof=1))
    assert mc["p10"] == pytest.approx(np.percentile(x, 10)) and mc["p90"] == pytest.approx(np.percentile(x, 90))
    assert mc["ci95_high"] - mc["mean"] == pytest.approx(1.96 * x.std(ddof=1) / math.sqrt(30))
    assert [c["n"] for c in mc["convergence"]] == [10, 20, 30]
    assert mc["convergence"][0]["mean"] == pytest.approx(x[:10].mean())
    assert mc["std"] > 0
    assert (r.out_dir / "_analysis" / "plots" / "monte_carlo_convergence.png").exists()
    assert "Monte Carlo" in (r.out_dir / "_analysis" / "report.html").read_text()
    assert (r.out_dir / "_analysis" / "monte_carlo.csv").exists() and (r.out_dir / "_analysis" / "analysis.json").exists()
    assert len(pd.read_parquet(r.out_dir)) == 30


def test_pareto_mask_against_brute_force():
    rng = np.random.default_rng(3)
    a, b = rng.random(60), rng.random(60)
    a[5], b[5] = a[4], b[4]           # a point given twice
    for sense in (("min", "min"), ("min", "max"), ("max", "max")):
        sa = a if sense[0] == "min" else -a
        sb = b if sense[1] == "min" else -b
        brute = np.array([not np.any((sa <= sa[i]) & (sb <= sb[i]) & ((sa < sa[i]) | (sb < sb[i])))
                          for i in range(60)])
        assert np.array_equal(pareto_mask(a, b, sense), brute)


def test_ishigami_sobol_indices_are_the_known_ones(client, tmp_path):  # noqa: F811
    pi = math.pi
    d = {"name": "ishigami", "events": [{"type": "ishigami"}], "outputs": ["ishigami.y"],
         "inputs": {x: {"low": -pi, "high": pi} for x in ("x1", "x2", "x3")},
         "sampling": {"samples": 1024, "seed": 1}, "analysis": ["sobol"]}
    r = run_study(d, client=client, out=tmp_path / "o")
    assert len(r.table) == 1024 * 5 and (r.table["status"] == "ok").all()
    si = r.analyses["sobol"]["ishigami.y"]
    known = ishigami_indices(7.0, 0.1)
    assert [round(v, 3) for v in known["S1"]] == [0.314, 0.442, 0.0]
    assert [round(v, 3) for v in known["ST"]] == [0.558, 0.442, 0.244]
    for k in ("S1", "ST"):
        for got, want in zip(si[k], known[k]):
            assert abs(got - want) <= 0.05, (k, si[k], known[k])


def test_a_parameter_that_cannot_move_the_output_has_a_zero_total_index(client, tmp_path):  # noqa: F811
    # the charger's efficiency counts only in the E&EC's AC energy: a charge-sustaining cycle's fuel
    # does not see it; the vehicle mass does
    d = {"name": "cs_fuel", "vehicle": "thesis", "events": [{"type": "cycle", "cycle": "505", "dt_s": 0.1,
                                                             "soc0": 0.2}],
         "outputs": ["505.fuel_kg"], "inputs": {"charger.efficiency": {"low": 0.6, "high": 0.95},
                                                "chassis.mass_kg": {"low": 2000, "high": 2500}},
         "sampling": {"samples": 16, "seed": 1}, "analysis": ["sobol"]}
    r = run_study(d, client=client, out=tmp_path / "o")
    assert (r.table["status"] == "ok").all() and r.table["505.fuel_kg"].min() > 0
    si = r.analyses["sobol"]["505.fuel_kg"]
    assert abs(si["ST"][0]) < 1e-9 and abs(si["S1"][0]) < 1e-9 and si["ST_conf"][0] < 1e-9
    assert si["ST"][1] > 0.5   # alone it moves the fuel (1 exactly; the estimator of 16 base samples is near)


def test_morris_screens_out_the_charger_on_cs_fuel(client, tmp_path):  # noqa: F811
    d = {"name": "morris", "vehicle": "thesis", "events": [{"type": "cycle", "cycle": "505", "dt_s": 0.1,
                                                            "soc0": 0.2}],
         "outputs": ["505.fuel_kg"], "inputs": {"charger.efficiency": {"low": 0.6, "high": 0.95},
                                                "chassis.mass_kg": {"low": 2000, "high": 2500}},
         "sampling": {"samples": 4, "seed": 1}, "analysis": ["morris"]}
    r = run_study(d, client=client, out=tmp_path / "o")
    mo = r.analyses["morris"]["505.fuel_kg"]
    assert len(r.table) == 4 * 3 and mo["mu_star"][0] == 0.0 and mo["mu_star"][1] > 0


def test_grid_and_pareto_on_two_events(client, tmp_path):  # noqa: F811
    d = {"name": "grid", "vehicle": "thesis",
         "events": [{"type": "cycle", "cycle": "505", "dt_s": 0.1, "name": "city"},
                    {"type": "performance", "mode": "motor", "dt_s": 0.05}],
         "outputs": ["city.electric_wh_per_km", "performance.accel_0_60_mph_s"],
         "inputs": {"motor.peak_torque_nm": {"values": [280, 343.4, 400]},
                    "chassis.mass_kg": {"values": [2100, 2400]}},
         "sampling": {"method": "grid"}, "analysis": ["pareto"],
         "pareto": {"objectives": ["performance.accel_0_60_mph_s", "city.electric_wh_per_km"]}}
    r = run_study(d, client=client, out=tmp_path / "o")
    t = r.table
    assert len(t) == 6 and (t["status"] == "ok").all()
    from phevsim.events.performance import run_performance
    row = t.iloc[2]
    figs, _ = run_performance("thesis", "motor", {"motor.peak_torque_nm": 343.4, "chassis.mass_kg": 2100.0}, dt_s=0.05)
    assert row["performance.accel_0_60_mph_s"] == figs["accel_0_60_mph_s"]
    front = r.analyses["pareto"]["front_samples"]
    f1, f2 = t["performance.accel_0_60_mph_s"].to_numpy(), t["city.electric_wh_per_km"].to_numpy()
    assert set(front) == set(t["sample"][pareto_mask(f1, f2)])
    assert (r.out_dir / "_analysis" / "pareto_front.csv").exists()
    assert (r.out_dir / "_analysis" / "plots" / "pareto.png").exists()


def test_an_existing_study_folder_is_kept_unless_resume_or_force(client, tmp_path, udds):  # noqa: F811
    with pytest.raises(StudyError, match="holds a study already"):
        run_study(copy.deepcopy(UDDS_STUDY), client=client, out=udds.out_dir)
    d = copy.deepcopy(UDDS_STUDY)
    d["inputs"]["chassis.mass_kg"]["high"] = 2500
    with pytest.raises(StudyError, match="the study file .* changed"):
        run_study(d, client=client, out=udds.out_dir, resume=True)
    with pytest.raises(StudyError, match="started with 24 samples, not 30"):
        run_study(copy.deepcopy(UDDS_STUDY), samples=30, client=client, out=udds.out_dir, resume=True)
    again = run_study(copy.deepcopy(UDDS_STUDY), client=client, out=udds.out_dir, resume=True)
    assert again.computed == 0 and again.reused == 24 and again.table[COMPARED].equals(udds.table[COMPARED])
    with pytest.raises(StudyError, match="no study to resume"):
        run_study(copy.deepcopy(UDDS_STUDY), client=client, out=tmp_path / "empty", resume=True)


def test_a_worker_of_another_phevsim_is_refused(client, tmp_path, monkeypatch):  # noqa: F811
    from phevsim.studies import cluster
    monkeypatch.setattr(cluster, "_worker_version", lambda: "0.0.1+another")
    with pytest.raises(StudyError, match=r"runs phevsim 0\.0\.1\+another, but this client runs 0\.1\.0\+"):
        run_study(copy.deepcopy(UDDS_STUDY), client=client, out=tmp_path / "o")
    assert not list((tmp_path / "o" / "parts").glob("part-*"))


def test_calibration_fits_within_bounds_and_writes_a_vehicle_the_cli_accepts(client, tmp_path):  # noqa: F811
    d = {"name": "fit", "vehicle": "thesis",
         "calibrate": {"parameters": {"motor.peak_torque_nm": {"low": 300, "high": 400}},
                       "fit": ["accel_0_60_motor_s"], "held_out": ["accel_0_60_hybrid_s", "charger_efficiency_pct"],
                       "budget": {"evaluations": 17}, "popsize": 5, "dt_s": 0.05, "seed": 2}}
    out = tmp_path / "cal"
    r = run_study(d, client=client, out=out)
    s = r.analyses["calibration"]
    assert s["evaluations"] == 15 and len(r.table) == 15   # whole generations of 5 within 17
    p = s["parameters"][0]
    assert 300 <= p["fitted"] <= 400 and p["base"] == phevsim.load_vehicle("thesis").motor.peak_torque_nm
    text = (out / "_vehicle.yaml").read_text()
    assert yaml.safe_load(text)["base"] == "thesis"
    veh = phevsim.load_vehicle(str(out / "_vehicle.yaml"))
    assert veh.motor.peak_torque_nm == p["fitted"]
    # the figure table is that vehicle's own figures, fit and held out
    from phevsim.calibration.scoreboard import simulate_figures
    run = simulate_figures(str(out / "_vehicle.yaml"), None, ("performance", "parameter"), dt_s=0.05)
    rows = {f["figure"]: f for f in s["figures"]}
    assert rows["accel_0_60_motor_s"]["split"] == "fit" and rows["accel_0_60_hybrid_s"]["split"] == "held_out"
    assert rows["accel_0_60_motor_s"]["fitted"] == run.values["accel_0_60_motor_s"]
    assert rows["accel_0_60_hybrid_s"]["fitted"] == run.values["accel_0_60_hybrid_s"]
    assert s["objective_fitted"] == min(r.table["objective"]) == abs(rows["accel_0_60_motor_s"]["fitted_error_pct"])
    rc, o, e = cli("run", "--vehicle", out / "_vehicle.yaml", "--cycle", "505", "--dt", "0.1", "--json")
    assert rc == 0, e
    with pytest.raises(StudyError, match="exists; pass --force"):
        run_study(d, client=client, out=out)
    from phevsim.studies.calibrate import _preset_dir
    with pytest.raises(StudyError, match="presets are never rewritten"):
        run_study(d, client=client, out=_preset_dir())
    assert pd.read_parquet(out / "evaluations.parquet")["objective"].tolist() == r.table["objective"].tolist()
    # the folder reads as the evaluations; the rest is under _ names
    assert pd.read_parquet(out)["objective"].tolist() == r.table["objective"].tolist()
    assert sorted(p.name for p in out.iterdir()) == ["_analysis", "_vehicle.yaml", "evaluations.parquet"]
    assert {p.name for p in (out / "_analysis").iterdir()} == {"calibration.json", "calibration.csv", "figures.csv",
                                                              "plots", "report.html"}


def test_eec_and_four_cycle_events_equal_their_commands(client, tmp_path):  # noqa: F811
    from phevsim.events.eec import four_cycle, run_eec
    d = {"name": "events", "vehicle": "thesis",
         "events": [{"type": "eec", "dt_s": 0.1}, {"type": "four_cycle", "dt_s": 0.1}],
         "outputs": ["eec.cd_range_km", "eec.uf_total_wh_per_km", "eec.soc_used_pct[1]",
                     "four_cycle.cs_fuel_lge_per_100km"],
         "inputs": {"battery.cell_capacity_ah": {"values": [18.0, 22.0]}}, "sampling": {"method": "grid"}}
    r = run_study(d, client=client, out=tmp_path / "o")
    for _, row in r.table.iterrows():
        ov = {"battery.cell_capacity_ah": row["battery.cell_capacity_ah"]}
        m, _ = run_eec("thesis", ov, dt_s=0.1)
        assert row["eec.cd_range_km"] == m["cd_range_km"] and row["eec.uf_total_wh_per_km"] == m["uf_total_wh_per_km"]
        assert row["eec.soc_used_pct[1]"] == m["soc_used_pct"][1]
        assert row["four_cycle.cs_fuel_lge_per_100km"] == four_cycle("thesis", ov, dt_s=0.1)["cs_fuel_lge_per_100km"]
    assert r.table["eec.cd_range_km"].iloc[1] > r.table["eec.cd_range_km"].iloc[0]


def test_an_interrupted_analysis_leaves_every_earlier_file_whole(client, tmp_path, monkeypatch):  # noqa: F811
    """The analyses' tables, JSON, plots and report are written to a temporary name and renamed: a study
    interrupted while it writes them (here: Ctrl-C inside the first plot, after the tables were written
    again) leaves each earlier file byte for byte, and no partial file."""
    d = {"name": "ishi", "events": [{"type": "ishigami"}], "outputs": ["ishigami.y"],
         "inputs": {x: {"low": -1.0, "high": 1.0} for x in ("x1", "x2", "x3")},
         "sampling": {"samples": 32, "seed": 3}, "analysis": ["monte_carlo"]}
    out = tmp_path / "o"
    run_study(copy.deepcopy(d), client=client, out=out)
    before = {p: p.read_bytes() for p in (out / "_analysis").rglob("*") if p.is_file()}
    assert any(p.suffix == ".png" for p in before) and any(p.suffix == ".csv" for p in before)
    import matplotlib.figure

    def broken_savefig(self, fname, *a, **k):
        Path(fname).write_bytes(b"half a png")
        raise KeyboardInterrupt
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", broken_savefig)
    with pytest.raises(KeyboardInterrupt):
        run_study(copy.deepcopy(d), client=client, out=out, resume=True)
    after = {p: p.read_bytes() for p in (out / "_analysis").rglob("*") if p.is_file()}
    assert sorted(after) == sorted(before), "a partial file was left, or a file lost"
    for p, b in before.items():   # (the tables before the plot were written again, whole)
        assert p.suffix != ".png" or after[p] == b, p
