"""`phevsim advancements`: the advancement study (each advancement applied alone on original and
removed alone from thesis; error reduced? yes/no/na), on small subsets so that it stays quick."""
import csv
import json
import math

import pytest
from typer.testing import CliRunner

import phevsim
from phevsim.calibration import scoreboard as sb
from phevsim.calibration import advancement_study as st
from phevsim.vehicle.advancements import ADVANCEMENTS
from phevsim.cli import app
from phevsim.events.performance import run_performance
from phevsim.units import MPH_TO_MPS

runner = CliRunner()
PERF_KEYS = sb.figure_keys(sb.METRIC_SETS["performance"])
EEC_KEYS = sb.figure_keys(sb.METRIC_SETS["eec"])


def test_classify():
    assert st.classify(5.0, -8.0) == ("yes", -3.0)
    assert st.classify(-9.0, 8.0) == ("no", 1.0)
    assert st.classify(2.0, -2.0) == ("no", 0.0)          # moved, but the |error| is not smaller
    red, d = st.classify(3.05, 3.0)                     # moved by less than the 0.1-point tolerance
    assert red == "na" and d == pytest.approx(0.05)
    assert st.classify(3.05, 3.0, tol_pct=0.01)[0] == "no"
    assert st.classify(None, None)[0] == "na"
    assert st.classify(1.0, None) == ("yes", -math.inf)          # reaches a figure it did not reach before
    assert st.classify(None, 1.0) == ("no", math.inf)


def test_metric_sets():
    assert PERF_KEYS == ["accel_0_60_hybrid_s", "accel_0_60_motor_s", "motor_speed_at_60_mph_rpm",
                         "accessory_load_w", "charger_efficiency_pct"]
    assert "cd_range_km" in EEC_KEYS and "accel_0_60_hybrid_s" not in EEC_KEYS
    assert set(sb.figure_keys(sb.METRIC_SETS["all"])) == {f.key for f in sb.FIGURES}


@pytest.mark.parametrize("name", list(ADVANCEMENTS))
def test_each_variant_is_the_advancement_alone(name):
    """apply: the tier's preset without it (original, or thesis for the complete model) + NAME has exactly
    NAME's parameters at their values with it; remove: the preset with the tier (thesis, or pttr) - NAME has
    exactly them at their values without it; nothing else moves."""
    lo_name, hi_name = st.direction_base(name, "apply"), st.direction_base(name, "remove")
    lo = phevsim.load_vehicle(lo_name).model_dump()
    hi = phevsim.load_vehicle(hi_name).model_dump()
    plus = phevsim.load_vehicle(lo_name, {f"advancements.{name}": True}).model_dump()
    minus = phevsim.load_vehicle(hi_name, {f"advancements.{name}": False}).model_dump()

    def get(d, path):
        for p in path.split("."):
            d = d[p]
        return d
    for path, (o, t) in ADVANCEMENTS[name].params.items():
        assert get(plus, path) == t and get(lo, path) == o, path
        assert get(minus, path) == o and get(hi, path) == t, path
    for d in (lo, hi, plus, minus):
        d.pop("advancements"), d.pop("name"), d.pop("description")
    for path in ADVANCEMENTS[name].params:
        for d in (lo, hi, plus, minus):
            sec, field = path.split(".", 1)
            d[sec].pop(field)
    assert plus == lo and minus == hi


def test_tasks_and_bad_names():
    ts = st.tasks(["brake_split"], ("parameter",))
    assert [t[0] for t in ts] == ["original", "thesis", "apply:brake_split", "remove:brake_split"]
    assert ts[2][1:3] == ("original", {"advancements.brake_split": True})
    assert ts[3][1:3] == ("thesis", {"advancements.brake_split": False})
    assert st.parse_only(None) == list(ADVANCEMENTS)
    assert st.parse_only("brake_split, wheel_radius,brake_split") == ["brake_split", "wheel_radius"]
    with pytest.raises(phevsim.InputError, match="no such advancement"):
        st.parse_only("brake_split,warp_drive")


