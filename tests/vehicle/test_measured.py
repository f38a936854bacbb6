"""The measured figures of the car: one data file beside the presets, read by every module that compares
with them (scoreboard, E&EC, calibration)."""
import math

import pytest
import yaml
from importlib import resources

from phevsim.calibration import calibrate as cal
from phevsim.vehicle import config
from phevsim.events import eec
from phevsim.vehicle import measured
from phevsim.calibration import scoreboard as sb
from phevsim.errors import InputError


def _file():
    return yaml.safe_load(resources.files("phevsim").joinpath("presets", measured.file_name()).read_text())


def test_every_figure_has_value_unit_label_and_source():
    figs = measured.figures()
    assert set(figs) == set(_file()["figures"])
    for k, f in figs.items():
        vals = f.value if isinstance(f.value, tuple) else (f.value,)
        assert vals and all(isinstance(v, float) and math.isfinite(v) for v in vals), k
        assert f.unit.strip() and f.label.strip() and f.source.strip(), k


def test_the_readers_take_their_numbers_from_the_file():
    raw = {k: e["value"] for k, e in _file()["figures"].items()}
    for f in sb.FIGURES:
        assert f.measured == raw[f.key] and f.unit == _file()["figures"][f.key]["unit"], f.key
        assert f.reference == _file()["figures"][f.key]["source"]
    assert cal.MEASURED_0_60_MOTOR_S == raw["accel_0_60_motor_s"]
    assert cal.MEASURED_0_60_HYBRID_S == raw["accel_0_60_hybrid_s"]
    assert cal.MEASURED_CD_WH_PER_MI_TRAILER == raw["cd_battery_wh_per_mi"]
    assert cal.PROJECTED_CD_WH_PER_MI_NO_TRAILER == raw["cd_battery_wh_per_mi_no_trailer"]
    assert cal.MEASURED_CD_BATTERY_KWH == raw["cd_battery_energy_kwh"]
    assert cal.MEASURED_CD_RANGE_KM == raw["cd_range_km"]
    assert list(cal.MEASURED_SOC_USED_PCT) == [raw["soc_used_period_1_pct"], raw["soc_used_period_2_pct"]]
    assert list(cal.MEASURED_DYNO_COMBINED_EFFICIENCY) == raw["dyno_combined_efficiency"]
    assert list(cal.DYNO_SPEEDS_RPM) == raw["dyno_speeds_rpm"] and list(cal.DYNO_TORQUES_NM) == raw["dyno_torques_nm"]
    assert eec.MEASURED_DISTANCE_MI == raw["distance_mi"] and eec.EVENT_SCHEDULE_MI == raw["event_schedule_mi"]


def test_the_figures_file_is_not_a_preset():
    assert all(not n.endswith(".measured") for n in config.preset_names())
    assert config.DEFAULT_VEHICLE in config.preset_names()


@pytest.mark.parametrize("entry, words", [
    ({"value": 1.0, "unit": "s", "label": "x"}, "figures.k: missing source"),
    ({"value": 1.0, "unit": "s", "label": "x", "source": "y", "extra": 1}, "figures.k: unknown extra"),
    ({"value": float("nan"), "unit": "s", "label": "x", "source": "y"}, "figures.k.value"),
    ({"value": [], "unit": "s", "label": "x", "source": "y"}, "figures.k.value"),
    ({"value": True, "unit": "s", "label": "x", "source": "y"}, "figures.k.value"),
    ({"value": 1.0, "unit": "", "label": "x", "source": "y"}, "figures.k.unit"),
    (3.0, "figures.k: expected a mapping"),
])
def test_a_malformed_figure_is_one_line_naming_it(entry, words):
    with pytest.raises(InputError) as e:
        measured.parse({"figures": {"k": entry}}, "m.yaml")
    msg = str(e.value)
    assert msg.startswith("m.yaml: ") and words in msg and "\n" not in msg


def test_an_unknown_figure_names_the_file():
    with pytest.raises(InputError, match=r"pttr\.measured\.yaml: no measured figure 'nope'"):
        measured.value("nope")
