"""Bad input gets one line naming the file, field or line and what is wrong (exit 2), never a traceback,
a silent NaN or an input quietly dropped: vehicle files, --set overrides, cycle files and run options."""
import math

import pytest
from typer.testing import CliRunner

import phevsim
from phevsim.cli import app
from phevsim.cycles import load_cycle, read_csv
from phevsim.errors import InputError, SimulationError
from phevsim.core.simulate import simulate

import entry_point
from entry_point import cli

runner = CliRunner()
SHORT = "time_s,speed_mps\n" + "".join(f"{t},{min(t, 60 - t) / 3:.3f}\n" for t in range(61))


def one_line_error(*args):
    r = runner.invoke(app, [str(a) for a in args])
    return entry_point.one_line_error(r.exit_code, r.stderr)


# ---- vehicle files and --set --------------------------------------------------------------------
@pytest.mark.parametrize("override", [
    "chassis.gravity_mps2=.inf", "wheels.inertia_per_wheel_kgm2=.inf", "driver.kp_pct_per_mps=.inf",
    "brakes.max_force_n=.inf", "motor.max_power_kw=.inf", "battery.max_discharge_current_a=.inf",
    "controller.creep_force_n=.inf", "chassis.mass_kg=.nan", "thermal.initial_c=.nan",
    "battery.bus_resistance_ohm=.inf", "transmission.ratios=[.nan,2.96,1.91,1.45,1.0,0.75]",
    "thermal.radiator_ua_w_per_k=[.nan,1,1,1]", "engine.wot_torque_nm=[.nan,165,190,205,220,230,225,205,185]",
])
def test_non_finite_parameters_are_refused(override):
    with pytest.raises(InputError, match=r"^--set: .*finite number"):
        phevsim.load_vehicle("thesis", [override])


@pytest.mark.parametrize("override, words", [
    ("chassis.mass_kg=true", "not true"),
    ("battery.cells_series=false", "not false"),
    ("engine.fmep_bar=[]", "at least 3"),
    ("engine.fmep_bar=[1,2,3,4]", "at most 3"),
    ("thermal.initial_c=-300", "greater than -40"),
    ("battery.cell_voltage_min_v=4.0", "cell_voltage_min_v"),
    ("battery.cell_capacity_ah=0.01", "taper"),
    ("advancements.brake_split=maybe", "true or false"),
    ("engine.wot_speed_rpm=[6700,1000,750]", "wot_speed_rpm"),
])
def test_bad_values_are_refused_and_blamed_on_the_override(override, words):
    with pytest.raises(InputError) as e:
        phevsim.load_vehicle("thesis", [override])
    assert str(e.value).startswith("--set: ") and words in str(e.value), str(e.value)


def test_nested_default_section_takes_one_field(tmp_path):
    """thermal.motor.* (docs/model.md's example): one field changes, the others keep their defaults."""
    base = phevsim.load_vehicle("thesis").thermal.motor
    v = phevsim.load_vehicle("thesis", ["thermal.motor.derate_start_c=140"]).thermal.motor
    assert v.derate_start_c == 140 and v.shutdown_c == base.shutdown_c
    assert v.heat_capacity_j_per_k == base.heat_capacity_j_per_k
    f = tmp_path / "v.yaml"
    f.write_text("base: thesis\nthermal:\n  inverter:\n    shutdown_c: 110\n")
    w = phevsim.load_vehicle(str(f)).thermal
    inv = phevsim.load_vehicle("thesis").thermal.inverter
    assert w.inverter.shutdown_c == 110 and w.inverter.derate_start_c == inv.derate_start_c
    assert w.motor == base


@pytest.mark.parametrize("vehicle", ["thesis", "original", "stock"])
def test_every_field_can_be_overridden_alone(vehicle):
    """Each leaf field of a preset can be --set to its own value (no partial section replaces a default)."""
    cfg = phevsim.load_vehicle(vehicle)

    def leaves(d, prefix=""):
        for k, v in d.items():
            if isinstance(v, dict) and k != "advancements":
                yield from leaves(v, f"{prefix}{k}.")
            elif k not in ("advancements", "name", "description"):
                yield f"{prefix}{k}", v
    for path, value in leaves(cfg.model_dump(mode="json")):
        again = phevsim.load_vehicle(vehicle, {path: value})
        assert again == cfg, path


