"""Vehicle definitions: typed, validated parameter sets loaded from YAML.

A vehicle file is a YAML mapping of component sections (see ``VehicleConfig``). It may start from
another file or preset (``base: thesis``), and it says which advancements are on
(``advancements: {all: true, brake_split: false}``). Resolution, later layers win:

1. the base file (recursively), 2. the file's own values, 3. the parameters the advancements govern, by
   the loading rule of :mod:`phevsim.vehicle.advancements` (a value from a file other than the tier's two
   presets stays; else the value with the advancement from its tier's preset when it is on, the value
   without it when off), 4. overrides (``--set section.field=value``), which always win.
"""
from __future__ import annotations

import copy
import os
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError

from . import advancements as adv
from ..components.battery import BatteryConfig
from ..components.brakes import BrakesConfig
from ..components.chassis import ChassisConfig, TrailerConfig
from ..components.charger import ChargerConfig
from ..components.controller import ControllerConfig
from ..components.alternator import AlternatorConfig
from ..components.generator import GeneratorConfig
from ..components.dcdc import AccessoriesConfig, DcdcConfig
from ..components.driver import DriverConfig
from ..components.engine import EngineConfig
from ..components.gearing import GearStageConfig
from ..components.motor import MotorConfig
from ..components.inverter import InverterConfig
from ..components.thermal import ThermalConfig
from ..components.torque_converter import TorqueConverterConfig
from ..components.traction import TractionConfig
from ..components.transmission import TransmissionConfig
from ..components.wheels import WheelsConfig
from ..errors import InputError, read_user_text
from ..core.schema import Section


class VehicleConfig(Section):
    name: str = Field("custom", min_length=1, max_length=200, description="the vehicle's name (results and tables)")
    description: str = Field("", max_length=5000, description="what the vehicle is, in words")
    chassis: ChassisConfig
    trailer: TrailerConfig = TrailerConfig()
    wheels: WheelsConfig
    brakes: BrakesConfig
    traction: TractionConfig
    engine: EngineConfig
    transmission: TransmissionConfig
    torque_converter: TorqueConverterConfig
    front_differential: GearStageConfig
    motor: MotorConfig
    inverter: InverterConfig
    reducer: GearStageConfig
    rear_differential: GearStageConfig
    battery: BatteryConfig
    dcdc: DcdcConfig
    accessories: AccessoriesConfig
    alternator: AlternatorConfig
    generator: GeneratorConfig = GeneratorConfig()
    charger: ChargerConfig
    thermal: ThermalConfig
    driver: DriverConfig
    controller: ControllerConfig
    advancements: dict[str, bool] = Field(
        default_factory=dict, description="which model advancements are on: NAME or a tier's flag (all, "
        "complete_model): true|false (`phevsim vehicle advancements`)", json_schema_extra={"unit": "-"})

    def advancement_on(self, name: str) -> bool:
        return adv.is_on(name, self.advancements)


PRESET_DIR = "presets"
# the vehicle every command and the Python API run when none is named
DEFAULT_VEHICLE = "pttr"


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe loader that refuses a key given twice in one mapping (YAML would keep the last silently)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"key {key!r} is given twice",
                                                        key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


# a vehicle file's sections nest 3-4 levels (thermal.motor.shutdown_c); deeper is not a vehicle file
MAX_YAML_DEPTH = 20


def _depth(obj) -> int:
    """How many levels of mappings and lists a parsed YAML value nests (iteratively: no recursion limit)."""
    best, todo = 0, [(obj, 1)]
    while todo:
        x, d = todo.pop()
        if isinstance(x, dict):
            best = max(best, d)
            todo.extend((v, d + 1) for v in x.values())
        elif isinstance(x, list):
            best = max(best, d)
            todo.extend((v, d + 1) for v in x)
    return best


def preset_names():
    """The shipped presets: every ``presets/NAME.yaml`` but the measured figures (``*.measured.yaml``,
    data of the car, read by :mod:`phevsim.vehicle.measured`)."""
    return sorted(p.name[:-5] for p in resources.files("phevsim").joinpath(PRESET_DIR).iterdir()
                  if p.name.endswith(".yaml") and not p.name.endswith(".measured.yaml"))


