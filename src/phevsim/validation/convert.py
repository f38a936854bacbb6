"""Unit conversion of measured signals into phevsim's unit-suffixed columns.

The *target* unit of a column is read from its name's suffix (``speed_mps`` -> m/s, ``motor_speed_rpm``
-> rpm, ``motor_temp_c`` -> degC, ``soc`` -> fraction, ...); the *source* unit is the logger's
(channel-map ``unit:``, the DBC or MDF unit, or a CSV header such as ``Speed [mph]``).
A unit string is looked up within the dimension of the target, so ``kn`` means knots for a
speed and kilonewton for a force.

Every conversion factor comes from :mod:`phevsim.units`; this module only maps the spellings loggers
use to them (SI prefixes such as mA or kW are written as powers of ten).
"""
from __future__ import annotations

import re

import numpy as np

from .. import units as U
from ..errors import InputError

KNOT_TO_MPS = U.KNOT_TO_MPS
FTPS_TO_MPS = U.FTPS_TO_MPS
LBFFT_TO_NM = U.LBFFT_TO_NM
PERCENT = U.PERCENT
ZERO_C_K = U.ZERO_C_K

# dimension -> {unit spelling (lower case, spaces removed): (factor to base, offset to base)}
# value_base = value * factor + offset
_UNITS: dict[str, dict[str, tuple[float, float]]] = {
    "speed": {  # base m/s
        "mps": (1.0, 0.0), "m/s": (1.0, 0.0), "ms-1": (1.0, 0.0), "m.s-1": (1.0, 0.0),
        "kmh": (U.KMH_TO_MPS, 0.0), "km/h": (U.KMH_TO_MPS, 0.0), "kph": (U.KMH_TO_MPS, 0.0),
        "kmph": (U.KMH_TO_MPS, 0.0), "km/hr": (U.KMH_TO_MPS, 0.0),
        "mph": (U.MPH_TO_MPS, 0.0), "mi/h": (U.MPH_TO_MPS, 0.0), "mi/hr": (U.MPH_TO_MPS, 0.0),
        "kn": (KNOT_TO_MPS, 0.0), "kt": (KNOT_TO_MPS, 0.0), "kts": (KNOT_TO_MPS, 0.0),
        "knot": (KNOT_TO_MPS, 0.0), "knots": (KNOT_TO_MPS, 0.0),
        "ft/s": (FTPS_TO_MPS, 0.0), "fps": (FTPS_TO_MPS, 0.0),
    },
    "rotation": {  # base rad/s
        "rpm": (U.RPM_TO_RADPS, 0.0), "1/min": (U.RPM_TO_RADPS, 0.0), "min-1": (U.RPM_TO_RADPS, 0.0),
        "min^-1": (U.RPM_TO_RADPS, 0.0), "rev/min": (U.RPM_TO_RADPS, 0.0), "u/min": (U.RPM_TO_RADPS, 0.0),
        "rad/s": (1.0, 0.0), "radps": (1.0, 0.0), "1/s": (1.0, 0.0),
    },
    "current": {"a": (1.0, 0.0), "amp": (1.0, 0.0), "amps": (1.0, 0.0), "ma": (1e-3, 0.0), "ka": (1e3, 0.0)},
    "voltage": {"v": (1.0, 0.0), "volt": (1.0, 0.0), "volts": (1.0, 0.0), "mv": (1e-3, 0.0), "kv": (1e3, 0.0)},
    "power": {"w": (1.0, 0.0), "kw": (1e3, 0.0)},
    "torque": {
        "nm": (1.0, 0.0), "n·m": (1.0, 0.0), "n.m": (1.0, 0.0), "n*m": (1.0, 0.0), "n-m": (1.0, 0.0),
        "knm": (1e3, 0.0), "lbft": (LBFFT_TO_NM, 0.0), "lb-ft": (LBFFT_TO_NM, 0.0), "lbf·ft": (LBFFT_TO_NM, 0.0),
        "lbf-ft": (LBFFT_TO_NM, 0.0), "ft-lb": (LBFFT_TO_NM, 0.0), "ftlb": (LBFFT_TO_NM, 0.0),
    },
    "force": {"n": (1.0, 0.0), "kn": (1e3, 0.0)},
    "distance": {"m": (1.0, 0.0), "km": (U.KM_M, 0.0), "mi": (U.MILE_M, 0.0), "mile": (U.MILE_M, 0.0),
                 "miles": (U.MILE_M, 0.0), "ft": (1.0 / U.FT_PER_M, 0.0)},
    "time": {"s": (1.0, 0.0), "sec": (1.0, 0.0), "ms": (1e-3, 0.0), "us": (1e-6, 0.0), "µs": (1e-6, 0.0),
             "ns": (1e-9, 0.0), "min": (60.0, 0.0), "h": (3600.0, 0.0), "hr": (3600.0, 0.0)},
    "temperature": {  # base K
        "k": (1.0, 0.0), "c": (1.0, ZERO_C_K), "degc": (1.0, ZERO_C_K), "°c": (1.0, ZERO_C_K),
        "deg_c": (1.0, ZERO_C_K), "celsius": (1.0, ZERO_C_K), "f": (5.0 / 9.0, ZERO_C_K - 32.0 * 5.0 / 9.0),
        "degf": (5.0 / 9.0, ZERO_C_K - 32.0 * 5.0 / 9.0), "°f": (5.0 / 9.0, ZERO_C_K - 32.0 * 5.0 / 9.0),
    },
    "massflow": {"kg/s": (1.0, 0.0), "g/s": (1e-3, 0.0), "gps": (1e-3, 0.0), "mg/s": (1e-6, 0.0),
                 "kg/h": (1.0 / 3600.0, 0.0), "g/h": (1e-3 / 3600.0, 0.0)},
    "mass": {"kg": (1.0, 0.0), "g": (1e-3, 0.0)},
    "energy": {"j": (1.0, 0.0), "kj": (1e3, 0.0), "mj": (U.J_PER_MJ, 0.0), "wh": (U.J_PER_WH, 0.0),
               "kwh": (U.J_PER_KWH, 0.0)},
    "pressure": {"pa": (1.0, 0.0), "kpa": (1e3, 0.0), "bar": (U.BAR_PA, 0.0), "mbar": (U.BAR_PA * 1e-3, 0.0)},
    "dimensionless": {"": (1.0, 0.0), "1": (1.0, 0.0), "-": (1.0, 0.0), "frac": (1.0, 0.0),
                      "fraction": (1.0, 0.0), "ratio": (1.0, 0.0), "rise/run": (1.0, 0.0),
                      "%": (PERCENT, 0.0), "pct": (PERCENT, 0.0), "percent": (PERCENT, 0.0)},
}

