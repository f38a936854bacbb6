"""Results a user can trust: plausibility warnings, charge balance, one validation at every door, atomic
writes, null per-km figures, the memory estimate, no traceback, and the friendlier edges (README,
"Plausibility warnings", "Charge balance", "Cycles"; docs/model.md, "Time step")."""
from __future__ import annotations

import importlib
import json
import os
import signal
import subprocess
import sys
import time
import tracemalloc

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import phevsim
from phevsim.events import metrics
from phevsim.vehicle import plausibility as plaus
from phevsim.reporting.atomic import atomic_path, write_frame
from phevsim.cli.common import app, cli_message
from phevsim.errors import InputError
from phevsim.units import RPM_TO_RADPS
from phevsim.events.performance import run_performance

from entry_point import cli

simmod = importlib.import_module("phevsim.core.simulate")   # the module (phevsim.simulate is the function)

runner = CliRunner()


def codes(ws):
    return {w["code"] for w in ws}


# ------------------------------------------------------------------------------- plausibility warnings
def test_grip_warning_on_a_40_kn_brake_thesis():
    figs, _ = run_performance("thesis", "hybrid", ["brakes.max_force_n=40000"])
    assert figs["braking_peak_decel_g"] > 1.5
    w = [x for x in figs["warnings"] if x["code"] == "decel_beyond_grip"]
    assert w and w[0]["figure"] == "braking_peak_decel_g" and w[0]["limit"] == pytest.approx(0.9 * 1.05)
    assert w[0]["value"] == pytest.approx(figs["braking_peak_decel_g"])


def test_grip_warning_fires_without_a_tyre_limit_and_not_with_it():
    off, _ = run_performance("thesis", "hybrid")
    on, _ = run_performance("thesis", "hybrid", ["traction.enabled=true"])
    assert "decel_beyond_grip" in codes(off["warnings"])          # the thesis model has no tyre limit
    assert not {"decel_beyond_grip", "accel_beyond_grip"} & codes(on["warnings"])


def test_the_complete_and_the_production_cars_own_events_carry_no_warning_of_impossible_physics():
    """pttr (tyre limit on) and the stock car: their performance events pass the grip and power checks. The
    2 -> 3 upshift at full load passes the engine rotor's kinetic energy to the wheels (its synchronisation),
    about 100 kW above what the engine and the motor give for a few steps: a source the power check counts."""
    for veh, mode in (("pttr", "hybrid"), ("pttr", "motor"), ("stock", "engine")):
        figs, res = run_performance(veh, mode)
        assert not {"power_beyond_sources", "front_axle_beyond_grip", "rear_axle_beyond_grip", "accel_beyond_grip",
                    "decel_beyond_grip"} & codes(figs["warnings"]), (veh, mode, figs["warnings"])
    pk = plaus.peaks(res.timeseries, res.vehicle)    # (the stock car's engine launch)
    assert pk["peak_wheel_power_beyond_rotor_kw"] <= pk["peak_wheel_power_kw"]


def _series(n=50, dt=0.01, **cols):
    base = {"time_s": np.arange(n) * dt, "speed_mps": np.full(n, 20.0), "front_force_n": np.zeros(n),
            "rear_force_n": np.zeros(n), "engine_speed_rpm": np.full(n, 3000.0)}
    base.update(cols)
    return pd.DataFrame(base)


def test_the_power_check_counts_the_rotor_release_and_nothing_else():
    cfg = phevsim.load_vehicle("thesis")
    src_kw = plaus.source_power_kw(cfg)
    n, dt = 50, 0.01
    w = np.full(n, 6000.0)
    w[20:25] = np.linspace(6000.0, 5000.0, 5)   # the rotor slows by 1000 rpm over 4 steps
    w[25:] = 5000.0
    wr = w * RPM_TO_RADPS
    release = np.zeros(n)
    release[1:] = np.maximum(-cfg.engine.inertia_kgm2 * np.diff(wr ** 2) / (2 * dt), 0.0)
    f = (0.9 * src_kw * 1e3 + release) / 20.0   # the wheels: 90 % of the sources plus what the rotor gives up
    pk = plaus.peaks(_series(n, dt, front_force_n=f, engine_speed_rpm=w), cfg)
    assert pk["peak_wheel_power_kw"] > 1.05 * src_kw            # the wheel power alone is beyond the sources
    assert not plaus.check_power(cfg, pk)                       # but not beyond them and the rotor's release
    pk = plaus.peaks(_series(n, dt, front_force_n=f * 1.3, engine_speed_rpm=w), cfg)
    assert codes(plaus.check_power(cfg, pk)) == {"power_beyond_sources"}
    pk = plaus.peaks(_series(n, dt, front_force_n=f), cfg)      # the same forces, the rotor at a steady speed
    assert codes(plaus.check_power(cfg, pk)) == {"power_beyond_sources"}