def _read_yaml(name_or_path: str) -> tuple[dict, str]:
    """(mapping, label) of a preset name or a YAML file path."""
    if name_or_path in preset_names():
        text = resources.files("phevsim").joinpath(PRESET_DIR, name_or_path + ".yaml").read_text()
        label = f"preset {name_or_path}"
    else:
        p = Path(name_or_path)
        if not p.exists():
            raise InputError(f"vehicle {name_or_path!r}: no such preset ({', '.join(preset_names())}) or file")
        label = str(p)
        text = read_user_text(p, label)
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark else ""
        raise InputError(f"{label}:{where}: not valid YAML ({getattr(e, 'problem', e)})") from None
    except RecursionError:
        raise InputError(f"{label}: nested too deep for a vehicle file (at most {MAX_YAML_DEPTH} levels)") from None
    depth = _depth(data)
    if depth > MAX_YAML_DEPTH:
        raise InputError(f"{label}: nested {depth} levels deep; a vehicle file has at most {MAX_YAML_DEPTH}")
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError(f"{label}: a vehicle file must be a YAML mapping of sections")
    return data, label


def _deep_merge(base: dict, top: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in top.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict) and k != "advancements":
            out[k] = _deep_merge(out[k], v)
        elif k == "advancements" and isinstance(v, dict) and isinstance(out.get(k), dict):
            # a tier's group flag in the top file resets the base's flags of that tier
            reset = {f for f in adv.GROUP_FLAGS if f in v}
            merged = {n: x for n, x in out[k].items()
                      if not (n in reset or (n in adv.ADVANCEMENTS and adv.ADVANCEMENTS[n].flag in reset))}
            merged.update(v)
            out[k] = merged
        else:
            out[k] = copy.deepcopy(v)
    return out


def _identity(name_or_path: str) -> str:
    return name_or_path if name_or_path in preset_names() else str(Path(name_or_path).resolve())


def _leaf_paths(data: dict, prefix: tuple = ()):
    """Key paths (tuples of the keys as written) of the values in a nested mapping; a list is one value."""
    for k, v in data.items():
        path = prefix + (k,)
        if isinstance(v, dict) and v:
            yield from _leaf_paths(v, path)
        else:
            yield path


def _has_keys(data: dict, keys: tuple) -> bool:
    node = data
    for k in keys:
        if not isinstance(node, dict) or k not in node:
            return False
        node = node[k]
    return True


def _key(keys) -> tuple:
    """An origins key: the path's parts as strings (a validation error's location, a dotted path)."""
    if isinstance(keys, str):
        return tuple(keys.split("."))
    return tuple(str(int(k)) if isinstance(k, bool) else str(k) for k in keys)   # YAML yes: a key True, shown 1


def _load_chain(name_or_path: str, seen=()) -> tuple[dict, str, dict]:
    """(merged mapping, label, origins): origins maps each value's key path (see :func:`_key`) to the
    label of the file that gave it, through the ``base:`` chain ("mine.yaml: base: common.yaml"), so
    that an error in a value names the file where the value is written."""
    data, label = _read_yaml(name_or_path)
    base = data.pop("base", None)
    if base is None:
        return data, label, {_key(p): label for p in _leaf_paths(data)}
    if not isinstance(base, str):
        raise InputError(f"{label}: base must be a preset name or a file path")
    if name_or_path not in preset_names() and base not in preset_names():
        base = os.path.normpath(Path(name_or_path).parent / base)
    if _identity(base) in seen + (_identity(name_or_path),):
        raise InputError(f"{label}: base {base!r} loops back on itself")
    try:
        base_data, _, base_origins = _load_chain(base, seen + (_identity(name_or_path),))
    except InputError as e:
        if str(e).startswith(f"{label}:"):
            raise
        raise InputError(f"{label}: base: {e}") from None
    merged = _deep_merge(base_data, data)
    origins = {}
    for p in _leaf_paths(merged):
        k = _key(p)
        origins[k] = label if (_has_keys(data, p) or k not in base_origins) else f"{label}: base: {base_origins[k]}"
    return merged, label, origins


def _has_path(data: dict, path: str) -> bool:
    return _has_keys(data, tuple(path.split(".")))


def _set_path(data: dict, path: str, value: Any, label: str, origins: dict | None = None):
    parts = path.split(".")
    node = data
    for i, part in enumerate(parts[:-1]):
        nxt = node.get(part)
        if nxt is None:
            nxt = node[part] = {}
        if not isinstance(nxt, dict):
            where = ".".join(parts[:i + 1])
            raise InputError(f"{_source(where, {}, label, origins)}: {where}: must be a section (a mapping of "
                             f"fields), not {nxt!r}")
        node = nxt
    node[parts[-1]] = value