# column-name suffix -> (dimension, unit spelling in _UNITS)
_SUFFIXES: dict[str, tuple[str, str]] = {
    "mps": ("speed", "mps"), "mph": ("speed", "mph"), "kmh": ("speed", "kmh"),
    "rpm": ("rotation", "rpm"), "radps": ("rotation", "radps"),
    "a": ("current", "a"), "v": ("voltage", "v"), "kw": ("power", "kw"), "w": ("power", "w"),
    "nm": ("torque", "nm"), "n": ("force", "n"),
    "m": ("distance", "m"), "km": ("distance", "km"), "mi": ("distance", "mi"),
    "s": ("time", "s"), "c": ("temperature", "c"), "k": ("temperature", "k"),
    "gps": ("massflow", "gps"), "kg": ("mass", "kg"),
    "j": ("energy", "j"), "wh": ("energy", "wh"), "kwh": ("energy", "kwh"),
    "pa": ("pressure", "pa"), "bar": ("pressure", "bar"), "pct": ("dimensionless", "%"),
}
# simulator columns whose name ends in a letter that looks like a unit but is none
_NO_UNIT = {"grade", "mode", "key", "gear", "soc", "fan_state", "sport_mode", "motor_available",
            "regen_enabled", "engine_on", "motor_derate", "engine_efficiency", "accel_pedal", "brake_pedal",
            "feed_pump_duty", "scavenge_pump_duty", "inverter_pump_duty"}


def _norm(unit) -> str:
    if unit is None:
        return ""
    u = str(unit).strip().lower().replace(" ", "")
    return u.replace("⁻¹", "^-1")


def target_unit(column: str) -> tuple[str, str]:
    """(dimension, unit) of a phevsim column from its name: ``speed_mps`` -> ("speed", "mps")."""
    if column in _NO_UNIT or "_" not in column:
        return "dimensionless", ""
    suffix = column.rsplit("_", 1)[1]
    return _SUFFIXES.get(suffix, ("dimensionless", ""))


def known_unit(dimension: str, unit) -> bool:
    return _norm(unit) in _UNITS[dimension]


def units_of(dimension: str) -> list[str]:
    """The unit spellings accepted for a dimension (for error messages and docs)."""
    return sorted(k for k in _UNITS[dimension] if k)


def conversion(unit, column: str) -> tuple[float, float]:
    """(factor, offset) so that ``value_in_column_unit = value_in_unit * factor + offset``.

    Raises InputError if ``unit`` is not a unit of the column's dimension.
    """
    dim, tgt = target_unit(column)
    table = _UNITS[dim]
    src = _norm(unit)
    if src not in table:
        raise InputError(f"unit '{unit}' cannot be converted to column '{column}' ({dim}); "
                         f"accepted: {', '.join(units_of(dim)) or 'none (dimensionless)'}")
    fs, os_ = table[src]
    ft, ot = table[tgt]
    # base = v*fs + os ; target = (base - ot)/ft
    return fs / ft, (os_ - ot) / ft


def convert(values, unit, column: str):
    """Convert ``values`` given in ``unit`` to the unit of ``column`` (numpy array or scalar)."""
    f, o = conversion(unit, column)
    v = np.asarray(values, dtype=float)
    if f == 1.0 and o == 0.0:
        return v
    return v * f + o


_BRACKET = re.compile(r"^\s*(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$")


def unit_from_header(header: str) -> str | None:
    """The unit written in a CSV header: ``'Speed [mph]'`` -> ``'mph'``, ``'I (A)'`` -> ``'A'``."""
    m = _BRACKET.match(str(header))
    return m.group(2) if m else None