@pytest.fixture(scope="module")
def by_hand():
    """The two presets' performance scoreboards run here, by hand (this also compiles the kernel
    into numba's on-disk cache before the study's worker processes start and load it)."""
    return {p: {r["metric"]: r for r in sb.scoreboard_rows(sb.simulate_figures(p, None, sb.METRIC_SETS["performance"])
                                                               .values)} for p in ("original", "thesis")}


@pytest.fixture(scope="module")
def perf_study(tmp_path_factory, by_hand):
    out = tmp_path_factory.mktemp("study") / "study.csv"
    r = runner.invoke(app, ["advancements", "--only", "wheel_radius,accessory_load", "--metrics", "performance",
                            "--workers", "2", "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout), out


def test_totals_equal_the_scoreboard_of_each_preset(perf_study, by_hand):
    d, _ = perf_study
    assert d["workers"] == 2 and d["runs"] == 6
    assert [m["metric"] for m in d["metrics"]] == PERF_KEYS
    for preset in ("original", "thesis"):
        rows = by_hand[preset]
        tot = d["totals"][preset]
        for k in PERF_KEYS:
            assert tot["error_pct"][k] == pytest.approx(rows[k]["error_pct"], rel=1e-12, abs=1e-12), (preset, k)
            assert tot["simulated"][k] == pytest.approx(rows[k]["simulated"], rel=1e-12), (preset, k)
        mean = sum(abs(rows[k]["error_pct"]) for k in PERF_KEYS) / len(PERF_KEYS)
        assert tot["mean_abs_error_pct"] == pytest.approx(mean)


def test_cells_agree_with_runs_by_hand(perf_study):
    d, _ = perf_study
    rows = {(r["advancement"], r["direction"]): r for r in d["rows"]}
    assert set(rows) == {(n, dd) for n in ("wheel_radius", "accessory_load") for dd in ("apply", "remove")}
    # original + wheel_radius, by hand
    figs, _ = run_performance("original", "hybrid", {"advancements.wheel_radius": True})
    c = rows[("wheel_radius", "apply")]["metrics"]["accel_0_60_hybrid_s"]
    assert c["simulated"] == pytest.approx(figs["accel_0_60_mph_s"], rel=1e-12)
    base = d["totals"]["original"]["error_pct"]["accel_0_60_hybrid_s"]
    assert c["error_pct_without"] == base
    assert c["delta_abs_error_pct"] == pytest.approx(abs(c["error_pct_with"]) - abs(base))
    # the motor speed at 60 mph is the rear driveline's kinematics: 60 mph / r_rear x reducer x differential
    for dd, vehicle in (("apply", phevsim.load_vehicle("original", {"advancements.wheel_radius": True})),
                        ("remove", phevsim.load_vehicle("thesis", {"advancements.wheel_radius": False}))):
        c = rows[("wheel_radius", dd)]["metrics"]["motor_speed_at_60_mph_rpm"]
        rpm = (60 * MPH_TO_MPS / vehicle.wheels.rear_radius_m * vehicle.reducer.ratio * vehicle.rear_differential.ratio
               * 60 / (2 * math.pi))
        assert c["simulated"] == pytest.approx(rpm, rel=1e-3)
        assert rows[("wheel_radius", dd)]["metrics"]["accessory_load_w"]["reduced"] == "na"
    # thesis without its radii: 0.343 m with the 2.474 reducer turns 5.9 % slow; with them -1.1 %: reduced.
    # Alone on original the thesis radii overshoot (+2.8 %, with the original 2.57 reducer) past the
    # original's -2.3 %: not reduced - the two advancements only work together.
    assert rows[("wheel_radius", "remove")]["metrics"]["motor_speed_at_60_mph_rpm"]["reduced"] == "yes"
    assert rows[("wheel_radius", "apply")]["metrics"]["motor_speed_at_60_mph_rpm"]["reduced"] == "no"
    for dd in ("apply", "remove"):
        acc = rows[("accessory_load", dd)]["metrics"]
        assert acc["accessory_load_w"]["reduced"] == "yes"
        assert acc["accessory_load_w"]["delta_abs_error_pct"] == pytest.approx(-250 / 1150 * 100)
        assert acc["motor_speed_at_60_mph_rpm"]["reduced"] == "na"
        assert acc["charger_efficiency_pct"]["reduced"] == "na"
    # remove: "with" is thesis itself
    c = rows[("accessory_load", "remove")]["metrics"]["accel_0_60_motor_s"]
    assert c["error_pct_with"] == d["totals"]["thesis"]["error_pct"]["accel_0_60_motor_s"]


def test_csv_matrix(perf_study):
    d, path = perf_study
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["advancement"], r["direction"]) for r in rows] == [
        ("wheel_radius", "apply"), ("wheel_radius", "remove"), ("accessory_load", "apply"),
        ("accessory_load", "remove"), ("original", "total"), ("thesis", "total")]
    for k in PERF_KEYS:
        assert {r[f"{k}:reduced"] for r in rows[:4]} <= {"yes", "no", "na"}
        assert rows[4][f"{k}:reduced"] == "" and rows[5][f"{k}:reduced"] == ""
        assert float(rows[5][f"{k}:error_pct"]) == pytest.approx(d["totals"]["thesis"]["error_pct"][k], rel=1e-12)
    js = {(r["advancement"], r["direction"]): r for r in d["rows"]}
    for r in rows[:4]:
        j = js[(r["advancement"], r["direction"])]
        assert int(r["yes"]) == j["yes"] and int(r["no"]) == j["no"] and int(r["na"]) == j["na"]
        for k in PERF_KEYS:
            assert r[f"{k}:reduced"] == j["metrics"][k]["reduced"]