def _check_override_path(path: str):
    """An override must name an existing field (checked against the schema)."""
    parts = path.split(".")
    model = VehicleConfig
    for i, part in enumerate(parts):
        fields = getattr(model, "model_fields", None)
        if fields is None or part not in fields:
            raise InputError(f"--set {path}: no field {'.'.join(parts[:i + 1])!r} in a vehicle definition")
        ann = fields[part].annotation
        if part == "advancements":
            if i + 1 < len(parts) and parts[i + 1] not in adv.ADVANCEMENTS and parts[i + 1] not in adv.GROUP_FLAGS:
                raise InputError(f"--set {path}: no advancement {parts[i + 1]!r} "
                                 f"(see `phevsim vehicle advancements`)")
            return
        model = ann if isinstance(ann, type) and issubclass(ann, Section) else None
        if model is None and i + 1 < len(parts):
            raise InputError(f"--set {path}: {part} is a value, not a section")


def parse_overrides(items) -> dict:
    """Turn ``["a.b=1", ...]`` or a mapping into {path: value} (values parsed as YAML scalars)."""
    out = {}
    if items is None:
        return out
    if isinstance(items, dict):
        pairs = items.items()
    else:
        pairs = []
        for it in items:
            if "=" not in it:
                raise InputError(f"--set {it!r}: expected section.field=value")
            k, v = it.split("=", 1)
            try:
                val = yaml.safe_load(v)
            except yaml.YAMLError:
                raise InputError(f"--set {it!r}: the value is not a valid YAML scalar") from None
            except RecursionError:
                raise InputError(f"--set {k.strip()}: the value is nested too deep") from None
            if _depth(val) > MAX_YAML_DEPTH:
                raise InputError(f"--set {k.strip()}: the value nests {_depth(val)} levels (at most {MAX_YAML_DEPTH})")
            pairs.append((k.strip(), val))
    for k, v in pairs:
        k = k.replace("__", ".")
        _check_override_path(k)
        out[k] = v
    return out


def _format_validation(e: ValidationError, label: str, first: dict | None = None) -> str:
    err = first or e.errors()[0]
    loc = ".".join(str(x) for x in err["loc"])
    msg = err["msg"]
    if err["type"] == "extra_forbidden":
        msg = "unknown field"
    more = f" (and {len(e.errors()) - 1} more)" if len(e.errors()) > 1 else ""
    return f"{label}: {loc}: {msg}{more}"


def _fill_defaults(model: type[Section], data: dict) -> None:
    """Complete a partial sub-mapping with its section's default values, in place, so that a file or a
    --set giving one field of a defaulted nested section (``thermal.motor.shutdown_c``) changes only that
    field instead of replacing the whole default section."""
    for name, field in model.model_fields.items():
        sub = data.get(name)
        ann = field.annotation
        if not (isinstance(sub, dict) and isinstance(ann, type) and issubclass(ann, Section)):
            continue
        if isinstance(field.default, Section):
            sub = data[name] = _deep_merge(_default_dump(field.default), sub)
        _fill_defaults(ann, sub)


def _default_dump(section: Section) -> dict:
    """A default section as a mapping, without the fields its class derives from another one
    (``DERIVED_FROM``: a fuel's heating value and density follow from its name), so that a file or a
    --set that changes the source field gets the derived ones anew rather than the default's."""
    d = section.model_dump()

    def strip(model, node):
        for k in getattr(model, "DERIVED_FROM", {}):
            node.pop(k, None)
        for name, f in model.model_fields.items():
            ann = f.annotation
            if isinstance(node.get(name), dict) and isinstance(ann, type) and issubclass(ann, Section):
                strip(ann, node[name])
    strip(type(section), d)
    return d


def _is_preset(origin: str) -> bool:
    return origin.rsplit(": ", 1)[-1].startswith("preset ")


def _source(loc, overrides: dict, label: str, origins: dict | None = None) -> str:
    """Who gave the failing field or section ``loc`` (a dotted path or a validation error's location):
    '--set' when an override did; else the file that wrote it (``origins``, through the base chain);
    else ``label``. For a section whose values come from several files, the one that is not a preset,
    if there is exactly one."""
    loc = _key(loc)
    for p in overrides:
        o = _key(p)
        n = min(len(o), len(loc))
        if o[:n] == loc[:n]:
            return "--set"
    if not origins:
        return label
    for n in range(len(loc), 0, -1):   # a value, or a list item (its list is the value)
        if loc[:n] in origins:
            return origins[loc[:n]]
    under = {o for p, o in origins.items() if p[:len(loc)] == loc}
    if len(under) > 1:
        under = {o for o in under if not _is_preset(o)}
    return under.pop() if len(under) == 1 else label


