"""The parameter editor's logic: every field of the vehicle from the schema's catalogue, the text a
field shows, the value typed into it, and the checks that put an error beside the field that caused it.

A vehicle in the GUI is a *source* (a preset name, or an uploaded YAML file) and the user's *edits*
(``{"section.field": text typed}``); it resolves exactly as ``--set section.field=value`` does on
the command line (so an advancement switched off moves the parameters it governs, unless edited).
Each edit is checked on its own against its field (type, bounds, the section's own rules); the
rules across sections are checked on the whole vehicle and reported beside the field they name.
"""
from __future__ import annotations

import copy
import math
import re

import yaml
from pydantic import ValidationError

from ..vehicle import advancements as adv
from ..vehicle import config as cfgmod
from ..errors import InputError
from ..core.schema import field_catalogue
from ..core.simulate import load_vehicle

ADV_PREFIX = "advancements."


def sections() -> list[str]:
    """Top-level groups of the editor, in the schema's order ("general" holds name and description)."""
    out = ["general"]
    for name, f in cfgmod.VehicleConfig.model_fields.items():
        if name not in ("name", "description"):
            out.append(name)
    return out


def section_of(path: str) -> str:
    return path.split(".", 1)[0] if "." in path or path == "advancements" else "general"


def catalogue(cfg: cfgmod.VehicleConfig) -> list[dict]:
    """The schema's catalogue of ``cfg`` with the ``advancements`` mapping as one switch per advancement
    (``advancements.all`` and ``advancements.NAME``, each a bool with the advancement's title)."""
    rows = []
    for r in field_catalogue(cfgmod.VehicleConfig, cfg):
        if r["path"] != "advancements":
            rows.append(r)
            continue
        base = {"type": "bool", "unit": "-", "bounds": {}, "pattern": None, "default": True}
        rows.append({**base, "path": ADV_PREFIX + "all", "value": cfg.advancements.get("all", True),
                     "description": "every advancement at once (each one below can still be set on its own)"})
        for name, a in adv.ADVANCEMENTS.items():
            governs = ", ".join(a.params)
            rows.append({**base, "path": ADV_PREFIX + name, "value": cfg.advancement_on(name),
                         "description": f"{a.title} (governs {governs})"})
    return rows


def choices(row: dict) -> list[str] | None:
    """The allowed values of a switch or a choice field, as text; None for a free field."""
    t = row["type"]
    if t == "bool":
        return ["true", "false"]
    if t.startswith("one of "):
        return [c.strip() for c in t[len("one of "):].split(",")]
    return None


def show(value, row: dict) -> str:
    """The text a field shows for ``value``."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, (list, tuple, dict)):
        return yaml.safe_dump(list(value) if isinstance(value, tuple) else value, default_flow_style=True,
                              width=10**6).strip()
    return str(value)


def range_text(row: dict) -> str:
    """The bounds as text: ``100 < x < 20000``, ``0 ≤ x``; "" when unbounded."""
    b = row.get("bounds") or {}
    lo = f"{b['ge']:g} ≤ " if "ge" in b else f"{b['gt']:g} < " if "gt" in b else ""
    hi = f" ≤ {b['le']:g}" if "le" in b else f" < {b['lt']:g}" if "lt" in b else ""
    return f"{lo}x{hi}" if (lo or hi) else ""


def parse(text, row: dict):
    """The value of the text typed into a field (a YAML scalar or flow list, as ``--set`` reads it; a
    text field is taken as typed; an empty optional field is null). Raises ValueError with the reason."""
    t = row["type"]
    if text is None:
        text = ""
    if not isinstance(text, str):
        return text
    if t == "str" or t.startswith("one of "):
        return text
    s = text.strip()
    if s == "":
        if "None" in t:
            return None
        raise ValueError("a value is needed")
    try:
        v = yaml.safe_load(s)
    except yaml.YAMLError:
        raise ValueError(f"{s!r} is not a value (a number, true/false or a list like [1, 2])") from None
    if t == "bool" and not isinstance(v, bool):
        raise ValueError(f"{s!r}: expected true or false")
    return v


def _node(cfg, parts):
    obj = cfg
    for p in parts:
        obj = getattr(obj, p)
    return obj


def _pydantic_msg(e: ValidationError) -> str:
    err = e.errors()[0]
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    return msg


def field_check(cfg: cfgmod.VehicleConfig, path: str, value) -> str | None:
    """Why ``value`` is not allowed in field ``path`` of ``cfg`` (its type, bounds and its section's own
    rules), or None."""
    if path.startswith(ADV_PREFIX):
        return None if isinstance(value, bool) else "expected true or false"
    parts = path.split(".")
    try:
        section = _node(cfg, parts[:-1])
    except AttributeError:
        return "no such field"
    trial = section.model_copy(deep=True)
    try:
        setattr(trial, parts[-1], value)
    except ValidationError as e:
        return _pydantic_msg(e)
    except (TypeError, ValueError) as e:
        return str(e)
    return None


_PATH_RE = re.compile(r"\b([a-z_]+(?:\.[a-z0-9_]+)+)\b")


def blame(message: str, known) -> str | None:
    """The first field path of ``known`` that an error message names."""
    for m in _PATH_RE.finditer(message):
        if m.group(1) in known:
            return m.group(1)
    return None


def _strip_source(message: str) -> str:
    msg = " ".join(message.split())
    for prefix in ("--set: ",):
        if msg.startswith(prefix):
            msg = msg[len(prefix):]
    return msg


def resolve(source: str, edits: dict) -> dict:
    """Check the ``edits`` on the vehicle ``source``. Returns {"vehicle": the resolved VehicleConfig, or
    None if an edit is wrong; "overrides": the good edits as values; "errors": {path: message};
    "general": a message no field can be blamed for, or None; "base": the source's own vehicle}."""
    base = load_vehicle(source)
    rows = {r["path"]: r for r in catalogue(base)}
    overrides, errors = {}, {}
    for path, text in edits.items():
        row = rows.get(path)
        if row is None:
            continue
        try:
            value = parse(text, row)
        except ValueError as e:
            errors[path] = str(e)
            continue
        msg = field_check(base, path, value)
        if msg:
            errors[path] = msg
            continue
        overrides[path] = value
    out = {"vehicle": None, "overrides": overrides, "errors": errors, "general": None, "base": base}
    try:
        veh = load_vehicle(source, copy.deepcopy(overrides))
    except InputError as e:
        msg = _strip_source(str(e))
        path = blame(msg, rows)
        if path is not None:
            errors.setdefault(path, msg)
        else:
            out["general"] = msg
        return out
    if not errors:
        out["vehicle"] = veh
    return out


def values(cfg: cfgmod.VehicleConfig) -> dict:
    """{path: text shown} of every field of ``cfg``."""
    return {r["path"]: show(r.get("value"), r) for r in catalogue(cfg)}