def test_vehicle_file_not_utf8_duplicate_key_and_bom(tmp_path):
    f = tmp_path / "latin1.yaml"
    f.write_bytes(b"base: thesis\nname: caf\xe9\n")
    with pytest.raises(InputError, match=r"latin1.yaml: line 2: .*not UTF-8"):
        phevsim.load_vehicle(str(f))
    d = tmp_path / "dup.yaml"
    d.write_text("base: thesis\nchassis:\n  mass_kg: 1800\n  mass_kg: 1900\n")
    with pytest.raises(InputError, match=r"dup.yaml: line 4: .*'mass_kg' is given twice"):
        phevsim.load_vehicle(str(d))
    b = tmp_path / "bom.yaml"
    b.write_bytes(b"\xef\xbb\xbfbase: thesis\nchassis:\n  mass_kg: 1800\n")
    assert phevsim.load_vehicle(str(b)).chassis.mass_kg == 1800


@pytest.mark.parametrize("base_text, field", [
    ("base: thesis\nchassis:\n  bogus: 1\n", "chassis.bogus: unknown field"),
    ("base: thesis\nengine:\n  fmep_bar: [1, .nan, 2]\n", "engine.fmep_bar.1: Input should be a finite number"),
    ("base: thesis\nadvancements:\n  warp: true\n", "advancements.warp: no such advancement"),
    ("base: thesis\nbattery:\n  cell_voltage_min_v: 3.5\n", "battery: Value error, cell_voltage_min_v"),
    ("base: stock\ncontroller:\n  mode: auto\n", "accessories.supply: 'alternator' needs"),
    ("base: thesis\n5: x\n", "5: Keys should be strings"),
    ("base: thesis\ndriver: {yes: 1}\n", "driver.1: Keys should be strings"),
    ("base: thesis\nchassis.drag_coefficient: 0.3\n", "chassis.drag_coefficient: unknown field"),
    ("base: thesis\nchassis: [1, 2]\n", "chassis: must be a section (a mapping of fields), not [1, 2]"),
    ("base: thesis\nadvancements: [a]\n", "advancements must be a mapping"),
])
def test_an_error_in_a_base_file_names_the_base_file(tmp_path, base_text, field):
    """The error names the file where the bad value is written, through the base chain."""
    (tmp_path / "common.yaml").write_text(base_text)
    (tmp_path / "mine.yaml").write_text("base: common.yaml\nname: mine\n")
    (tmp_path / "top.yaml").write_text("base: mine.yaml\n")
    with pytest.raises(InputError) as e:
        phevsim.load_vehicle(str(tmp_path / "mine.yaml"))
    assert str(e.value).startswith(f"{tmp_path / 'mine.yaml'}: base: {tmp_path / 'common.yaml'}: {field}")
    with pytest.raises(InputError, match=r"top.yaml: base: .*mine.yaml: base: .*common.yaml: "):
        phevsim.load_vehicle(str(tmp_path / "top.yaml"))
    # written in the inheriting file itself: that file is named, without the base
    (tmp_path / "own.yaml").write_text(base_text)
    with pytest.raises(InputError) as e:
        phevsim.load_vehicle(str(tmp_path / "own.yaml"))
    assert str(e.value).startswith(f"{tmp_path / 'own.yaml'}: {field}")


def test_a_relative_base_is_named_by_its_normalised_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    (tmp_path / "common.yaml").write_text("base: thesis\nchassis:\n  bogus: 1\n")
    (tmp_path / "sub" / "leaf.yaml").write_text("base: ../common.yaml\n")
    with pytest.raises(InputError, match=r"^sub/leaf.yaml: base: common.yaml: chassis.bogus: unknown field$"):
        phevsim.load_vehicle("sub/leaf.yaml")


def test_a_cross_field_rule_blames_the_user_file_or_set_not_the_preset(tmp_path):
    with pytest.raises(InputError, match=r"^--set: accessories.supply"):
        phevsim.load_vehicle("stock", {"controller.mode": "cd"})
    f = tmp_path / "mine.yaml"
    f.write_text("base: stock\ncontroller:\n  mode: auto\n")
    with pytest.raises(InputError, match=rf"^{f}: accessories.supply"):
        phevsim.load_vehicle(str(f))
    # both fields in a base, the conflict brought by the inheriting file: that file is named
    (tmp_path / "alt_base.yaml").write_text("base: thesis\naccessories:\n  supply: alternator\ncontroller:\n  mode: cs\n")
    top = tmp_path / "alt_top.yaml"
    top.write_text("base: alt_base.yaml\ncontroller:\n  mode: cd\n")
    with pytest.raises(InputError, match=rf"^{top}: accessories.supply"):
        phevsim.load_vehicle(str(top))


