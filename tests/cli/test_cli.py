"""The command line, run as a user runs it (the installed entry point in a subprocess), plus typer's
CliRunner for the quicker functional checks (README "Commands")."""
import json
import subprocess
import sys

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

import phevsim
from phevsim.vehicle.advancements import ADVANCEMENTS
from phevsim.cli import app

from entry_point import cli

SUMMARY_KEYS = [
    "distance_km", "cycle_distance_km", "distance_error_pct", "driving_time_s", "trace_miss_s", "trace_miss_pct",
    "mean_abs_speed_error_mph", "mean_abs_speed_error_cd_mph", "mean_abs_speed_error_cs_mph", "stop_creep_mph",
    "stop_drift_mph", "stops", "fuel_kg", "fuel_l", "fuel_lge", "fuel_energy_kwh", "battery_energy_out_kwh",
    "battery_energy_in_kwh", "battery_net_kwh", "electric_wh_per_km", "soc_start", "soc_end",
    "cd_cs_switch_time_s", "cd_cs_switch_distance_km", "engine_on_s", "positive_tractive_wh_per_km",
    "audit_residual_pct", "pedal_overlap_steps", "battery_limit_clipped_s", "motor_max_temp_c",
    "inverter_max_temp_c", "motor_derated_s", "motor_shutdowns", "motor_fault_s",
]
NULLABLE = {"mean_abs_speed_error_cd_mph", "mean_abs_speed_error_cs_mph", "cd_cs_switch_time_s",
            "cd_cs_switch_distance_km"}
TIMESERIES_COLUMNS = (
    "time_s target_speed_mps speed_mps distance_m grade accel_pedal brake_pedal mode key gear engine_on "
    "engine_speed_rpm engine_torque_nm engine_power_kw fuel_rate_gps engine_efficiency motor_speed_rpm "
    "motor_torque_nm motor_mech_power_kw motor_elec_power_kw inverter_dc_power_kw battery_current_a "
    "battery_voltage_v battery_power_kw soc friction_brake_force_n regen_enabled front_force_n rear_force_n "
    "effective_mass_kg accessory_power_kw motor_temp_c inverter_temp_c coolant_temp_c feed_pump_duty "
    "scavenge_pump_duty inverter_pump_duty fan_state motor_derate motor_available sport_mode speed_mph "
    "target_speed_mph").split()
AUDIT_COMPONENTS = ["engine", "clutch", "transmission", "battery", "hv_wiring", "inverter", "motor", "front_differential",
                    "reducer", "rear_differential", "dcdc", "alternator", "generator", "tyres"]
README_CYCLES = ["udds", "hwfet", "us06", "us06_city", "us06_highway", "505", "wltc3b", "eec_to_track",
                 "eec_city_highway", "eec_from_track", "eec"]

SHORT_CSV = "time_s,speed_mph\n" + "".join(
    f"{t},{v}\n" for t, v in [(0, 0), (3, 0), (10, 15), (20, 25), (30, 25), (38, 0), (42, 0)])


runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli_inputs")
    texts = {
        "short.csv": SHORT_CSV,
        "bare_speed.csv": SHORT_CSV.replace("speed_mph", "speed"),
        "nonmono.csv": "time_s,speed_mps\n0,0\n2,1\n1,2\n",
        "nan.csv": "time_s,speed_mps\n0,0\n1,nan\n2,1\n",
        "neg.csv": "time_s,speed_mps\n0,0\n1,-3\n2,1\n",
        "empty.csv": "",
        "unknown.yaml": "chassis:\n  masss_kg: 2000\n",
        "unknown_based.yaml": "base: thesis\nchassis:\n  masss_kg: 2000\n",
        "heavy.yaml": "base: thesis\nname: heavy\nchassis:\n  mass_kg: 2600\n",
        "bad_base.yaml": "base: no_such_base\n",
    }
    for name, text in texts.items():
        (d / name).write_text(text)
    return d


# ------------------------------------------------------------------------------------------------ run
def test_run_json_prints_the_summary_object(files):
    rc, out, err = cli("run", "--cycle", files / "short.csv", "--soc0", "0.8", "--json")
    assert rc == 0, err
    s = json.loads(out)  # the whole of stdout is one JSON object
    assert isinstance(s, dict)
    missing = [k for k in SUMMARY_KEYS if k not in s]
    assert not missing, missing
    for k in SUMMARY_KEYS:
        if s[k] is None:
            assert k in NULLABLE, k
        else:
            assert isinstance(s[k], (int, float)) and not isinstance(s[k], bool), k
    assert s["vehicle"] == phevsim.DEFAULT_VEHICLE == "pttr"
    assert s["soc_start"] == 0.8
    assert s["cycle_distance_km"] > 0.2
    assert s["pedal_overlap_steps"] == 0
    assert abs(s["audit_residual_pct"]) < 0.1
    assert s["battery_net_kwh"] == pytest.approx(s["battery_energy_out_kwh"] - s["battery_energy_in_kwh"])
    # the same numbers as the Python API
    ref = phevsim.simulate(phevsim.DEFAULT_VEHICLE, phevsim.load_cycle(files / "short.csv"), soc0=0.8).summary
    for k in SUMMARY_KEYS:
        if ref[k] is None:
            assert s[k] is None, k
        else:
            assert s[k] == pytest.approx(ref[k], rel=1e-9, abs=1e-12), k