def _writer(path: str, origins: dict | None) -> str | None:
    """The label of the file that wrote ``path`` itself (the last of its ``base:`` chain), None if unknown."""
    if not origins or _key(path) not in origins:
        return None
    return origins[_key(path)].rsplit(": base: ", 1)[-1]


def _apply_advancements(data: dict, flags: dict, label: str, origins: dict | None) -> None:
    """Write every governed parameter by the loading rule (phevsim.vehicle.advancements): a value given by a file
    that is neither of its tier's two presets is explicit and stays; else the tier's with-preset's value
    when the advancement is on, the value without it when off. (``--set`` values are written after.)"""
    for name, a in adv.ADVANCEMENTS.items():
        on = adv.is_on(name, flags)
        tier_presets = {f"preset {p}" for p in adv.TIERS[a.tier][:2]}
        for path in a.paths:
            if _has_path(data, path) and _writer(path, origins) not in tier_presets:
                continue
            _set_path(data, path, a.with_(path) if on else a.without(path), label, origins)


def resolve(data: dict, overrides: dict | None = None, label: str = "vehicle",
            origins: dict | None = None) -> VehicleConfig:
    """Apply advancements and overrides to a raw mapping and validate it. Errors name ``--set``, or the
    file that wrote the value (``origins``, from :func:`_load_chain`), or ``label``."""
    data = copy.deepcopy(data)
    overrides = overrides or {}
    for path, value in overrides.items():
        if path.startswith("advancements."):
            _set_path(data, path, value, "--set")
    flags = data.get("advancements") or {}
    if not isinstance(flags, dict):
        raise InputError(f"{_source('advancements', overrides, label, origins)}: advancements must be a mapping "
                         "of name: true|false")
    for name, val in flags.items():
        src = _source(f"advancements.{name}", overrides, label, origins)
        if name not in adv.GROUP_FLAGS and name not in adv.ADVANCEMENTS:
            raise InputError(f"{src}: advancements.{name}: no such advancement")
        if not isinstance(val, bool):
            raise InputError(f"{src}: advancements.{name}: must be true or false, not {val!r}")
    _apply_advancements(data, flags, label, origins)
    for path, value in overrides.items():
        if not path.startswith("advancements."):
            _set_path(data, path, value, "--set")
    _fill_defaults(VehicleConfig, data)
    missing = missing_required(VehicleConfig, data)
    try:
        cfg = VehicleConfig.model_validate(data)
    except ValidationError as e:
        # an unknown field first (a misspelt name is also a missing one), then the missing ones, then the rest
        unknown = [x for x in e.errors() if x["type"] == "extra_forbidden"]
        if missing and not unknown:
            raise InputError(f"{_root_file(label, origins)}: missing required field{'s' if len(missing) > 1 else ''} "
                             f"{', '.join(missing)} (a vehicle file without base: gives every required field; "
                             "`phevsim vehicle fields` lists them, or start from a preset with base: NAME)") from None
        loc = (unknown or e.errors())[0]["loc"]
        raise InputError(_format_validation(e, _source(loc, overrides, label, origins), first=(unknown or [None])[0])) \
            from None
    _check_consistency(cfg, lambda *paths: _rule_source(paths, overrides, label, origins))
    return cfg


def missing_required(model: type[Section], data, prefix: str = "") -> list[str]:
    """The dotted paths of the required fields (no default) that ``data`` does not give, through the
    nested sections (a missing required section counts each of its required fields)."""
    out = []
    data = data if isinstance(data, dict) else {}
    for name, f in model.model_fields.items():
        ann = f.annotation
        sub = data.get(name)
        if isinstance(ann, type) and issubclass(ann, Section) and (name in data or f.is_required()):
            if name in data and not isinstance(sub, dict):
                continue   # not a mapping: validation names it
            out.extend(missing_required(ann, sub, f"{prefix}{name}."))
        elif f.is_required() and name not in data:
            out.append(prefix + name)
    return out


def required_paths() -> list[str]:
    """Every field a vehicle file without ``base:`` must give (docs/model.md lists them)."""
    return missing_required(VehicleConfig, {})


def _root_file(label: str, origins: dict | None) -> str:
    """The file at the bottom of the ``base:`` chain (the one without base), else ``label``."""
    if not origins:
        return label
    return max(origins.values(), key=lambda o: o.count(": base: ")).rsplit(": base: ", 1)[-1]