# ---- cycle files --------------------------------------------------------------------------------
@pytest.mark.parametrize("text, words", [
    ("time_s,speed_mps,shifter\n0,0,4\n1,1,9\n2,0,4\n", "line 3: shifter 9 is not one of"),
    ("time_s,speed_mps,shifter\n0,0,4\n1,1,2\n2,0,4\n", "reverse is not modelled"),
    ("time_s,speed_mps,key\n0,0,2\n1,1,1.9\n2,0,2\n", "line 3: key 1.9 is not one of"),
    ("time_s,speed_mps,brake_hold\n0,0,0\n1,1,5\n2,0,0\n", "line 3: brake_hold 5"),
    ("time_s,speed_mps,speed_mph\n0,0,0\n1,1,2.2\n2,0,0\n", "2 speed columns"),
    ("time_s,speed_mps,grade,grade_pct\n0,0,0,0\n1,1,0,0\n2,0,0,0\n", "both grade and grade_pct"),
    ("time_s,speed_mps,grade_pct\n0,0,0\n1,1,60\n2,0,0\n", "line 3: grade_pct 60 is steeper than 50 %"),
    ("time_s,speed_mps,grade\n0,0,0\n1,1,0.6\n2,0,0\n", "grade 0.6 (a fraction; name the column grade_pct"),
])
def test_cycle_columns_are_checked(tmp_path, text, words):
    f = tmp_path / "c.csv"
    f.write_text(text)
    with pytest.raises(InputError) as e:
        read_csv(f)
    assert "c.csv" in str(e.value) and words in str(e.value), str(e.value)


def test_cycle_state_codes_accepted(tmp_path):
    f = tmp_path / "c.csv"
    f.write_text("time_s,speed_mps,key,shifter,brake_hold\n0,0,2,1,1\n1,0,2,3,0\n2,1,2,4,0\n3,0,2.0,4,0\n")
    c = read_csv(f)
    assert list(c.shifter) == [1, 3, 4, 4] and list(c.key) == [2, 2, 2, 2]


def test_cycle_not_utf8_and_bom(tmp_path):
    f = tmp_path / "nu.csv"
    f.write_bytes(b"time_s,speed_mps\n0,0\n1,1\n2,\xff\n")
    with pytest.raises(InputError, match=r"nu.csv: line 4: byte 0xff is not UTF-8"):
        read_csv(f)
    b = tmp_path / "bom.csv"
    b.write_bytes(b"\xef\xbb\xbftime_s,speed_mps\n0,0\n1,1\n2,0\n")
    assert read_csv(b).duration_s == 2.0


def test_speed_unit_is_never_ignored(tmp_path):
    f = tmp_path / "c.csv"
    f.write_text("time_s,speed_mps\n0,0\n1,1\n2,0\n")
    with pytest.raises(InputError, match="unknown unit"):
        read_csv(f, "furlong")
    with pytest.raises(InputError, match="contradicts the column speed_mps"):
        read_csv(f, "mph")
    assert read_csv(f, "mps").duration_s == 2.0
    with pytest.raises(InputError, match="not to the shipped cycle"):
        load_cycle("udds", "mph")
    g = tmp_path / "k.csv"
    g.write_text("time_s,speed_kmh\n0,0\n1,36\n2,0\n")
    assert read_csv(g, "kph").speed_mps[1] == pytest.approx(10.0)


def test_audit_takes_speed_unit(tmp_path):
    f = tmp_path / "bare.csv"
    f.write_text(SHORT.replace("speed_mps", "speed"))
    r = runner.invoke(app, ["audit", "--cycle", str(f), "--speed-unit", "mps", "--json"])
    assert r.exit_code == 0, r.output
    assert "--speed-unit" in one_line_error("audit", "--cycle", f)


# ---- run options --------------------------------------------------------------------------------
@pytest.mark.parametrize("output_dt, words", [(math.nan, "finite"), (math.inf, "finite"),
                                               (0.05, "whole multiple of the time step 0.03")])
def test_output_dt_is_checked(output_dt, words):
    with pytest.raises(InputError, match=words):
        simulate("thesis", "udds", dt_s=0.03, output_dt_s=output_dt)


def test_default_output_interval_is_a_multiple_of_the_step():
    r = simulate("thesis", "505", dt_s=0.03)
    assert r.output_dt_s == pytest.approx(0.09)
    assert r.timeseries.time_s.diff().iloc[1:].round(9).eq(0.09).all()


def test_long_cycle_is_refused_before_allocating(tmp_path):
    f = tmp_path / "long.csv"
    f.write_text("time_s,speed_mps\n0,0\n1e300,1\n")
    assert "beyond the" in one_line_error("run", "--cycle", f)
    g = tmp_path / "week.csv"
    g.write_text("time_s,speed_mps\n0,0\n900000,0\n")
    with pytest.raises(InputError, match="GiB"):
        simulate("thesis", read_csv(g), dt_s=0.01, output_dt_s=0.01)