def test_run_table_output(files):
    r = invoke("run", "--cycle", files / "short.csv")
    assert r.exit_code == 0, r.output
    assert "distance" in r.stdout and "audit residual" in r.stdout


def test_run_set_and_vehicle_file_change_the_result(files):
    base = json.loads(invoke("run", "--cycle", files / "short.csv", "--json").stdout)
    worse = json.loads(invoke("run", "--cycle", files / "short.csv", "--json", "--set", "inverter.efficiency=0.6",
                              "--set", "dcdc.efficiency=0.5").stdout)
    assert worse["battery_energy_out_kwh"] > 1.2 * base["battery_energy_out_kwh"]
    r = invoke("run", "--cycle", files / "short.csv", "--json", "--vehicle", files / "heavy.yaml")
    assert r.exit_code == 0, r.output
    heavy = json.loads(r.stdout)
    assert heavy["vehicle"] == "heavy"
    assert heavy["positive_tractive_wh_per_km"] > base["positive_tractive_wh_per_km"]


def test_run_speed_unit_option(files):
    a = invoke("run", "--cycle", files / "bare_speed.csv", "--speed-unit", "mph", "--json")
    b = invoke("run", "--cycle", files / "short.csv", "--json")
    assert a.exit_code == 0 and b.exit_code == 0
    assert json.loads(a.stdout)["cycle_distance_km"] == pytest.approx(json.loads(b.stdout)["cycle_distance_km"])


