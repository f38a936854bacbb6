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
    status = p.run_and_wait()
    assert "done in" in status, (status, p.text("run-error"))
    p.wait(lambda: p.css("#speed-graph .main-svg") and p.summary(), 30, "the summary and its plot")
    shown = p.summary()
    cli = cli_json("run", "--soc0", "0.8", "--cycle", "udds")
    assert cli["vehicle"] == DEFAULT_VEHICLE
    n = assert_same_to_shown_digits(shown, cli)
    assert n == len([k for k in cli if not isinstance(cli[k], (dict, list))]) > 30
    assert shown["soc_start"] == "0.8"
    p.shot("summary")
