"""Base class of every parameter section: unknown fields are errors, values are checked on assignment,
every number must be finite (NaN or infinity in a vehicle file or a --set is an input error), and
true/false is not taken for a number."""
from pydantic import BaseModel, ConfigDict, ValidationInfo, field_validator

_NUMBER_TYPES = (float, int, float | None, int | None)


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_number(cls, v, info: ValidationInfo):
        if isinstance(v, bool) and cls.model_fields[info.field_name].annotation in _NUMBER_TYPES:
            raise ValueError(f"expected a number, not {str(v).lower()}")
        return v


# ---- the parameter catalogue: every field of a section tree, with its unit, bounds and meaning ----
# Every field of every section has a description, a unit (its name's suffix, an explicit
# ``json_schema_extra={"unit": ...}``, "-" for a dimensionless one) and a range (bounds, a pattern, the
# choices of a switch or a ``Literal``, each item's bounds for a list, a text's length);
# tests/core/test_schema.py walks the catalogue and fails on a field without one.
# units are in the field names (SI inside the model); the suffix says which, longest suffix first
UNIT_SUFFIXES = (
    ("_rpm_per_sqrt_nm", "rpm/√(N m)"), ("_pct_per_mps", "%/(m/s)"), ("_w_per_nm2", "W/(N m)²"),
    ("_j_per_kg", "J/kg"), ("_kg_per_l", "kg/L"), ("_j_per_k", "J/K"), ("_w_per_k", "W/K"),
    ("_deg_per_g", "deg/g"), ("_per_soc_w", "W per unit SOC"), ("_pct_per_m", "%/m"), ("_kgpm3", "kg/m³"),
    ("_kgm2", "kg m²"), ("_mps2", "m/s²"), ("_radps", "rad/s"), ("_mps", "m/s"), ("_mph", "mph"),
    ("_rpm", "rpm"), ("_ohm", "Ω"), ("_pct", "%"), ("_kw", "kW"), ("_nm", "N m"), ("_kg", "kg"),
    ("_m2", "m²"), ("_ah", "Ah"), ("_bar", "bar"), ("_c", "°C"), ("_k", "K"), ("_s", "s"), ("_w", "W"),
    ("_n", "N"), ("_a", "A"), ("_v", "V"), ("_m", "m"), ("_l", "L"),
)


# names whose last part says the value is dimensionless (a share, a ratio, an efficiency, a pedal position,
# a span of SOC...): "-"; an explicit unit (``json_schema_extra={"unit": ...}``) wins over these
DIMENSIONLESS_SUFFIXES = ("_coefficient", "efficiency", "_fraction", "_share", "_soc", "_scale", "_factor",
                          "_exponent", "_duty", "_pedal", "ratio", "_band", "_width")


def declared_unit(name: str, field=None) -> str | None:
    """The unit a field declares: ``json_schema_extra={"unit": ...}`` if it gives one (``"-"``:
    dimensionless), else the one its name ends with (``mass_kg``: kg; ``front_share``: -), else "-" for a
    switch or a text (a bool, a str, a choice); None when nothing says it."""
    extra = getattr(field, "json_schema_extra", None) if field is not None else None
    if isinstance(extra, dict) and "unit" in extra:
        return extra["unit"]
    for suffix, unit in UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    if any(name.endswith(x) for x in DIMENSIONLESS_SUFFIXES):
        return "-"
    ann = getattr(field, "annotation", None)
    if ann in (bool, str) or _choices(ann) is not None:
        return "-"
    return None


def unit_of(name: str, field=None) -> str:
    """The unit of a field (:func:`declared_unit`), "-" when nothing declares one (a time-series channel
    without a unit suffix)."""
    u = declared_unit(name, field)
    return "-" if u is None else u


def _bound_keys(metadata) -> dict:
    out = {}
    for m in metadata:
        for key in ("ge", "gt", "le", "lt"):
            v = getattr(m, key, None)
            if v is not None:
                out[key] = v
    return out


def _bounds(field) -> dict:
    return _bound_keys(getattr(field, "metadata", ()))


def _lengths(field) -> dict:
    out = {}
    for m in getattr(field, "metadata", ()):
        for key in ("min_length", "max_length"):
            v = getattr(m, key, None)
            if v is not None:
                out[key] = v
    return out


def _item_bounds(ann) -> dict:
    """The bounds of each item of a ``list[Annotated[float, Field(...)]]`` field ({} otherwise)."""
    import typing
    if getattr(ann, "__origin__", None) is not list or not getattr(ann, "__args__", None):
        return {}
    item = ann.__args__[0]
    if typing.get_origin(item) is typing.Annotated:
        meta = []
        for m in item.__metadata__:
            meta.extend(getattr(m, "metadata", [m]))
        return _bound_keys(meta)
    return {}