def _rule_source(paths, overrides: dict, label: str, origins: dict | None) -> str:
    """Who to blame for a rule across fields: '--set' if an override gave any of them, else the most
    derived file (fewest base steps) that is not a preset and wrote one of them, else the first's file."""
    for p in paths:
        if _source(p, overrides, "") == "--set":
            return "--set"
    given = [_source(p, {}, label, origins) for p in paths]
    users = sorted((g for g in given if not _is_preset(g)), key=lambda g: g.count(": base: "))
    return (users or given)[0]


def _check_consistency(cfg: VehicleConfig, source) -> None:
    """Rules across sections, each a one-line error naming the field; ``source(*paths)`` names who gave
    the fields involved."""
    if cfg.accessories.supply == "alternator" and cfg.controller.mode != "cs":
        label = source("accessories.supply", "controller.mode")
        raise InputError(f"{label}: accessories.supply: 'alternator' needs the engine running whenever the key is "
                         f"on, but controller.mode is {cfg.controller.mode!r} (its CD phase is electric only, "
                         "engine off); use controller.mode 'cs' or supply 'dcdc'")
    if cfg.generator.enabled:
        if cfg.generator.max_power_kw <= 0.0:
            raise InputError(f"{source('generator.max_power_kw', 'generator.enabled')}: generator.max_power_kw is 0 "
                             "but generator.enabled is true: a series hybrid's generator needs a rating above 0")
        unset = [f"generator.{n}" for n in cfg.generator.NEEDED_WHEN_ENABLED if getattr(cfg.generator, n) is None]
        if unset:
            raise InputError(f"{source(*unset, 'generator.enabled')}: generator.enabled is true but "
                             f"{', '.join(unset)} {'is' if len(unset) == 1 else 'are'} not given: a series hybrid's "
                             "generator needs them")
        if cfg.accessories.supply != "dcdc" or not cfg.controller.motor_enabled:
            label = source("generator.enabled", "accessories.supply", "controller.motor_enabled")
            raise InputError(f"{label}: generator.enabled (a series hybrid) needs the rear motor "
                             "(controller.motor_enabled true) and the accessories on the pack (accessories.supply "
                             "'dcdc'): its engine drives only the generator")
    for name in ("full_pedal_upshift_rpm", "eco_full_pedal_upshift_rpm", "sport_full_pedal_upshift_rpm"):
        rpm = getattr(cfg.transmission, name)
        if rpm > cfg.engine.max_speed_rpm:
            label = source(f"transmission.{name}", "engine.max_speed_rpm")
            raise InputError(f"{label}: transmission.{name} ({rpm:g}) is above the engine's red line, "
                             f"engine.max_speed_rpm ({cfg.engine.max_speed_rpm:g}): the full-pedal upshift "
                             "must come before it")
    r = cfg.transmission.ratios
    up = next((i for i in range(len(r) - 1) if r[i + 1] >= r[i]), None)
    if up is not None:
        label = source("transmission.ratios")
        raise InputError(f"{label}: transmission.ratios: gear {up + 2} ({r[up + 1]:g}) is not below gear {up + 1} "
                         f"({r[up]:g}): the ratios must fall from 1st to top gear (each upshift to a longer gear)")
    c = cfg.controller
    if c.cs_switch_soc > c.cs_target_soc:
        label = source("controller.cs_switch_soc", "controller.cs_target_soc")
        raise InputError(f"{label}: controller.cs_switch_soc ({c.cs_switch_soc:g}) is above controller.cs_target_soc "
                         f"({c.cs_target_soc:g}): charge sustaining would start above the SOC it holds, and "
                         "discharge down to it; the switch must be at or below the target")
    if not cfg.controller.motor_enabled and cfg.controller.mode != "cs":
        label = source("controller.motor_enabled", "controller.mode")
        raise InputError(f"{label}: controller.motor_enabled: false (no motor) needs controller.mode 'cs', but it is "
                         f"{cfg.controller.mode!r}: in CD (electric only, engine off) the vehicle cannot move")


def load_vehicle_config(name_or_path: str = DEFAULT_VEHICLE, overrides=None) -> VehicleConfig:
    data, label, origins = _load_chain(str(name_or_path))
    return resolve(data, parse_overrides(overrides), label, origins)


def dump_yaml(cfg: VehicleConfig) -> str:
    return yaml.safe_dump(cfg.model_dump(mode="json"), sort_keys=False)


def _get_path(cfg, path: str):
    """The value of a dotted ``section.field`` path of a resolved vehicle."""
    node = cfg
    for part in path.split("."):
        node = getattr(node, part)
    return node
