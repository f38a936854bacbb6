"""The channel map: which signal of a measured log is which phevsim column, in which unit.

YAML form (every key but ``channels`` optional)::

    format: can                # csv | can | mdf | nmea; default: from the data file's extension
    dbc: vehicle.dbc           # CAN: DBC file(s), relative to the map file (a string or a list)
    time:                      # CSV: the time column and its unit (s, ms, us, min, h or datetime)
      column: "Time [s]"
      unit: s
    options:                   # default keyword options of load_measured (rate_hz, delimiter, ...)
      rate_hz: 10
    channels:
      speed_mps: "Speed [mph]"   # short form: the log's signal; unit from the header/DBC/MDF
      battery_current_a:
        signal: BMS_PackCurrent  # CSV column | DBC signal ("SIGNAL" or "MESSAGE.SIGNAL") | MDF channel
        unit: A                  # the logger's unit; default: the one the log declares
        scale: -1.0              # value = (raw * scale + offset), in the logger's unit, then converted
        offset: 0.0
        group: 2                 # MDF: channel group index when the name is not unique
"""
from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from ..errors import InputError, read_user_text
from .resample import METHODS

_TOP_KEYS = {"format", "dbc", "time", "options", "channels"}
_CHANNEL_KEYS = {"signal", "unit", "scale", "offset", "group"}
_TIME_KEYS = {"column", "unit"}
OPTION_KEYS = {"rate_hz", "interpolation", "delimiter", "decimal", "skip_rows", "units_row", "can_channel",
               "zero_time", "max_gap_s", "chunk_rows"}
FORMATS = ("csv", "can", "mdf", "nmea")
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass
class ChannelSpec:
    """One mapped channel: phevsim column ``name`` <- log ``signal`` (in ``unit``) * scale + offset."""
    name: str
    signal: str
    unit: str | None = None
    scale: float = 1.0
    offset: float = 0.0
    group: int | None = None

    def as_dict(self) -> dict:
        return {"signal": self.signal, "unit": self.unit, "scale": self.scale, "offset": self.offset,
                "group": self.group}


@dataclass
class ChannelMap:
    """A parsed channel map (see the module docstring for the YAML form)."""
    channels: dict[str, ChannelSpec] = field(default_factory=dict)
    format: str | None = None
    dbc: list[Path] = field(default_factory=list)
    time_column: str | None = None
    time_unit: str | None = None
    options: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None

    def as_dict(self) -> dict:
        return {"format": self.format, "dbc": [str(p) for p in self.dbc],
                "time": {"column": self.time_column, "unit": self.time_unit}, "options": dict(self.options),
                "channels": {k: v.as_dict() for k, v in self.channels.items()},
                "path": str(self.path) if self.path else None}


def _where(path) -> str:
    return f"{path}: " if path else "channel map: "


def _number(v, what, path) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"{_where(path)}{what} must be a number, got {v!r}")
    x = _float(v)
    if not math.isfinite(x):
        raise InputError(f"{_where(path)}{what} must be a finite number, got {x:g}")
    return x


def _float(v) -> float:
    try:
        return float(v)
    except OverflowError:            # an integer of hundreds of digits
        return math.inf if v > 0 else -math.inf


def _positive(v, what: str, w: str) -> float:
    """A positive finite number; numeric text is accepted (YAML 1.1 reads ``1e9``, without a dot, as text)."""
    x = _float(v) if isinstance(v, numbers.Real) and not isinstance(v, bool) else v
    if isinstance(v, str):
        try:
            x = float(v)
        except ValueError:
            raise InputError(f"{w}{what} must be a positive number, got {v!r} (read as text)") from None
    if not isinstance(x, float) or not (math.isfinite(x) and x > 0):
        got = f"{x:g}" if isinstance(x, float) else repr(v)
        raise InputError(f"{w}{what} must be a positive number, got {got}")
    return x


def _count(v, what: str, w: str, least: int) -> int:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < least:
        raise InputError(f"{w}{what} must be an integer >= {least}, got {v!r}")
    return int(v)


def check_options(opts: Mapping, w: str) -> dict:
    """Validated load_measured options (``w``: the prefix naming where they come from, e.g. the map
    file). Numbers must be finite and in range; numeric text ('1e9') is read as a number."""
    o = dict(opts)
    for k in ("rate_hz", "max_gap_s"):
        if o.get(k) is not None:
            o[k] = _positive(o[k], k, w)
    if o.get("skip_rows") is not None:
        o["skip_rows"] = _count(o["skip_rows"], "skip_rows", w, 0)
    if o.get("chunk_rows") is not None:
        o["chunk_rows"] = _count(o["chunk_rows"], "chunk_rows", w, 1)
    m = o.get("interpolation")
    if m is not None:
        allowed = ("auto",) + METHODS
        items = m.items() if isinstance(m, Mapping) else [(None, m)]
        for col, meth in items:
            if meth not in allowed:
                what = "interpolation" if col is None else f"interpolation.{col}"
                raise InputError(f"{w}{what} {meth!r} is not one of {', '.join(allowed)}")
    return o