def test_the_axle_check_flags_a_sustained_force_beyond_the_grip_not_the_loads_step_of_lag():
    cfg = phevsim.load_vehicle("thesis")
    tr, m, g = cfg.traction, cfg.chassis.mass_kg, cfg.chassis.gravity_mps2
    n, dt = 40, 0.01
    a = np.where(np.arange(n) >= 20, 4.0, 1.0)   # the acceleration steps up at row 20
    v = 10.0 + np.concatenate([[0.0], np.cumsum(a[1:] * dt)])

    def front_grip(acc):
        return tr.friction_coefficient * (m * g * tr.front_weight_fraction - m * acc * tr.cg_height_m / tr.wheelbase_m)
    f = np.array([front_grip(a[max(i - 1, 0)]) for i in range(n)])   # the grip at the load of the step before
    pk = plaus.peaks(_series(n, dt, speed_mps=v, front_force_n=f), cfg)
    assert pk["front_grip_ratio"] == pytest.approx(1.0, abs=1e-9)
    assert not plaus.check_axles(cfg, pk)
    pk = plaus.peaks(_series(n, dt, speed_mps=v, front_force_n=np.array([front_grip(x) for x in a]) * 1.1), cfg)
    assert codes(plaus.check_axles(cfg, pk)) == {"front_axle_beyond_grip"}


def test_engine_with_100x_torque_is_flagged_thesis():
    tq = phevsim.load_vehicle("thesis").engine.wot_torque_nm
    figs, _ = run_performance("thesis", "engine", [f"engine.wot_torque_nm={[100 * t for t in tq]}"])
    assert figs["launch_peak_accel_g"] > 2.0
    assert {"accel_beyond_grip", "front_axle_beyond_grip"} <= codes(figs["warnings"])


def test_step_warning_and_refusal_thesis():
    r = phevsim.simulate("thesis", "udds", dt_s=0.5)
    w = [x for x in r.summary["warnings"] if x["code"] == "time_step"]
    assert w and w[0]["value"] == 0.5 and w[0]["limit"] == plaus.CONVERGED_DT_S
    assert "time_step" not in codes(phevsim.simulate("thesis", "505", dt_s=0.01).summary["warnings"])
    r01 = phevsim.simulate("thesis", "505", dt_s=0.1)               # never refused up to 0.1 s
    assert "time_step" in codes(r01.summary["warnings"])
    with pytest.raises(InputError, match=r"^dt_s 0\.6: "):
        phevsim.simulate("thesis", "505", dt_s=0.6)


def test_step_refusal_names_the_flag_on_the_command_line():
    r = runner.invoke(app, ["run", "--vehicle", "thesis", "--dt", "0.7"])
    assert r.exit_code == 2
    assert "--dt 0.7" in r.output and "dt_s" not in r.output


def test_cli_message_translates_arguments_to_flags():
    assert cli_message("dt_s 0.7: too long") == "--dt 0.7: too long"
    assert cli_message("output_dt_s 0.3: must be") == "--output-dt 0.3: must be"
    assert cli_message("soc0 2: SOC must be") == "--soc0 2: SOC must be"
    assert cli_message("the dt_s of a study") == "the dt_s of a study"       # only where it names the argument


def test_trace_miss_warning_original_us06():
    r = phevsim.simulate("original", "us06")
    assert r.summary["trace_miss_pct"] > plaus.TRACE_MISS_LIMIT_PCT
    assert "trace_miss" in codes(r.summary["warnings"])


def test_run_json_carries_warnings_thesis():
    r = runner.invoke(app, ["run", "--vehicle", "thesis", "--dt", "0.5", "--json"])
    assert r.exit_code == 0
    assert "time_step" in codes(json.loads(r.stdout)["warnings"])


