"""The measured figures of the car the presets model (the calibration set), read from the data file
beside the presets, ``presets/pttr.measured.yaml``.

Each figure has a key (its unit in the name, as everywhere: ``accel_0_60_motor_s``), a ``value`` (a
number, or a list of numbers: the motor dyno's range and operating points), a ``unit`` ("-" for a
dimensionless one), a ``label`` and a ``source`` (where the figure comes from). The scoreboard
(:mod:`phevsim.calibration.scoreboard`), the E&EC event (:mod:`phevsim.events.eec`) and the calibrations
(:mod:`phevsim.calibration`) read their measured numbers here: a figure is written once, in that file.

    >>> from phevsim import measured
    >>> measured.value("accel_0_60_motor_s")
    11.3
    >>> measured.figure("cd_battery_energy_kwh").unit
    'kWh'
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from importlib import resources

import yaml

from ..errors import InputError

PRESET_DIR = "presets"
# the car every preset models; its measured figures are in <CAR>.measured.yaml beside the presets
CAR = "pttr"
SUFFIX = ".measured.yaml"
FIELDS = ("value", "unit", "label", "source")


@dataclass(frozen=True)
class MeasuredFigure:
    key: str
    value: float | tuple[float, ...]
    unit: str
    label: str
    source: str


def file_name(car: str = CAR) -> str:
    return car + SUFFIX


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def parse(data, label: str) -> dict[str, MeasuredFigure]:
    """The figures of a parsed measured-figures mapping; a malformed entry is one line naming it."""
    if not isinstance(data, dict) or not isinstance(data.get("figures"), dict) or not data["figures"]:
        raise InputError(f"{label}: expected a mapping with a non-empty 'figures' mapping")
    out = {}
    for key, entry in data["figures"].items():
        where = f"{label}: figures.{key}"
        if not isinstance(entry, dict):
            raise InputError(f"{where}: expected a mapping of {', '.join(FIELDS)}")
        missing = [f for f in FIELDS if f not in entry]
        unknown = [f for f in entry if f not in FIELDS]
        if missing or unknown:
            raise InputError(f"{where}: " + "; ".join(
                ([f"missing {', '.join(missing)}"] if missing else []) + ([f"unknown {', '.join(unknown)}"] if unknown else [])))
        v = entry["value"]
        if isinstance(v, list):
            if not v or not all(_number(x) for x in v):
                raise InputError(f"{where}.value: expected a finite number or a non-empty list of them, not {v!r}")
            v = tuple(float(x) for x in v)
        elif _number(v):
            v = float(v)
        else:
            raise InputError(f"{where}.value: expected a finite number or a non-empty list of them, not {v!r}")
        for f in ("unit", "label", "source"):
            if not isinstance(entry[f], str) or not entry[f].strip():
                raise InputError(f"{where}.{f}: expected a non-empty text")
        out[str(key)] = MeasuredFigure(str(key), v, entry["unit"], entry["label"], entry["source"])
    return out


@cache
def figures(car: str = CAR) -> dict[str, MeasuredFigure]:
    """{key: MeasuredFigure} of the car's measured figures, in the file's order."""
    name = file_name(car)
    ref = resources.files("phevsim").joinpath(PRESET_DIR, name)
    label = f"{PRESET_DIR}/{name}"
    if not ref.is_file():
        raise InputError(f"{label}: no measured figures of {car!r}")
    try:
        data = yaml.safe_load(ref.read_text())
    except yaml.YAMLError as e:
        raise InputError(f"{label}: not valid YAML ({getattr(e, 'problem', e)})") from None
    return parse(data, label)


def figure(key: str, car: str = CAR) -> MeasuredFigure:
    figs = figures(car)
    if key not in figs:
        raise InputError(f"{PRESET_DIR}/{file_name(car)}: no measured figure {key!r} (there are {', '.join(figs)})")
    return figs[key]


def value(key: str, car: str = CAR):
    """The value of one measured figure (a float, or a tuple of floats)."""
    return figure(key, car).value
