"""``phevsim gui`` end to end in headless Chromium: what a new user does, checked against the CLI.

Few tests, each a user's whole task (every start of Chromium costs seconds): a UDDS run whose summary
must equal ``phevsim run --soc0 0.8 --cycle udds --json``; the bad inputs; two vehicles compared and
the edited vehicle downloaded and run by the CLI; the other events, the measured-log comparison and
cancelling a long run while the page stays responsive; two pages at once.
"""
from __future__ import annotations

import json
import subprocess
import time
from decimal import Decimal
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

import phevsim
from phevsim.config import DEFAULT_VEHICLE

from .conftest import phevsim_exe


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
    p.wait(lambda: p.css("#speed-graph .main-svg"), 30, "the speed plot")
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
    p.wait(lambda: p.css("#compare-table td[data-key]") and p.css("#compare-graph .legend .traces"), 30,
           "the comparison")
    cells = p.css("#compare-table td[data-key]")
    runs = sorted({c.get_attribute("data-run") for c in cells})
    assert len(runs) == 2
    table = {(c.get_attribute("data-run"), c.get_attribute("data-key")): c.text for c in cells}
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