def test_fault_over_an_interval(files):
    r = invoke("run", "--cycle", "udds", "--fault", "inverter@300..400", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["motor_fault_s"] == pytest.approx(100.0, abs=0.02)


def _bad_cases(d):
    """(arguments, what the message must name); the first seven are shared/checks/acceptance.py's."""
    return [
        (["run", "--vehicle", "no_such_preset", "--cycle", "udds"], "no_such_preset"),
        (["run", "--cycle", d / "nonmono.csv"], "line 4"),
        (["run", "--cycle", d / "nan.csv"], "line 3"),
        (["run", "--cycle", d / "neg.csv"], "line 3"),
        (["run", "--cycle", d / "empty.csv"], "empty.csv"),
        (["run", "--vehicle", d / "unknown.yaml", "--cycle", "udds"], "masss_kg"),
        (["run", "--cycle", "udds", "--set", "no.such.field=1"], "no.such.field"),
        (["run", "--vehicle", d / "unknown_based.yaml", "--cycle", "udds"], "masss_kg"),
        (["run", "--cycle", "no_such_cycle"], "no_such_cycle"),
        (["run", "--cycle", d / "short.csv", "--dt", "5"], "--dt"),
        (["run", "--cycle", d / "short.csv", "--soc0", "1.5"], "soc0"),
        (["run", "--cycle", d / "short.csv", "--fault", "motor@what"], "--fault"),
        (["run", "--cycle", d / "short.csv", "--set", "inverter.efficiency=7"], "efficiency"),
        (["audit", "--cycle", d / "neg.csv"], "line 3"),
        (["vehicle", "show", "no_such_preset"], "no_such_preset"),
        (["run", "--cycle", d / "short.csv", "--fault", "inverter@1.2.3"], "--fault"),
        (["run", "--cycle", d / "short.csv", "--fault", "inverter@99999"], "ends at"),
        (["run", "--cycle", d / "short.csv", "--set", "chassis.mass_kg=-5"], "--set: chassis.mass_kg"),
        (["run", "--vehicle", d / "bad_base.yaml", "--cycle", d / "short.csv"], "bad_base.yaml: base"),
        (["performance", "--launch-target-mph", "45"], "--launch-target-mph"),
    ]


N_BAD = 20
N_SUBPROCESS = 7  # the entry point itself for the acceptance cases (real exit code, real stderr)


@pytest.mark.parametrize("i", range(N_SUBPROCESS))
def test_bad_input_exits_2_without_traceback(files, i):
    args, named = _bad_cases(files)[i]
    rc, out, err = cli(*args)
    text = (err + out).strip()
    assert rc == 2, f"exit {rc}: {text[-400:]}"
    assert "Traceback" not in text
    assert err.strip(), "the message goes to stderr"
    assert err.startswith("phevsim: error:")
    assert named in " ".join(err.split()), f"message does not name {named!r}: {err!r}"


@pytest.mark.parametrize("i", range(N_SUBPROCESS, N_BAD))
def test_bad_input_exits_2_in_process(files, i):
    args, named = _bad_cases(files)[i]
    r = invoke(*args)
    assert r.exit_code == 2, r.output
    assert r.exception is None or isinstance(r.exception, SystemExit)
    assert named in " ".join(r.stderr.split())


def test_bad_input_messages_are_one_line(files, monkeypatch):
    """README: bad input gives *one line* on stderr (in an ordinary 80-column terminal)."""
    monkeypatch.setenv("COLUMNS", "80")
    wrapped = []
    for args, _ in _bad_cases(files):
        r = invoke(*args)
        assert r.exit_code == 2
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        if len(lines) != 1:
            wrapped.append(r.stderr)
    assert not wrapped, f"{len(wrapped)} of {N_BAD} messages span several lines, e.g. {wrapped[0]!r}"


def test_out_refuses_to_overwrite_without_force(files, tmp_path):
    target = tmp_path / "ts.csv"
    target.write_text("keep me\n")
    rc, out, err = cli("run", "--cycle", files / "short.csv", "--out", target)
    assert rc == 2
    assert "force" in err and "Traceback" not in err
    assert target.read_text() == "keep me\n"
    rc, out, err = cli("run", "--cycle", files / "short.csv", "--out", target, "--force")
    assert rc == 0, err
    df = pd.read_csv(target)
    assert [c for c in TIMESERIES_COLUMNS if c not in df.columns] == []


def test_plot_refuses_to_overwrite_without_force(files, tmp_path):
    target = tmp_path / "p.png"
    target.write_bytes(b"old")
    r = invoke("run", "--cycle", files / "short.csv", "--plot", target)
    assert r.exit_code == 2
    assert target.read_bytes() == b"old"


def test_out_parquet_and_plot_png(files, tmp_path):
    pq, png = tmp_path / "sub" / "ts.parquet", tmp_path / "fig.png"
    r = invoke("run", "--cycle", files / "short.csv", "--out", pq, "--plot", png, "--output-dt", "0.5", "--json")
    assert r.exit_code == 0, r.output
    df = pd.read_parquet(pq)
    assert [c for c in TIMESERIES_COLUMNS if c not in df.columns] == []
    assert len(df) == 42 / 0.5 + 1
    assert df.time_s.iloc[-1] == pytest.approx(42.0)
    assert df.time_s.diff().dropna().round(9).eq(0.5).all()
    head = png.read_bytes()[:8]
    assert head == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 10_000
    s = json.loads(r.stdout)
    assert s["distance_km"] * 1000 == pytest.approx(df.distance_m.iloc[-1], rel=1e-6)


def test_out_csv_matches_api_timeseries(files, tmp_path):
    out = tmp_path / "ts.csv"
    r = invoke("run", "--cycle", files / "short.csv", "--out", out)
    assert r.exit_code == 0, r.output
    df = pd.read_csv(out)
    ref = phevsim.simulate(phevsim.DEFAULT_VEHICLE, phevsim.load_cycle(files / "short.csv")).timeseries
    assert len(df) == len(ref)
    for c in ("speed_mps", "soc", "battery_power_kw", "gear"):
        assert df[c].to_numpy() == pytest.approx(ref[c].to_numpy(), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("name", ["ts.txt", "ts.xlsx"])
def test_out_unknown_format_rejected(files, tmp_path, name):
    r = invoke("run", "--cycle", files / "short.csv", "--out", tmp_path / name)
    assert r.exit_code == 2
    assert not (tmp_path / name).exists()


# ------------------------------------------------------------------------------------- other commands
def test_audit_json(files):
    rc, out, err = cli("audit", "--cycle", files / "short.csv", "--json")
    assert rc == 0, err
    a = json.loads(out)
    assert [r["component"] for r in a["components"]] == AUDIT_COMPONENTS
    for r in a["components"]:
        for k in ("in_pos_kwh", "in_neg_kwh", "out_pos_kwh", "out_neg_kwh", "loss_kwh", "efficiency_driving",
                  "efficiency_backdriven"):
            assert k in r
        assert r["loss_kwh"] == pytest.approx(r["in_pos_kwh"] + r["in_neg_kwh"] - r["out_pos_kwh"] - r["out_neg_kwh"])
    assert abs(a["audit_residual_pct"]) < 0.1
    for k in ("tractive_pos_kwh", "tractive_neg_kwh", "aero_kwh", "rolling_kwh", "brake_front_kwh",
              "brake_rear_kwh", "kinetic_change_kwh", "accessories_kwh"):
        assert k in a["road"], k
    rows = {r["component"]: r for r in a["components"]}
    assert rows["motor"]["efficiency_driving"] < 1.0
    assert rows["inverter"]["efficiency_driving"] == pytest.approx(0.92, rel=1e-6)


def test_audit_original_shows_reverse_flow_bug(files):
    r = invoke("audit", "--vehicle", "original", "--cycle", files / "short.csv", "--json")
    assert r.exit_code == 0, r.output
    rows = {x["component"]: x for x in json.loads(r.stdout)["components"]}
    assert rows["inverter"]["efficiency_backdriven"] > 1.0
    assert rows["rear_differential"]["efficiency_backdriven"] > 1.0


def test_audit_table_output(files):
    r = invoke("audit", "--cycle", files / "short.csv")
    assert r.exit_code == 0, r.output
    assert "engine" in r.stdout and "audit_residual_pct" in r.stdout


def test_cycles_json():
    rc, out, err = cli("cycles", "--json")
    assert rc == 0, err
    rows = json.loads(out)["cycles"]
    names = [r["name"] for r in rows]
    assert set(README_CYCLES) <= set(names)
    by = {r["name"]: r for r in rows}
    for n in README_CYCLES:
        c = phevsim.load_cycle(n)
        assert by[n]["duration_s"] == pytest.approx(c.duration_s)
        assert by[n]["distance_km"] == pytest.approx(c.distance_m / 1000)
        assert by[n]["description"]


def test_vehicle_list_and_show():
    r = invoke("vehicle", "list", "--json")
    assert r.exit_code == 0
    assert {"thesis", "original"} <= set(json.loads(r.stdout)["presets"])
    r = invoke("vehicle", "show", "thesis")
    assert r.exit_code == 0
    shown = yaml.safe_load(r.stdout)
    assert shown["chassis"]["mass_kg"] == 2250.0
    assert shown["inverter"]["efficiency"] == 0.92
    r = invoke("vehicle", "show", "thesis", "--set", "inverter.efficiency=0.95", "--json")
    assert r.exit_code == 0
    assert json.loads(r.stdout)["inverter"]["efficiency"] == 0.95


def test_vehicle_show_output_loads_back(tmp_path):
    r = invoke("vehicle", "show", "original")
    p = tmp_path / "orig.yaml"
    p.write_text(r.stdout)
    assert phevsim.load_vehicle(str(p)).model_dump() == phevsim.load_vehicle("original").model_dump()


def test_advancements_json():
    r = invoke("vehicle", "advancements", "--json")
    assert r.exit_code == 0
    rows = json.loads(r.stdout)["advancements"]
    assert [x["name"] for x in rows] == list(ADVANCEMENTS)
    tiers = {x["name"]: (x["tier"], x["without_preset"], x["with_preset"]) for x in rows}
    assert tiers["torque_converter"] == ("complete", "thesis", "pttr")
    assert tiers["driver_hold"] == ("reference", "original", "thesis")
    for x in rows:
        for p, v in x["params"].items():
            o, t = ADVANCEMENTS[x["name"]].params[p]
            assert (v["without"], v["with"]) == (o, t)


@pytest.mark.parametrize("cmd", [[], ["run"], ["audit"], ["cycles"], ["vehicle"], ["vehicle", "show"],
                                 ["vehicle", "advancements"], ["performance"], ["eec"], ["four-cycle"]])
def test_help(cmd):
    r = invoke(*cmd, "--help")
    assert r.exit_code == 0
    assert "--help" in r.stdout or "Usage" in r.stdout


def test_channel_selection(tmp_path):
    import pandas as pd
    out = tmp_path / "few.csv"
    r = invoke("run", "--cycle", "505", "--out", str(out), "--channels", "speed_mps,soc")
    assert r.exit_code == 0, r.stdout
    df = pd.read_csv(out)
    assert list(df.columns) == ["time_s", "speed_mps", "soc"]
    bad = invoke("run", "--cycle", "505", "--channels", "speed_mps,warp")
    assert bad.exit_code == 2


def test_channel_selection_keeps_the_summary():
    full = phevsim.simulate("thesis", "505")
    few = phevsim.simulate("thesis", "505", channels=["speed_mps"])
    assert few.summary == full.summary
    assert list(few.timeseries.columns) == ["time_s", "speed_mps"]


def test_unwritable_output_is_a_one_line_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    target = blocker / "sub" / "out.csv"   # a path under a regular file cannot be created
    r = subprocess.run([sys.executable, "-m", "phevsim.cli", "run", "--cycle", "505", "--out", str(target)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
