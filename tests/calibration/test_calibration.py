"""The complete model's calibration (docs/calibration.md, "The complete model"): the table the doc carries is
the one `phevsim calibrate table` writes, `phevsim calibrate pttr` reproduces every tuned value, each tuned
value lies inside its stated plausible range, and the measured calibration set is met."""
import re
from pathlib import Path

import pytest

import phevsim
from phevsim.calibration import calibrate as cal
from phevsim.calibration.scoreboard import FIGURE, simulate_figures

DOC = Path(__file__).resolve().parents[2] / "docs" / "calibration.md"
BEGIN, END = "<!-- BEGIN calibration-table pttr -->", "<!-- END calibration-table pttr -->"


def test_the_doc_carries_the_table_calibrate_writes():
    text = DOC.read_text(encoding="utf-8")
    assert BEGIN in text and END in text
    doc = text.split(BEGIN, 1)[1].split(END, 1)[0].strip()
    assert doc == cal.tuned_parameter_table("pttr").strip()


def test_the_table_command_prints_the_same():
    from typer.testing import CliRunner

    from phevsim.cli import app
    r = CliRunner().invoke(app, ["calibrate", "table"])
    assert r.exit_code == 0, r.output
    assert r.stdout.strip() == cal.tuned_parameter_table("pttr").strip()


def test_every_tuned_value_lies_in_its_plausible_range():
    v = phevsim.load_vehicle("pttr")
    from phevsim.vehicle.config import _get_path
    for path, unit, plausible, figure in cal.TUNED_TABLE:
        lo, hi = cal.PLAUSIBLE[path]
        assert lo <= _get_path(v, path) <= hi, path
        assert re.search(r"\d", plausible) and figure


def test_the_calibration_set_is_met():
    run = simulate_figures("pttr")
    for key, value in run.values.items():
        assert value is not None, f"{key} not simulated"
        err = abs(100.0 * (value / FIGURE[key].measured - 1.0))
        assert err <= 3.0, (key, value)


def test_the_capacity_fit_is_a_least_squares_minimum():
    """The cell capacity sits at the least of the summed squared residuals of the five figures it moves:
    a step of 0.5 % either way makes the sum larger (the fit is a fit, not one figure matched)."""
    from phevsim.vehicle.config import _get_path
    ah = _get_path(phevsim.load_vehicle("pttr"), "battery.cell_capacity_ah")

    def ss(x):
        return sum(r * r for r in cal.capacity_figure_residuals("pttr", {"battery.cell_capacity_ah": x}).values())
    at = ss(ah)
    assert at < ss(ah * 0.995) and at < ss(ah * 1.005)


@pytest.mark.calibration
def test_calibrate_reproduces_every_tuned_value():
    """`phevsim calibrate pttr` from the shipped preset finds its values again (to the rounding they were
    written with)."""
    r = cal.calibrate_complete("pttr")
    for path, found in r["found"].items():
        shipped = r["shipped"][path]
        assert found == pytest.approx(shipped, rel=2e-3, abs=1e-4), path