# --------------------------------------------------------------------------------------- charge balance
def test_charge_sustaining_run_has_the_charge_balance_thesis():
    s = phevsim.simulate("thesis", "udds", soc0=0.15).summary
    assert s["charge_sustaining"] is True and s["soc_end"] > s["soc_start"]
    nec = s["net_energy_pct_of_fuel"]
    # SAE J1711's net energy change: the charge the pack took (SOC) x its capacity x its nominal voltage
    from phevsim.events.metrics import net_energy_change_kwh
    v = phevsim.load_vehicle("thesis")
    nec_kwh = net_energy_change_kwh(v, s["soc_start"], s["soc_end"])
    assert nec == pytest.approx(100 * nec_kwh / s["fuel_energy_kwh"])
    b = v.battery
    assert nec_kwh == pytest.approx((s["soc_start"] - s["soc_end"]) * b.cells_parallel * b.cell_capacity_ah
                                    * b.cells_series * b.ocv_plateau_v / 1000.0)
    assert nec < -plaus.NEC_LIMIT_PCT and s["charge_balanced"] is False
    corr = s["fuel_l_per_100km"] * (1 + nec / 100 / metrics.CHARGE_CORRECTION_EFFICIENCY)
    assert s["fuel_l_per_100km_corrected"] == pytest.approx(corr)
    assert s["fuel_l_per_100km_corrected"] < s["fuel_l_per_100km"]
    assert "charge_not_balanced" in codes(s["warnings"])


def test_charge_depleting_run_has_no_cs_figures_thesis():
    s = phevsim.simulate("thesis", "505", soc0=0.9).summary
    assert s["charge_sustaining"] is False and s["net_energy_pct_of_fuel"] is None
    assert s["fuel_l_per_100km_corrected"] is None


def test_eec_cs_figures_thesis():
    from phevsim.events.eec import run_eec
    from phevsim.components import controller as ctl
    from phevsim.events.metrics import net_energy_change_kwh
    m, res = run_eec("thesis")
    a = res.account
    # the CS part's NEC (J1711): from the SOC at the switch to the end
    soc_switch = float(res.controller_state[ctl.S_SWITCH_SOC])
    assert soc_switch == pytest.approx(res.vehicle.controller.cs_switch_soc, abs=1e-4)
    nec = 100 * net_energy_change_kwh(res.vehicle, soc_switch, res.summary["soc_end"]) * 3.6e6 / a("cs_fuel")
    assert m["cs_net_energy_pct_of_fuel"] == pytest.approx(nec)
    corr = m["cs_fuel_lge_per_100km"] * (1 + nec / 100 / metrics.CHARGE_CORRECTION_EFFICIENCY)
    assert m["cs_fuel_lge_per_100km_corrected"] == pytest.approx(corr)
    assert isinstance(m["warnings"], list)


def test_four_cycle_cs_figures_stock():
    from phevsim.events.eec import four_cycle
    r = four_cycle("stock")
    for row in r["cycles"]:
        assert row["cs_net_energy_pct_of_fuel"] is not None and row["cs_fuel_lge_per_100km_corrected"] is not None
    assert r["cs_fuel_lge_per_100km_corrected"] == pytest.approx(
        sum(row["weight"] * row["cs_fuel_lge_per_100km_corrected"] for row in r["cycles"]))
    hw = next(row for row in r["cycles"] if row["cycle"] == "hwfet")
    assert hw["cs_fuel_mpg_label"] is not None


def test_epa_label_figures_stock_hwfet():
    s = phevsim.simulate("stock", "hwfet").summary
    assert s["epa_cycle_type"] == "highway"
    assert s["fuel_mpg_label"] == pytest.approx(1 / (0.001376 + 1.3466 / s["fuel_mpg_corrected"]))
    assert phevsim.simulate("stock", "us06").summary["fuel_mpg_label"] is None   # no label equation


def test_epa_electric_label_thesis_udds():
    s = phevsim.simulate("thesis", "udds").summary
    assert s["electric_wh_per_km_label"] == pytest.approx(s["electric_wh_per_km"] / 0.7)


# ------------------------------------------------------------------------------- one validation at every door
def cyc(t, v, **kw):
    return phevsim.Cycle("c", np.asarray(t, float), np.asarray(v, float), **kw)


@pytest.mark.parametrize("make, match", [
    (lambda: cyc([0, 1, 2], [0, np.nan, 0]), r"sample 1 \(t = 1 s\): speed_mps is nan"),
    (lambda: cyc([0, 1, 2], [0, -1, 0]), "speed_mps is negative"),
    (lambda: cyc([0, 1, 2], [0, 1]), "speed_mps has 2 samples, time_s has 3"),
    (lambda: cyc([0, 1, 2], [0, 1, 0], grade=[0, np.nan, 0]), "grade is nan"),
    (lambda: cyc([0, 2, 1], [0, 1, 0]), "time_s 1 does not increase"),
    (lambda: cyc([0], [0]), "at least two samples"),
    (lambda: cyc([0, 1, 2], [0, 1, 0], key=[2, 5, 2]), "key 5 is not one of"),
    (lambda: cyc([0, 1, 2], [0, 1, 0], grade=[0, 0.7, 0]), "steeper than 50 %"),
])
def test_cycle_objects_are_checked_like_csv_files(make, match):
    with pytest.raises(InputError, match=match):
        make()