def parse_channel_map(data: Mapping, path: Path | None = None) -> ChannelMap:
    """Validate a channel-map mapping (as loaded from YAML). ``path`` names it in errors and is the
    base for relative DBC paths."""
    w = _where(path)
    if not isinstance(data, Mapping):
        raise InputError(f"{w}must be a mapping with a 'channels' section")
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise InputError(f"{w}unknown key '{sorted(unknown)[0]}' (allowed: {', '.join(sorted(_TOP_KEYS))})")
    cm = ChannelMap(path=path)
    fmt = data.get("format")
    if fmt is not None:
        fmt = str(fmt).lower()
        if fmt not in FORMATS:
            raise InputError(f"{w}format '{fmt}' is not one of {', '.join(FORMATS)}")
        cm.format = fmt
    dbc = data.get("dbc")
    if dbc is not None:
        items = [dbc] if isinstance(dbc, (str, Path)) else dbc
        if not isinstance(items, list) or not all(isinstance(x, (str, Path)) for x in items):
            raise InputError(f"{w}dbc must be a file name or a list of file names")
        base = path.parent if path else Path(".")
        cm.dbc = [(base / p) if not Path(p).is_absolute() else Path(p) for p in items]
    t = data.get("time")
    if t is not None:
        if isinstance(t, str):
            t = {"column": t}
        if not isinstance(t, Mapping):
            raise InputError(f"{w}time must be a column name or a mapping with column and unit")
        bad = set(t) - _TIME_KEYS
        if bad:
            raise InputError(f"{w}time: unknown key '{sorted(bad)[0]}' (allowed: column, unit)")
        cm.time_column = None if t.get("column") is None else str(t["column"])
        cm.time_unit = None if t.get("unit") is None else str(t["unit"])
    opts = data.get("options") or {}
    if not isinstance(opts, Mapping):
        raise InputError(f"{w}options must be a mapping")
    bad = set(opts) - OPTION_KEYS
    if bad:
        raise InputError(f"{w}options: unknown option '{sorted(bad)[0]}' (allowed: {', '.join(sorted(OPTION_KEYS))})")
    cm.options = check_options(opts, f"{w}options: ")
    chans = data.get("channels")
    if chans is None:
        raise InputError(f"{w}missing 'channels' section")
    if not isinstance(chans, Mapping) or not chans:
        raise InputError(f"{w}channels must be a non-empty mapping of column: signal")
    for name, spec in chans.items():
        name = str(name)
        if not _NAME.match(name) or name == "time_s":
            raise InputError(f"{w}channels: '{name}' is not a valid column name (lower case, unit-suffixed "
                             "like speed_mps; time_s is set by the time section)")
        if isinstance(spec, str):
            spec = {"signal": spec}
        if not isinstance(spec, Mapping):
            raise InputError(f"{w}channels.{name}: must be a signal name or a mapping with 'signal'")
        bad = set(spec) - _CHANNEL_KEYS
        if bad:
            raise InputError(f"{w}channels.{name}: unknown key '{sorted(bad)[0]}' "
                             f"(allowed: {', '.join(sorted(_CHANNEL_KEYS))})")
        if spec.get("signal") in (None, ""):
            raise InputError(f"{w}channels.{name}: missing 'signal'")
        group = spec.get("group")
        if group is not None and (isinstance(group, bool) or not isinstance(group, int) or group < 0):
            raise InputError(f"{w}channels.{name}.group must be a channel group index (integer >= 0)")
        cs = ChannelSpec(name=name, signal=str(spec["signal"]),
                         unit=None if spec.get("unit") is None else str(spec["unit"]),
                         scale=_number(spec.get("scale", 1.0), f"channels.{name}.scale", path),
                         offset=_number(spec.get("offset", 0.0), f"channels.{name}.offset", path),
                         group=group)
        cm.channels[name] = cs
    # a unit the log cannot override is checked when the data are loaded (its dimension depends on the column)
    return cm


def load_channel_map(source) -> ChannelMap:
    """A ChannelMap from a YAML file path, a mapping, or a ChannelMap (returned as is)."""
    if isinstance(source, ChannelMap):
        return source
    if isinstance(source, Mapping):
        return parse_channel_map(source, None)
    path = Path(source)
    if not path.is_file():
        raise InputError(f"{path}: channel map file not found")
    text = read_user_text(path, str(path))
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise InputError(f"{path}: not valid YAML{where}") from None
    return parse_channel_map(data, path)