def test_eec_subset_in_process_with_progress():
    seen = []
    s = st.run_study(["charger_efficiency", "motor_efficiency_scale"], "eec", workers=1,
                     progress=lambda done, total, tid: seen.append((done, total, tid)))
    assert seen[0] == (0, 6, None) and seen[-1][:2] == (6, 6) and [x[0] for x in seen] == list(range(7))
    rows = {(r["advancement"], r["direction"]): r["metrics"] for r in s.rows()}
    for dd in ("apply", "remove"):
        ch = rows[("charger_efficiency", dd)]
        assert ch["charger_efficiency_pct"]["reduced"] == "yes"
        # the charger is off board: no battery-side figure of the event moves
        assert all(ch[k]["reduced"] == "na" for k in ("cd_range_km", "cd_battery_energy_kwh", "soc_used_period_1_pct"))
    # the tuned motor efficiency scale is what brings the CD Wh/mi to the measured 523.1
    assert rows[("motor_efficiency_scale", "remove")]["cd_battery_wh_per_mi"]["reduced"] == "yes"
    assert rows[("motor_efficiency_scale", "apply")]["cd_battery_wh_per_mi"]["reduced"] == "yes"


def test_table_output_and_bad_input(tmp_path):
    r = runner.invoke(app, ["advancements", "--only", "brake_split", "--metrics", "performance", "--workers", "1"])
    assert r.exit_code == 0, r.output
    for s in ("advancement study", "brake_split", "on original", "off thesis", "original", "thesis", "rpm@60"):
        assert s in r.stdout
    existing = tmp_path / "s.csv"
    existing.write_text("keep")
    for args, msg in ((["--only", "warp_drive"], "no such advancement"), (["--metrics", "fuel"], "--metrics"),
                      (["--out", str(tmp_path / "s.txt")], ".csv"), (["--workers", "0"], "--workers"),
                      (["--out", str(existing)], "--force")):
        r = runner.invoke(app, ["advancements", *args])
        assert r.exit_code == 2, (args, r.output)
        assert msg in r.output and len(r.output.strip().splitlines()) == 1
    assert existing.read_text() == "keep"
