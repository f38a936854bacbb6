"""``phevsim gui`` end to end in headless Chromium: what a new user does, checked against the CLI.

Few tests, each a user's whole task (every start of Chromium costs seconds): a UDDS run whose summary
must equal ``phevsim run --soc0 0.8 --cycle udds --json``; the bad inputs; two vehicles compared and
the edited vehicle downloaded and run by the CLI; the other events, the measured-log comparison and
cancelling a long run while the page stays responsive; two pages at once.
"""
from __future__ import annotations

import json
import re
import subprocess
from decimal import Decimal
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
import selenium.webdriver  # noqa: F401  (these tests drive Chromium through selenium: conftest.browser_factory)

import phevsim
from phevsim.vehicle.config import DEFAULT_VEHICLE
from phevsim.gui import views as V

from .conftest import VIEW_TIMEOUT_S, phevsim_exe


def cli_json(*args) -> dict:
    out = subprocess.run([phevsim_exe(), *args, "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def assert_same_to_shown_digits(shown: dict, expected: dict, keys=None):
    """Each value shown equals the CLI's to the digits shown (half a unit of its last digit)."""
    keys = keys or [k for k in expected if not isinstance(expected[k], (dict, list))]
    checked = 0
    for k in keys:
        assert k in shown, f"{k} is not shown"
        want, text = expected[k], shown[k]
        if want is None:
            assert text == "-", (k, text)
        elif isinstance(want, bool):
            assert text == ("yes" if want else "no"), (k, text)
        elif isinstance(want, (int, float)):
            half = 0.5 * 10.0 ** Decimal(text).as_tuple().exponent
            assert abs(float(text) - want) <= half * (1 + 1e-9), (k, text, want)
        else:
            assert text == str(want), (k, text, want)
        checked += 1
    return checked


def test_udds_summary_matches_cli(gui_url, browser_factory):
    p = browser_factory(gui_url)
    assert p.by_id("vehicle-preset").text.strip() == DEFAULT_VEHICLE
    p.shot("vehicle")
    p.set("soc0", "0.8")
    assert p.by_id("cycle-name").text.strip() == "udds"
    shown = p.run_summary()
    p.wait(lambda: p.css("#speed-graph .main-svg"), VIEW_TIMEOUT_S, "the speed plot")
    cli = cli_json("run", "--soc0", "0.8", "--cycle", "udds")
    assert cli["vehicle"] == DEFAULT_VEHICLE
    n = assert_same_to_shown_digits(shown, cli)
    assert n == len([k for k in cli if not isinstance(cli[k], (dict, list))]) > 30
    assert shown["soc_start"] == "0.8"
    p.shot("summary")


def test_bad_inputs_get_a_message_beside_them(gui_url, browser_factory, tmp_path):
    p = browser_factory(gui_url)
    # a cycle with a NaN speed: the message names the file and the row, beside the upload
    bad_cycle = tmp_path / "nan_cycle.csv"
    bad_cycle.write_text("time_s,speed_mps\n0,0\n1,nan\n2,1\n3,0\n")
    p.upload("cycle-upload", bad_cycle)
    msg = p.wait_text("cycle-upload-msg", r"nan_cycle\.csv")
    assert "line 3" in msg.string and "err" in p.by_id("cycle-upload-msg").get_attribute("class")
    assert p.by_id("cycle-name").text.strip() == "udds"          # the bad file was not taken
    # a YAML that does not parse, and one with an unknown field
    (tmp_path / "broken.yaml").write_text("chassis: [mass_kg: 1\n")
    p.upload("vehicle-upload", tmp_path / "broken.yaml")
    assert "not valid YAML" in p.wait_text("vehicle-upload-msg", r"broken\.yaml").string
    (tmp_path / "typo.yaml").write_text("base: thesis\nchassis:\n  mass_kgg: 1500\n")
    p.upload("vehicle-upload", tmp_path / "typo.yaml")
    assert "chassis.mass_kgg: unknown field" in p.wait_text("vehicle-upload-msg", r"typo\.yaml").string
    assert p.by_id("vehicle-preset").text.strip() == DEFAULT_VEHICLE
    # an upload over 100 MB is refused by the page before it is read
    big = tmp_path / "huge_cycle.csv"
    with open(big, "wb") as f:
        f.truncate(101 * 10**6)
    p.upload("cycle-upload", big)
    assert "over the 100 MB upload limit" in p.wait_text("cycle-upload-msg", r"huge_cycle\.csv: 101\.0 MB").string
    # a field out of range: its error beside it, and the run refused until it is fixed
    mass = p.param("chassis.mass_kg")
    p.type_into(mass, "50")
    p.wait(lambda: "greater than 100" in p.param_error("chassis.mass_kg").text, 10, "the field's error")
    assert "1 field(s) in error" in p.text("vehicle-status")
    p.shot("field_error")
    p.by_id("run").click()
    p.wait_text("run-error", r"chassis\.mass_kg")
    assert p.n_runs() == 0
    p.type_into(p.param("chassis.mass_kg"), "2250")
    p.wait(lambda: p.param_error("chassis.mass_kg").text == "", 10, "the error to clear")
    # a field of a closed section, found with the filter
    p.type_into(p.by_id("editor-filter"), "motor.peak")
    p.wait_text("editor-note", r"field\(s\) match 'motor.peak'")
    assert not p.css('[id*=\'"path":"chassis.mass_kg"\']')
    p.type_into(p.param("motor.peak_torque_nm"), "-5")
    p.wait(lambda: "greater than 0" in p.param_error("motor.peak_torque_nm").text, 10, "the field's error")
    p.by_id("reset-edits").click()
    p.wait(lambda: p.param_error("motor.peak_torque_nm").text == "" and
           p.param("motor.peak_torque_nm").get_attribute("value") != "-5", 10, "the edits to be reset")
    # options checked by the simulation come back beside their input
    p.set("soc0", "1.5")
    p.run_and_wait()
    assert "SOC must be between 0 and 1" in p.wait_text("soc0-error", "SOC").string
    p.set("soc0", "0.9")
    p.set("dt", "fast")
    p.by_id("run").click()
    assert "not a number" in p.wait_text("dt-error", "fast").string
    p.set("dt", "0.01")
    p.set("output-dt", "0.015")
    p.run_and_wait()
    assert "whole multiple" in p.wait_text("output-dt-error", "multiple").string
    p.set("output-dt", "")
    # the server is still up and runs
    assert "done in" in p.run_and_wait()
    p.wait(lambda: p.n_runs() == 1, 10, "one run kept")


def wait_download(p, pattern, timeout=60) -> Path:
    def found():
        hits = [f for f in p.download_dir.glob(pattern) if not f.name.endswith(".crdownload")]
        return hits[0] if hits and hits[0].stat().st_size > 0 else None
    return p.wait(found, timeout, f"a download {pattern}")


def test_compare_two_vehicles_and_run_the_edited_one_with_the_cli(gui_url, browser_factory, tmp_path):
    p = browser_factory(gui_url)
    p.set("soc0", "0.8")
    first = p.run_summary()
    p.choose("vehicle-preset", "stock")
    p.wait_text("vehicle-status", r"^stock")
    second = p.run_summary()
    assert first["vehicle"] == DEFAULT_VEHICLE and float(second["fuel_kg"]) > 0 == float(first["fuel_kg"])
    p.tab("Compare")
    p.wait(lambda: p.css("#compare-table td[data-key]") and p.css("#compare-graph .legend .traces"), VIEW_TIMEOUT_S,
           "the comparison")
    cells = p.cells("compare-table")
    runs = sorted({r for r, _, _ in cells})
    assert len(runs) == 2
    table = {(r, k): t for r, k, t in cells}
    by_vehicle = {table[(r, "vehicle")]: r for r in runs}
    for key in ("fuel_kg", "distance_km", "battery_energy_out_kwh", "soc_end", "trace_miss_pct"):
        assert table[(by_vehicle[DEFAULT_VEHICLE], key)] == first[key]
        assert table[(by_vehicle["stock"], key)] == second[key]
    legend = {e.text for e in p.css("#compare-graph .legend .traces")}
    assert any("stock" in t for t in legend) and any(DEFAULT_VEHICLE in t for t in legend)
    p.shot("compare")
    # edit the default vehicle, run it, download it and run the file with the command line
    p.choose("vehicle-preset", DEFAULT_VEHICLE)
    p.wait_text("vehicle-status", "as shipped")
    p.tab("Vehicle")
    p.type_into(p.param("name"), "heavier")
    p.type_into(p.param("chassis.mass_kg"), "2400")
    p.wait_text("vehicle-status", r"2 field\(s\) edited")
    edited = p.run_summary()
    assert edited["vehicle"] == "heavier"
    p.tab("Downloads")
    p.by_id("dl-vehicle-btn").click()
    yaml_file = wait_download(p, "heavier.yaml")
    doc = yaml.safe_load(yaml_file.read_text())
    assert doc["name"] == "heavier" and doc["chassis"]["mass_kg"] == 2400
    p.by_id("dl-csv-btn").click()
    csv_file = wait_download(p, "heavier_udds_run3.csv")
    cli_csv = tmp_path / "cli.csv"
    cli = cli_json("run", "--vehicle", str(yaml_file), "--soc0", "0.8", "--cycle", "udds", "--out", str(cli_csv))
    assert assert_same_to_shown_digits(edited, cli) > 30
    assert cli["fuel_kg"] == 0 and cli["battery_energy_out_kwh"] > float(first["battery_energy_out_kwh"])
    pd.testing.assert_frame_equal(pd.read_csv(csv_file), pd.read_csv(cli_csv))
    p.shot("downloads")
    # the downloaded file, uploaded as a vehicle, runs the same
    p.upload("vehicle-upload", yaml_file)
    p.wait_text("vehicle-upload-msg", r"heavier\.yaml: loaded")
    p.wait(lambda: "file: heavier.yaml" in p.by_id("vehicle-preset").text, 10, "the uploaded vehicle chosen")
    again = p.run_summary()
    assert {k: v for k, v in again.items()} == edited


def shown_cells(p, table_id) -> dict:
    return {k: t for _, k, t in p.cells(table_id)}


def synthetic_log(tmp_path, delay_s=7.5):
    """The thesis on 505 seen by a logger started ``delay_s`` early, 10 Hz, mph and %, speed 1 % high."""
    ts = phevsim.simulate("thesis", "505").timeseries
    t = np.arange(0.0, ts.time_s.iloc[-1] + delay_s + 5.0, 0.1)
    rng = np.random.default_rng(3)
    v = np.interp(t - delay_s, ts.time_s, ts.speed_mph, left=0.0, right=0.0) * 1.01
    v = np.maximum(v + rng.normal(0.0, 0.05, len(t)), 0.0)
    soc = np.interp(t - delay_s, ts.time_s, ts.soc, left=ts.soc.iloc[0], right=ts.soc.iloc[-1]) * 100.0
    log = tmp_path / "road_log.csv"
    pd.DataFrame({"Time [s]": t, "Speed [mph]": v, "SOC [%]": soc}).to_csv(log, index=False)
    cmap = tmp_path / "road_map.yaml"
    cmap.write_text('time:\n  column: "Time [s]"\n  unit: s\nchannels:\n  speed_mps: "Speed [mph]"\n'
                    '  soc: "SOC [%]"\n')
    return log, cmap


def compare_uploaded_log(p, log, cmap, dbc=None, cycle=None) -> dict:
    """Upload a measured log (and its DBC) and its channel map in the Validation tab, run the comparison and
    return the cells shown (source and per-signal)."""
    p.upload("val-log-upload", log)
    p.wait_text("val-log-upload-msg", re.escape(Path(log).name) + ": .* uploaded")
    if dbc is not None:
        p.upload("val-dbc-upload", dbc)
        p.wait_text("val-dbc-upload-msg", re.escape(Path(dbc).name) + ": .* uploaded")
    p.upload("val-map-upload", cmap)
    p.wait_text("val-map-upload-msg", re.escape(Path(cmap).name) + ": .* uploaded")
    if cycle is not None:
        p.choose("val-cycle", cycle)
    p.run_and_wait("val-run")
    p.wait(lambda: shown_cells(p, "val-source").get("offset_s") and Path(log).name in p.text("val-source"), 60,
           f"the comparison of {Path(log).name}")
    return shown_cells(p, "val-source") | shown_cells(p, "val-signals")


def test_events_views_report_and_measured_log(gui_url, browser_factory, tmp_path):
    p = browser_factory(gui_url)
    p.choose("vehicle-preset", "thesis")
    # performance events
    p.radio("event", "performance")
    assert "done in" in p.run_and_wait()
    p.tab("Event")
    p.wait(lambda: shown_cells(p, "perf-table") and p.css("#perf-speed-graph .main-svg"), VIEW_TIMEOUT_S, "the performance view")
    cli = cli_json("performance", "--vehicle", "thesis", "--mode", "hybrid")
    keys = [k for k, _, _ in V.PERF_ROWS]
    assert assert_same_to_shown_digits(shown_cells(p, "perf-table"), cli, keys) == len(keys)
    legend = " ".join(e.text for e in p.css("#perf-speed-graph .legend .traces"))
    assert "0-60 mph" in legend and "50-70 mph" in legend and "60-0 mph" in legend
    p.shot("event_performance")
    # the E&EC event
    p.radio("event", "eec")
    assert "done in" in p.run_and_wait()
    p.tab("Event")
    p.wait(lambda: shown_cells(p, "eec-table") and p.css("#eec-periods td"), VIEW_TIMEOUT_S, "the E&EC tables")
    cli = cli_json("eec", "--vehicle", "thesis")
    keys = [k for k, _, _ in V.EEC_ROWS]
    assert assert_same_to_shown_digits(shown_cells(p, "eec-table"), cli, keys) == len(keys)
    periods = [r.text for r in p.css("#eec-periods tbody tr")]
    assert len(periods) == len(cli["periods"]) and periods[0].startswith(cli["periods"][0]["segment"])
    p.shot("event_eec")
    for tab, sel, name in (("Time series", "#ts-graph .main-svg", "timeseries"),
                           ("Operating points", "#motor-map .main-svg", "maps"),
                           ("SOC & mode", "#soc-graph .main-svg", "soc"),
                           ("Energy audit", "#sankey .sankey", "audit")):
        p.tab(tab)
        p.wait(lambda: p.css(sel), VIEW_TIMEOUT_S, f"the {tab} view")
        p.shot(name)
    nodes = {e.text for e in p.css("#sankey .sankey .node-label")}
    assert {"fuel", "battery: energy released", "wheels", "losses", "motor (generating)"} <= nodes
    assert [r.find_elements("css selector", "td")[0].text for r in p.css("#audit-table tbody tr")][:4] == [
        "engine", "clutch", "transmission", "battery"]
    # the 4-cycle
    p.radio("event", "four_cycle")
    assert "done in" in p.run_and_wait()
    p.tab("Event")
    rows = p.wait(lambda: p.css("#four-cycle-table tbody tr"), VIEW_TIMEOUT_S, "the 4-cycle table")
    cli = cli_json("four-cycle", "--vehicle", "thesis")
    weighted = rows[-1].text.split()
    assert weighted[0] == "weighted" and float(weighted[3]) == round(cli["cs_fuel_lge_per_100km"], 2)
    assert float(weighted[2]) == round(cli["cd_electric_wh_per_km"], 1)
    p.shot("event_four_cycle")
    # the HTML report of the vehicle
    p.tab("Downloads")
    p.run_and_wait("report-build")
    report = wait_download(p, "phevsim_report_thesis.html")
    html = report.read_text(encoding="utf-8")
    assert "Scoreboard" in html and "<script" not in html and "phevsim-gui-" not in html
    # a measured log: aligned and compared, the same figures as the Python API gives
    log, cmap = synthetic_log(tmp_path)
    p.tab("Validation")
    p.upload("val-log-upload", log)
    p.wait_text("val-log-upload-msg", "road_log.csv: .* uploaded")
    p.upload("val-map-upload", cmap)
    p.wait_text("val-map-upload-msg", "road_map.yaml: .* uploaded")
    p.choose("val-cycle", "505")
    p.run_and_wait("val-run")
    p.wait(lambda: shown_cells(p, "val-signals") and p.css("#val-graph .main-svg"), VIEW_TIMEOUT_S, "the comparison")
    from phevsim.calibration.scoreboard import compare_log
    ref = compare_log("thesis", None, log, cmap, cycle="505").as_dict()
    assert abs(ref["alignment"]["global"]["offset_s"] - 7.5) < 0.2
    shown = shown_cells(p, "val-source") | shown_cells(p, "val-signals")
    want = {"offset_s": ref["alignment"]["global"]["offset_s"]}
    for sig, m in ref["signals"].items():
        want.update({f"{sig}.{k}": m[k] for k in ("mae", "rmse", "r2", "mean_error")})
    assert assert_same_to_shown_digits(shown, want) == len(want) > 5
    p.shot("validation")
    # a CAN log with its DBC: the channel map names the DBC, uploaded beside it
    import test_validation_synth as synth
    can_log = synth.write_can(synth.truth(), tmp_path / "bus.asc")
    shown = compare_uploaded_log(p, can_log, synth.DATA / "can_map.yaml", dbc=synth.DBC)
    assert abs(float(shown["offset_s"]) - synth.DELAY_S) < 0.2
    assert float(shown["speed_mps.r2"]) > 0.99 and "battery_current_a.mae" in shown


def test_cancel_a_long_run_and_a_100hz_eec_stays_light(gui_url, browser_factory):
    p = browser_factory(gui_url)
    p.choose("vehicle-preset", "thesis")
    p.radio("event", "eec")
    p.set("output-dt", "0.01")              # 100 Hz: 1 087 501 samples a channel
    p.set("dt", "0.0005")                   # a long run (21.75 million steps) to cancel
    p.by_id("run").click()
    p.wait_text("status", r"running, [1-9]\d* %", timeout=120)
    # the page answers while the worker simulates
    p.type_into(p.param("chassis.mass_kg"), "50")
    p.wait(lambda: "greater than 100" in p.param_error("chassis.mass_kg").text, VIEW_TIMEOUT_S, "the field's error")
    assert "running" in p.text("status")
    p.shot("running")
    p.by_id("cancel").click()
    p.wait_text("status", "cancelled after")
    assert p.n_runs() == 0
    p.type_into(p.param("chassis.mass_kg"), "2250")
    p.wait(lambda: p.param_error("chassis.mass_kg").text == "", 10, "the error to clear")
    p.set("dt", "0.01")
    # the same run to the end: every view draws at most 2 x 1500 points a line, and a zoom refines
    assert "done in" in p.run_and_wait()
    p.tab("Time series")
    p.wait(lambda: p.css("#ts-graph .main-svg"), 60, "the time series")
    lengths = p.d.execute_script("return document.querySelector('#ts-graph .js-plotly-plot')._fullData"
                                 ".map(t => t.x.length)")
    assert len(lengths) == 4 and max(lengths) <= 3002
    p.d.execute_script("Plotly.relayout(document.querySelector('#ts-graph .js-plotly-plot'), "
                       "{'xaxis.range': [2000, 2010]})")
    first = "const d = document.querySelector('#ts-graph .js-plotly-plot')._fullData[0].x; "
    p.wait(lambda: p.d.execute_script(first + "return d.length > 900 && d.length < 1100 && d[1] >= 2000;"), 60,
           "the zoomed view at full resolution: "
           + str(p.d.execute_script(first + "return [d.length, d[0], d[1], d[d.length - 1]];")))


def test_two_pages_at_once_keep_their_own_runs(gui_url, browser_factory):
    a, b = browser_factory(gui_url), browser_factory(gui_url)
    a.choose("vehicle-preset", "thesis")
    b.choose("vehicle-preset", "original")
    a.set("soc0", "0.8")
    b.set("soc0", "0.5")
    old_a, old_b = a.text("status"), b.text("status")
    a.by_id("run").click()
    b.by_id("run").click()          # both pages' runs are on the server at the same time
    for p, old in ((a, old_a), (b, old_b)):
        p.wait(lambda: p.text("status") != old and "done in" in p.text("status"), 120, "the run")
    sa = a.wait(lambda: a.summary().get("soc_start") and a.summary(), VIEW_TIMEOUT_S, "page a's summary")
    sb = b.wait(lambda: b.summary().get("soc_start") and b.summary(), VIEW_TIMEOUT_S, "page b's summary")
    assert (sa["vehicle"], sa["soc_start"]) == ("thesis", "0.8")
    assert (sb["vehicle"], sb["soc_start"]) == ("original", "0.5")
    for p in (a, b):
        p.wait(lambda: p.n_runs() == 1, 10, "one run on each page")
        assert p.text("status").startswith("#1 ")


def test_an_uploaded_cycle_its_trace_miss_its_parquet_series_and_an_mdf_log(gui_url, browser_factory, tmp_path):
    """A good cycle CSV uploaded runs as `phevsim run --cycle FILE` does; a cycle the car cannot follow has
    its trace-miss spans shaded on the speed plot; the Parquet download is the CLI's time series; an MDF 4
    log with its channel map is aligned and compared."""
    p = browser_factory(gui_url)
    t = np.arange(0.0, 71.0)
    v = np.clip((t - 5.0) / 4.0, 0.0, 1.0) * 26.8          # 0-60 mph in 4 s: beyond the car, a trace miss
    v = np.where(t > 45.0, np.maximum(26.8 - (t - 45.0) * 2.0, 0.0), v)
    cyc = tmp_path / "sprint.csv"
    pd.DataFrame({"time_s": t, "speed_mps": v}).to_csv(cyc, index=False)
    p.upload("cycle-upload", cyc)
    p.wait_text("cycle-upload-msg", r"sprint\.csv: 70 s")
    assert "file: sprint.csv" in p.by_id("cycle-name").text
    p.set("soc0", "0.8")
    shown = p.run_summary()
    cli_csv = tmp_path / "cli.csv"
    cli = cli_json("run", "--cycle", str(cyc), "--soc0", "0.8", "--out", str(cli_csv))
    assert assert_same_to_shown_digits(shown, cli) > 30 and cli["trace_miss_pct"] > 5
    p.wait(lambda: p.css("#speed-graph .main-svg"), VIEW_TIMEOUT_S, "the speed plot")
    legend = " ".join(e.text for e in p.css("#speed-graph .legend .traces"))
    assert "trace miss" in legend
    p.shot("trace_miss")
    p.tab("Downloads")
    p.by_id("dl-parquet-btn").click()
    parquet = wait_download(p, "*.parquet")
    pd.testing.assert_frame_equal(pd.read_parquet(parquet), pd.read_csv(cli_csv), check_dtype=False)
    # an MDF 4 log of the thesis on 505 (tests/validation's synthetic drive), its channel map beside it
    import test_validation_synth as synth
    mf4 = synth.write_mdf(synth.truth(), tmp_path / "drive.mf4")
    p.choose("vehicle-preset", "thesis")
    p.wait_text("vehicle-status", r"^thesis")
    p.tab("Validation")
    shown = compare_uploaded_log(p, mf4, synth.DATA / "mdf_map.yaml", cycle="505")
    assert abs(float(shown["offset_s"]) - synth.DELAY_S) < 0.2
    assert float(shown["soc.r2"]) > 0.99 and "motor_temp_c.mae" in shown