def test_a_mutated_cycle_is_checked_at_simulate():
    c = cyc([0, 1, 2], [0, 1, 0])
    c.speed_mps[1] = np.nan
    with pytest.raises(InputError, match="speed_mps is nan"):
        phevsim.simulate("thesis", c)


@pytest.mark.parametrize("kw, match", [
    ({"v0_mps": -5}, r"^v0_mps -5 m/s: must be between 0"), ({"thermal_start_c": 1e6}, r"^thermal_start_c"),
    ({"fault": 5}, r"^fault 5: give a Fault"), ({"soc0": float("nan")}, r"^soc0 nan"),
    ({"dt_s": "0.01"}, r"^dt_s '0.01': must be a number"), ({"output_dt_s": 0.015}, r"^output_dt_s 0.015"),
    ({"channels": "soc"}, r"^channels 'soc'"), ({"progress": 3}, r"^progress 3"),
])
def test_api_arguments_are_checked_and_named(kw, match):
    with pytest.raises(InputError, match=match):
        phevsim.simulate("thesis", "505", **kw)


def write(tmp_path, text, name="c.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


ROWS = ["0,0", "30,15", "200,15", "230,0", "240,0"]


def test_grade_percent_is_read_as_percent_thesis(tmp_path):
    a = write(tmp_path, "time_s,speed_mps,grade_percent\n" + "".join(r + ",3\n" for r in ROWS), "a.csv")
    b = write(tmp_path, "time_s,speed_mps,grade_pct\n" + "".join(r + ",3\n" for r in ROWS), "b.csv")
    ca, cb = phevsim.load_cycle(a), phevsim.load_cycle(b)
    assert np.allclose(ca.grade, 0.03) and np.array_equal(ca.grade, cb.grade)
    flat = write(tmp_path, "time_s,speed_mps\n" + "".join(r + "\n" for r in ROWS), "f.csv")
    e_g = phevsim.simulate("thesis", ca).summary["battery_net_kwh"]
    e_f = phevsim.simulate("thesis", phevsim.load_cycle(flat)).summary["battery_net_kwh"]
    assert e_g > 1.5 * e_f


def test_elevation_is_converted_to_grade(tmp_path):
    # 15 m/s for 170 s = 2550 m at a steady climb of 3 % (rise over run): elevation = 0.03 x horizontal run
    t = np.arange(0, 241.0)
    v = np.interp(t, [0, 30, 200, 230, 240], [0, 15, 15, 0, 0])
    s = np.concatenate([[0], np.cumsum(0.5 * (v[1:] + v[:-1]))])
    h = 0.03 / np.sqrt(1 + 0.03 ** 2) * s
    p = write(tmp_path, "time_s,speed_mps,elevation_m\n" + "".join(f"{a:g},{b:.6f},{c:.6f}\n" for a, b, c in zip(t, v, h)))
    c = phevsim.load_cycle(p)
    moving = v[:-1] > 0.5
    assert np.allclose(c.grade[:-1][moving], 0.03, atol=1e-4)
    assert np.isfinite(c.grade).all()


def test_elevation_change_at_a_standstill_is_an_error(tmp_path):
    p = write(tmp_path, "time_s,speed_mps,elevation_m\n0,0,0\n1,0,5\n2,1,5\n")
    with pytest.raises(InputError, match="line 3: elevation_m changes while the vehicle stands still"):
        phevsim.load_cycle(p)


def test_unknown_columns_are_an_error_unless_ignored(tmp_path):
    p = write(tmp_path, "time_s,speed_mps,temp_c,note\n0,0,20,a\n1,1,20,b\n2,0,20,c\n")
    with pytest.raises(InputError, match=r"column\(s\) 'temp_c', 'note': not a cycle column.*--ignore-columns temp_c,note"):
        phevsim.load_cycle(p)
    c = phevsim.load_cycle(p, ignore_columns=["temp_c", "note"])
    assert len(c.time_s) == 3
    r = runner.invoke(app, ["run", "--vehicle", "thesis", "--cycle", str(p), "--ignore-columns", "temp_c,note", "--json"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["run", "--vehicle", "thesis", "--cycle", str(p), "--ignore-columns", "bogus"])
    assert r.exit_code == 2 and "--ignore-columns bogus: the file has no such column" in r.output


def test_an_unused_second_grade_column_is_an_error(tmp_path):
    p = write(tmp_path, "time_s,speed_mps,grade_pct,elevation_m\n0,0,0,0\n1,1,0,0\n2,0,0,0\n")
    with pytest.raises(InputError, match="2 grade columns"):
        phevsim.load_cycle(p)
    assert phevsim.load_cycle(p, ignore_columns=["elevation_m"]).grade.tolist() == [0, 0, 0]


def test_a_row_with_an_extra_field_is_an_error(tmp_path):
    p = write(tmp_path, "time_s,speed_mps\n0,0\n1,1,7\n2,0\n")
    with pytest.raises(InputError, match="line 3: 3 fields, the header has 2"):
        phevsim.load_cycle(p)


@pytest.mark.parametrize("sep", [";", "\t", "|"])
def test_the_delimiter_is_detected(tmp_path, sep):
    p = write(tmp_path, sep.join(["time_s", "speed_mps", "grade_pct"]) + "\n"
              + "".join(sep.join([a, b, "1"]) + "\n" for a, b in (r.split(",") for r in ROWS)))
    c = phevsim.load_cycle(p)
    assert c.speed_mps.max() == 15 and np.allclose(c.grade, 0.01)


def test_a_one_column_header_names_the_delimiter(tmp_path):
    p = write(tmp_path, "time_s speed_mps\n0 0\n1 1\n")
    with pytest.raises(InputError, match="split at the comma.*separate the columns"):
        phevsim.load_cycle(p)


# ------------------------------------------------------------------------------------------ nothing lost
def test_an_interrupted_write_leaves_the_earlier_file(tmp_path):
    p = tmp_path / "out.csv"
    p.write_text("keep me\n")

    class Boom(KeyboardInterrupt):
        pass
    with pytest.raises(Boom):
        with atomic_path(p) as tmp:
            tmp.write_text("half a fil")
            raise Boom()
    assert p.read_text() == "keep me\n" and os.listdir(tmp_path) == ["out.csv"]
    write_frame(pd.DataFrame({"a": [1, 2]}), p)
    assert p.read_text() == "a\n1\n2\n" and os.listdir(tmp_path) == ["out.csv"]


def test_sigint_during_eec_out_leaves_the_earlier_file_byte_identical_thesis(tmp_path):
    """A real `phevsim eec --out f.csv --force`, interrupted (SIGINT) once the new file is being written
    beside the old one: the old file is as it was, and the partial file is gone."""
    from entry_point import _entry_point
    target = tmp_path / "f.csv"
    old = b"keep me\n" * 1000
    target.write_bytes(old)
    pr = subprocess.Popen([*_entry_point(), "eec", "--vehicle", "thesis", "--out", str(target), "--force"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t0 = time.time()
    while time.time() - t0 < 300 and pr.poll() is None and len(os.listdir(tmp_path)) == 1:
        time.sleep(0.005)
    assert pr.poll() is None, "the command ended before it started writing"
    pr.send_signal(signal.SIGINT)
    _, err = pr.communicate(timeout=60)
    assert pr.returncode == 130, err
    assert target.read_bytes() == old
    assert os.listdir(tmp_path) == ["f.csv"]
    assert b"Traceback" not in err


# ------------------------------------------------------------------------------------ null, not nonsense
def test_per_km_figures_are_null_on_a_standstill_thesis():
    c = cyc(np.arange(61.0), np.zeros(61))
    s = phevsim.simulate("thesis", c, soc0=0.15).summary
    assert s["fuel_l"] > 0
    for k in ("fuel_l_per_100km", "fuel_mpg", "electric_wh_per_km", "fuel_l_per_100km_corrected"):
        assert s[k] is None, k
    assert s["audit_residual_pct"] is None
    w = {x["figure"]: x for x in s["warnings"] if x["code"] in ("per_km_null", "pct_of_tractive_null")}
    assert {"fuel_l_per_100km", "electric_wh_per_km", "audit_residual_pct"} <= set(w)
    assert w["fuel_l_per_100km"]["limit"] == plaus.MIN_DISTANCE_PER_KM_M


def test_a_motor_that_cannot_move_the_car_has_no_per_km_figure_thesis():
    v = phevsim.load_vehicle("thesis", {"motor.peak_torque_nm": 1e-6})
    s = phevsim.simulate(v, "505").summary
    assert s["distance_km"] * 1000 < plaus.MIN_DISTANCE_PER_KM_M
    assert s["battery_net_kwh"] > 0.1 and s["electric_wh_per_km"] is None
    assert "per_km_null" in codes(s["warnings"])


# -------------------------------------------------------------------------------------------- memory
def test_memory_estimate_is_not_below_the_peak_thesis():
    t = np.arange(0, 5001.0)
    c = cyc(t, np.where((t % 200) < 150, 15.0, 0.0))
    phevsim.simulate("thesis", "505")                   # compiled and warm
    for channels in (None, ["speed_mps", "soc"]):
        tracemalloc.start()
        phevsim.simulate("thesis", c, channels=channels)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert simmod.output_bytes(c.duration_s, 0.1, channels) >= peak, (channels, peak)


def test_a_run_over_the_memory_limit_is_refused_before_it_starts(monkeypatch):
    c = cyc([0.0, 3000.0], [0.0, 0.0])
    need = simmod.output_bytes(3000.0, 0.1)
    monkeypatch.setattr(simmod, "MAX_OUTPUT_BYTES", need - 1)
    called = []
    monkeypatch.setattr(simmod.kernel, "run", lambda *a: called.append(1))
    with pytest.raises(InputError, match=r"output_dt_s 0.1: 3000 s of output would take .* with its copies"):
        phevsim.simulate("thesis", c)
    assert not called
    monkeypatch.setattr(simmod, "MAX_OUTPUT_BYTES", need)
    monkeypatch.undo()
    assert phevsim.simulate("thesis", c).summary["duration_s"] == 3000.0


# --------------------------------------------------------------------------------------- no traceback
def test_deeply_nested_yaml_is_one_line(tmp_path):
    p = tmp_path / "d.yaml"
    p.write_text("a: " + "[" * 5000 + "]" * 5000)
    rc, _, err = cli("run", "--vehicle", str(p))
    assert rc == 2 and "Traceback" not in err
    assert err.strip().count("\n") == 0 and "nested too deep" in err
    p.write_text("chassis: " + "[" * 30 + "]" * 30)
    with pytest.raises(InputError, match="nested 31 levels deep"):
        phevsim.load_vehicle(str(p))


def test_a_corrupt_mdf_file_gives_one_line(tmp_path):
    from test_validation_synth import DATA
    p = tmp_path / "bad.mf4"
    p.write_bytes(b"MDF     4.10    \x00\x00\x00\x00garbagegarbagegarbage" + bytes(range(64)))
    rc, _, err = cli("validate", "--data", str(p), "--map", str(DATA / "mdf_map.yaml"))
    assert rc == 2, err
    assert "Traceback" not in err and "Exception ignored" not in err
    assert err.strip().count("\n") == 0


# ------------------------------------------------------------------------------------- measured data
def test_validate_the_shipped_synthetic_log():
    r = runner.invoke(app, ["validate", "--data", "synthetic", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout[r.stdout.index("{"):])
    assert d["meaningful"] is True and d["alignment"]["global"]["offset_s"] == pytest.approx(12.3, abs=0.05)
    assert d["cycle"] == "505"


def test_a_wrong_time_unit_is_not_meaningful(tmp_path):
    from phevsim.validation import synthetic
    log, cmap = synthetic.shipped()
    bad = tmp_path / "ms_map.yaml"
    bad.write_text(cmap.read_text().replace("unit: s\n", "unit: ms\n"))
    r = runner.invoke(app, ["validate", "--data", str(log), "--map", str(bad), "--cycle", "505", "--json"])
    assert r.exit_code == 3
    d = json.loads(r.stdout[r.stdout.index("{"):r.stdout.rindex("}") + 1])
    assert {"low_alignment_correlation", "short_overlap"} <= codes(d["warnings"]) and d["meaningful"] is False


def test_a_truncated_log_is_not_meaningful(tmp_path):
    from phevsim.validation import synthetic
    log, cmap = synthetic.shipped()
    lines = log.read_text().splitlines()
    half = tmp_path / "half.csv"
    half.write_text("\n".join(lines[:len(lines) // 2]) + "\n")
    r = runner.invoke(app, ["validate", "--data", str(half), "--map", str(cmap), "--cycle", "505", "--json"])
    assert r.exit_code == 3
    d = json.loads(r.stdout[r.stdout.index("{"):r.stdout.rindex("}") + 1])
    w = next(x for x in d["warnings"] if x["code"] == "truncated_log")
    assert 0.4 < w["value"] < 0.6


# ------------------------------------------------------------------------------------- friendlier edges
def test_version():
    rc, out, _ = cli("--version")
    assert rc == 0 and out.strip() == f"phevsim {phevsim.__version__}"


def test_vehicle_fields_lists_every_parameter_thesis():
    r = runner.invoke(app, ["vehicle", "fields", "--vehicle", "thesis", "--json"])
    assert r.exit_code == 0
    rows = {x["path"]: x for x in json.loads(r.stdout)["fields"]}
    m = rows["chassis.mass_kg"]
    assert m["unit"] == "kg" and m["bounds"] == {"gt": 100, "lt": 20000} and m["value"] == 2250.0
    assert rows["engine.fuel.lower_heating_value_j_per_kg"]["value"] == 29.0e6
    r = runner.invoke(app, ["vehicle", "fields", "--vehicle", "thesis", "--section", "traction"])
    assert r.exit_code == 0 and "friction_coefficient" in r.stdout and "chassis" not in r.stdout


def test_cycles_export_round_trips(tmp_path):
    rc, out, _ = cli("cycles", "--export", "udds")
    assert rc == 0
    p = tmp_path / "u.csv"
    p.write_text(out)
    a, b = phevsim.load_cycle(p), phevsim.load_cycle("udds")
    assert np.allclose(a.speed_mps, b.speed_mps, rtol=1e-5) and np.array_equal(a.time_s, b.time_s)
    out = tmp_path / "e.csv"
    assert runner.invoke(app, ["cycles", "--export", "eec", "--out", str(out)]).exit_code == 0
    assert set(pd.read_csv(out).columns) == {"time_s", "speed_mps", "grade", "key", "shifter", "brake_hold"}
    assert runner.invoke(app, ["cycles", "--export", "eec", "--out", str(out)]).exit_code == 2   # exists


@pytest.mark.parametrize("name, km", [("wltc1", 11.4), ("wltc2", 22.6), ("nedc", 11.0)])
def test_more_standard_cycles(name, km):
    from phevsim.cycles import SOURCES
    c = phevsim.load_cycle(name)
    assert abs(c.distance_m / 1000 - km) < 0.1
    assert "EUPL" in SOURCES[name]


def test_compare_two_vehicles_run_thesis_original():
    r = runner.invoke(app, ["compare", "thesis", "original", "--event", "run", "--cycle", "505", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    f = next(x for x in d["figures"] if x["key"] == "electric_wh_per_km")
    assert f["difference"]["original"] == pytest.approx(f["values"]["original"] - f["values"]["thesis"])
    assert set(d["warnings"]) == {"thesis", "original"}
    assert runner.invoke(app, ["compare", "thesis", "--event", "run"]).exit_code == 2
    assert runner.invoke(app, ["compare", "thesis", "stock", "--event", "bogus"]).exit_code == 2


def test_compare_pttr_thesis_original_on_the_eec():
    """The issue's own command: `compare pttr thesis original --event eec` prints every E&EC figure of
    the three side by side (the same as each one's `phevsim eec`), with the difference from pttr, the
    charge-corrected CS fuel among them."""
    from phevsim.events.eec import run_eec
    r = runner.invoke(app, ["compare", "pttr", "thesis", "original", "--event", "eec", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["vehicles"] == ["pttr", "thesis", "original"] and d["reference"] == "pttr"
    fig = {f["key"]: f for f in d["figures"]}
    assert {"cd_range_km", "cs_fuel_lge_per_100km", "cs_fuel_lge_per_100km_corrected", "uf_total_wh_per_km"} <= set(fig)
    own = run_eec("thesis")[0]
    assert fig["cd_range_km"]["values"]["thesis"] == pytest.approx(own["cd_range_km"], rel=1e-12)
    for key in ("cd_range_km", "cs_fuel_lge_per_100km_corrected"):
        f = fig[key]
        for n in ("thesis", "original"):
            assert f["difference"][n] == pytest.approx(f["values"][n] - f["values"]["pttr"])
    table = runner.invoke(app, ["compare", "pttr", "thesis", "--event", "eec"])
    assert table.exit_code == 0 and "CS fuel, charge-corrected" in table.output


def test_named_fuels_take_their_own_properties_thesis():
    v = phevsim.load_vehicle("thesis", {"engine.fuel.name": "gasoline"})
    assert (v.engine.fuel.lower_heating_value_j_per_kg, v.engine.fuel.density_kg_per_l) == (43.0e6, 0.745)
    with pytest.raises(InputError, match="fuel 'diesel' is not one phevsim knows"):
        phevsim.load_vehicle("thesis", {"engine.fuel.name": "diesel"})
    with pytest.raises(InputError, match="contradicts the fuel 'E85'"):
        phevsim.load_vehicle("stock", {"engine.fuel.name": "E85"})


@pytest.mark.parametrize("ov, match", [
    ({"transmission.ratios": [4.58, 4.6, 1.91, 1.45, 1.0, 0.75]}, "gear 2 .* is not below gear 1"),
    ({"controller.cs_switch_soc": 0.5}, "cs_switch_soc .* is above controller.cs_target_soc"),
])
def test_rules_across_fields_thesis(ov, match):
    with pytest.raises(InputError, match=match):
        phevsim.load_vehicle("thesis", ov)


def test_compile_notice_when_the_cache_is_cold(tmp_path, monkeypatch, capsys):
    from phevsim.core import jit
    probe = "import phevsim.core.jit as j, phevsim.core.kernel as k; print(j.cache_is_cold(k.run))"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    cold = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env)
    assert cold.stdout.strip() == "True"
    phevsim.simulate("thesis", "505")
    assert jit.cache_is_cold() is False
    capsys.readouterr()   # (a cold cache's own notice, if this process compiled just now)
    monkeypatch.setattr(simmod, "_announced", False)
    monkeypatch.setattr(jit, "cache_is_cold", lambda *a: True)
    simmod.announce_compile()
    simmod.announce_compile()
    assert capsys.readouterr().err == "phevsim: compiling the simulation kernel (once per install, about a minute)\n"


# ------------------------------------------------------------------------------------------------ plots
def test_plots_without_a_motor_have_no_motor_panel_stock(tmp_path):
    from phevsim.reporting.plotting import plot_run
    import matplotlib.pyplot as plt
    made = []
    orig = plt.Figure.savefig

    def spy(fig, *a, **kw):
        made.append([ax.get_xlabel() for ax in fig.axes] + [ax.get_ylabel() for ax in fig.axes])
        return orig(fig, *a, **kw)
    plt.Figure.savefig = spy
    try:
        plot_run(phevsim.simulate("stock", "505"), tmp_path / "s.png")
        plot_run(phevsim.simulate("thesis", "505"), tmp_path / "t.png")
    finally:
        plt.Figure.savefig = orig
    assert "motor speed [rpm]" not in made[0] and "engine speed [rpm]" in made[0]
    assert "motor speed [rpm]" in made[1]
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG"


def test_integer_axes():
    from phevsim.reporting.plotting import integer_axis
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots()
    integer_axis(ax, [0, 1, 3, 6], {0: "N"})
    assert list(ax.get_yticks()) == [0, 1, 2, 3, 4, 5, 6]
    assert ax.get_yticklabels()[0].get_text() == "N"
    plt.close(fig)


def test_report_road_rows_are_named():
    from phevsim.reporting.report import _audit_html
    a = phevsim.simulate("thesis", "505").audit.as_dict()
    h = _audit_html(a)
    assert "tractive_pos_kwh" not in h and "tractive energy, positive" in h


@pytest.mark.parametrize("name", ["half.asc", "half.blf", "half.log"])
def test_a_half_truncated_can_log_is_flagged_thesis(tmp_path, name):
    """A CAN log cut half-way (a text log's lines, a .blf's bytes) is read up to where it ends; the
    comparison with the whole 505 run says the log is truncated and is not meaningful (exit 3)."""
    import shutil
    from test_validation_synth import DATA, truth, write_can
    full = write_can(truth(), tmp_path / ("full" + name[4:]))
    data = full.read_bytes()
    if name.endswith(".blf"):
        cut = data[:len(data) // 2]
    else:
        lines = data.splitlines(keepends=True)
        cut = b"".join(lines[:len(lines) // 2])
    (tmp_path / name).write_bytes(cut)
    for f in ("can_map.yaml", "phevsim_test.dbc"):
        shutil.copy(DATA / f, tmp_path / f)
    r = runner.invoke(app, ["validate", "--vehicle", "thesis", "--data", str(tmp_path / name), "--map",
                            str(tmp_path / "can_map.yaml"), "--cycle", "505", "--json"])
    assert r.exit_code == 3, r.output
    d = json.loads(r.stdout[r.stdout.index("{"):r.stdout.rindex("}") + 1])
    assert "truncated_log" in codes(d["warnings"]) and d["meaningful"] is False