def _choices(ann) -> list | None:
    """The allowed values of a switch (true, false) or a choice (``Literal``); None for a free field."""
    import typing
    if ann is bool:
        return [True, False]
    if getattr(ann, "__origin__", None) is typing.Literal:
        return list(ann.__args__)
    return None


def _type_name(ann) -> str:
    import typing
    if getattr(ann, "__origin__", None) is typing.Literal:
        return "one of " + ", ".join(str(a) for a in ann.__args__)
    name = getattr(ann, "__name__", None)
    return name if name else str(ann).replace("typing.", "")


def field_catalogue(model: type[Section], values: Section | None = None, prefix: str = "") -> list[dict]:
    """Every field of ``model`` and its nested sections, in order: ``path`` (section.field), ``type``,
    ``unit``, ``bounds`` ({ge, gt, le, lt}), ``pattern`` (a string's allowed form), ``choices`` (a
    switch's or a choice's values; for ``advancements`` the names it takes), ``item_bounds`` (a list's
    bounds on each item), ``min_length``/``max_length`` (a list's or a text's, when set), ``required``
    (no default: a vehicle file without ``base:`` must give it), ``default`` (the field's own), ``value``
    (in ``values``, a resolved vehicle, if given) and ``description``."""
    rows = []
    for name, f in model.model_fields.items():
        ann = f.annotation
        path = f"{prefix}{name}"
        sub = getattr(values, name, None) if values is not None else None
        if isinstance(ann, type) and issubclass(ann, Section):
            rows.extend(field_catalogue(ann, sub, path + "."))
            continue
        default = None if f.is_required() else (f.default_factory() if f.default_factory else f.default)
        if isinstance(default, BaseModel):
            default = default.model_dump(mode="json")
        pattern = next((getattr(m, "pattern", None) for m in f.metadata if getattr(m, "pattern", None)), None)
        row = {"path": path, "type": _type_name(ann), "unit": unit_of(name, f), "bounds": _bounds(f),
               "pattern": pattern, "choices": _choices(ann), "item_bounds": _item_bounds(ann), **_lengths(f),
               "required": f.is_required(), "default": default, "description": f.description or ""}
        if path == "advancements":   # its keys: an advancement's name or a tier's flag
            from ..vehicle import advancements as adv
            row["choices"] = list(adv.GROUP_FLAGS) + list(adv.ADVANCEMENTS)
        if values is not None:
            row["value"] = sub
        rows.append(row)
    return rows


def _bounds_text(b: dict) -> str:
    lo = f"{'>' if 'gt' in b else '>='} {b.get('gt', b.get('ge'))}" if ("gt" in b or "ge" in b) else ""
    hi = f"{'<' if 'lt' in b else '<='} {b.get('lt', b.get('le'))}" if ("lt" in b or "le" in b) else ""
    return ", ".join(x for x in (lo, hi) if x)


def range_text(row: dict) -> str:
    """A catalogue row's allowed values in words: bounds, each item's bounds, a pattern or the choices."""
    import json
    txt = _bounds_text(row["bounds"])
    if row.get("item_bounds"):
        txt = "each " + _bounds_text(row["item_bounds"])
    if row["pattern"]:
        txt = row["pattern"].strip("^$").replace("|", ", ")
    if row.get("choices"):
        txt = ", ".join(json.dumps(c) if isinstance(c, bool) else str(c) for c in row["choices"])
    if not txt and row.get("max_length") is not None:
        txt = f"at most {row['max_length']} characters"
    return txt or "-"


def value_text(x, width: int = 40) -> str:
    """A field's value as the tables print it (JSON, cut to ``width`` characters)."""
    import json

    from ..reporting.jsonsafe import clean
    txt = json.dumps(clean(x)) if not isinstance(x, str) else x
    return txt if len(txt) <= width else txt[:width - 3] + "..."


def parameter_tables(model: type[Section], vehicles: dict) -> str:
    """Markdown: one table per section of ``model`` (its fields' unit, range, default or "required", each
    of ``vehicles``' values ({name: resolved config}) and meaning), as docs/parameters.md carries them."""
    rows = field_catalogue(model)
    values = {name: {r["path"]: r.get("value") for r in field_catalogue(model, v)} for name, v in vehicles.items()}
    out, section = [], None
    cols = ["field", "unit", "range", "default", *vehicles, "meaning"]
    for r in rows:
        sec = r["path"].split(".")[0] if "." in r["path"] else "vehicle"
        if sec != section:
            section = sec
            out += ["", f"### `{sec}`", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        cells = [f"`{r['path']}`", r["unit"], range_text(r), "required" if r["required"] else value_text(r["default"]),
                 *(value_text(values[n][r["path"]]) for n in vehicles), r["description"]]
        out.append("| " + " | ".join(c.replace("|", "\\|").replace("\n", " ") for c in cells) + " |")
    return "\n".join(out).strip() + "\n"