def test_soc_leaving_its_range_stops_the_run():
    """A pack too small for its current limits is refused at the edge; one that slips past validation
    (model_copy does not validate) stops with the time and the battery instead of a negative SOC."""
    cfg = phevsim.load_vehicle("thesis")
    tiny = cfg.battery.model_copy(update={"cells_series": 1, "cells_parallel": 1, "cell_capacity_ah": 0.01})
    veh = cfg.model_copy(update={"battery": tiny})
    cyc = load_cycle("505")
    with pytest.raises(SimulationError, match=r"SOC left 0-1 .* at t = .* in the battery"):
        simulate(veh, cyc, dt_s=0.01)


def test_eec_trailer_override_is_refused_not_dropped():
    from phevsim.events.eec import eec_vehicle
    with pytest.raises(InputError, match="--no-trailer"):
        eec_vehicle("thesis", ["trailer.enabled=false"])
    assert eec_vehicle("thesis", trailer=False).trailer.enabled is False
    assert "--no-trailer" in one_line_error("eec", "--set", "trailer.enabled=false")


def test_calibrate_refuses_what_it_cannot_use():
    assert "does not apply" in one_line_error("calibrate", "driver", "--vehicle", "nosuch")
    assert "has no motor" in one_line_error("calibrate", "performance", "--vehicle", "stock")


# ---- the command-line parser's own errors, and what the summary reports -----------------------
@pytest.mark.parametrize("args, named", [
    (["run", "--dt", "abc"], "'--dt'"), (["run", "--soc0", "x"], "'--soc0'"),
    (["performance", "--launch-target-mph", "abc"], "'--launch-target-mph'"), (["run", "--nosuch"], "--nosuch"),
    (["calibrate"], "'what'"),
])
def test_parser_errors_are_one_line_exit_2(args, named):
    """The installed entry point (the parser's errors never reach a command's guard)."""
    rc, _, stderr = cli(*args)
    entry_point.one_line_error(rc, stderr, named)


def test_validate_segments_needs_data():
    assert "--segments" in one_line_error("validate", "--segments", "auto")


def test_soc_end_is_the_final_state_whatever_the_output_rate():
    a = simulate("thesis", "505", dt_s=0.01)
    b = simulate("thesis", "505", dt_s=0.01, output_dt_s=400.0)
    assert b.summary["soc_end"] == pytest.approx(a.summary["soc_end"], abs=1e-12)
    assert b.summary["soc_end"] < a.summary["soc_start"] - 0.01


def test_distance_error_pct_is_null_for_a_cycle_of_almost_no_distance():
    """A % of (almost) nothing is no figure: a cycle under 1 m gives null, not 1e301 or a silent 0."""
    import numpy as np

    from phevsim.cycles import Cycle
    t = np.arange(0.0, 30.0, 1.0)
    for v, expect_null in ((1e-300, True), (0.0, True), (2.0, False)):
        c = Cycle("tiny", t, np.where((t > 2) & (t < 27), v, 0.0))
        s = simulate("thesis", c).summary
        assert (s["distance_error_pct"] is None) == expect_null, (v, s["distance_error_pct"])


def test_odd_keys_in_a_base_file_are_one_line_on_the_command_line(tmp_path):
    (tmp_path / "k.yaml").write_text("base: thesis\n5: x\nchassis.mass_kg: 5\n")
    (tmp_path / "kk.yaml").write_text("base: k.yaml\n")
    line = one_line_error("run", "--vehicle", tmp_path / "kk.yaml", "--cycle", "udds")
    assert "kk.yaml: base: " in line and "k.yaml: " in line


# ---- this round's features: the one-line errors a user meets ---------------------------------------
@pytest.mark.parametrize("field", ["full_pedal_upshift_rpm", "eco_full_pedal_upshift_rpm",
                                   "sport_full_pedal_upshift_rpm"])
def test_a_full_pedal_upshift_above_the_red_line_is_refused(field):
    msg = one_line_error("performance", "--set", f"transmission.{field}=8000")
    assert f"--set: transmission.{field} (8000) is above the engine's red line" in msg
    assert "engine.max_speed_rpm (6700)" in msg


def test_calibrate_energy_on_a_car_without_a_motor():
    msg = one_line_error("calibrate", "energy", "--vehicle", "stock")
    assert "calibrate energy: vehicle 'stock' has no motor" in msg


def test_the_vehicle_help_lists_every_preset():
    from phevsim.vehicle.config import preset_names
    r = runner.invoke(app, ["run", "--help"])
    assert r.exit_code == 0
    text = " ".join(r.stdout.split())
    for name in preset_names():
        assert name in text, name
    assert "pttr" in preset_names()


def test_a_rating_budget_too_short_for_the_event_names_the_field():
    msg = one_line_error("eec", "--set", "battery.rating_limit=true", "--set", "battery.peak_duration_s=0.01")
    assert "battery.peak_duration_s 0.01 s is too short for the 0.01 s time step" in msg
