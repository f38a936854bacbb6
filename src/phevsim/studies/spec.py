"""The study file: a YAML mapping validated here (pydantic, unknown keys refused).

    name: udds_lhs                      # names the results folder (results/NAME by default)
    vehicle: thesis                     # preset or vehicle YAML (a path relative to the study file)
    events:                             # what each sample runs
      - {type: cycle, cycle: udds, dt_s: 0.1}
      - {type: performance, mode: hybrid}
      - {type: eec}
      - {type: four_cycle}
      - {type: ishigami}                # the built-in test function (inputs x1, x2, x3)
    outputs: [udds.fuel_l_per_100km, performance.accel_0_60_mph_s]   # EVENT.KEY (KEY[i] for a list)
    inputs:                             # any section.field of a vehicle
      battery.cell_capacity_ah: {low: 18, high: 24}                  # uniform
      motor.efficiency_scale: {dist: normal, mean: 0.8254, sd: 0.02}
    sampling: {method: lhs, samples: 200, seed: 1}
    analysis: [monte_carlo, pareto]

Every error is one line naming the file and the key (``study.yaml: inputs.motor.bogus: ...``).
"""
from __future__ import annotations

import hashlib
import json
import math
import re
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..vehicle import advancements as adv
from ..vehicle import config as cfgmod
from ..errors import InputError, read_user_text


class StudyError(InputError):
    """A bad study file or a study that cannot run as asked (the CLI exits 2)."""


DISTRIBUTIONS = ("uniform", "normal", "lognormal", "triangular", "discrete")
# the parameters each distribution takes (``values``/``levels`` also give a grid its levels)
DIST_PARAMS = {"uniform": ("low", "high"), "normal": ("mean", "sd"), "lognormal": ("median", "sigma"),
               "triangular": ("low", "mode", "high"), "discrete": ("values",)}
METHODS = ("grid", "random", "lhs", "sobol", "saltelli", "morris")
ANALYSES = ("monte_carlo", "sobol", "morris", "pareto")
EVENT_TYPES = ("cycle", "performance", "eec", "four_cycle", "ishigami")
ISHIGAMI_INPUTS = ("x1", "x2", "x3")

# the numeric keys of each event's result (the summary of `phevsim run`, the figures of `phevsim
# performance`, the metrics of `phevsim eec`, the totals of `phevsim four-cycle`); tests check these
# against a run so that they follow the simulator
CYCLE_KEYS = (
    "duration_s", "distance_km", "cycle_distance_km", "distance_error_pct", "driving_time_s", "trace_miss_s",
    "trace_miss_pct", "mean_abs_speed_error_mph", "mean_abs_speed_error_cd_mph", "mean_abs_speed_error_cs_mph",
    "stop_creep_mph", "stop_drift_mph", "stops", "fuel_kg", "fuel_l", "fuel_lge", "fuel_l_per_100km", "fuel_mpg",
    "fuel_energy_kwh", "battery_energy_out_kwh", "battery_energy_in_kwh", "battery_net_kwh", "electric_wh_per_km",
    "soc_start", "soc_end", "cd_cs_switch_time_s", "cd_cs_switch_distance_km", "engine_on_s",
    "positive_tractive_wh_per_km", "audit_residual_pct", "pedal_overlap_steps", "battery_limit_clipped_s",
    "motor_max_temp_c", "inverter_max_temp_c", "motor_derated_s", "motor_shutdowns", "motor_fault_s",
    "motor_rating_limited_s", "battery_rating_limited_s", "net_energy_pct_of_fuel", "fuel_l_per_100km_corrected",
    "fuel_mpg_corrected", "fuel_lge_per_100km", "fuel_lge_per_100km_corrected", "fuel_mpg_label",
    "electric_wh_per_km_label")
PERFORMANCE_KEYS = (
    "launch_target_mph", "launch_hold_end_s", "accel_0_60_mph_s", "accel_0_60_start_s", "accel_0_60_end_s",
    "launch_peak_speed_mph", "launch_peak_accel_mps2", "launch_peak_accel_g", "launch_target_reached_s",
    "launch_end_speed_error_mph", "launch_overshoot_mph", "launch_settle_s", "accel_50_70_mph_s",
    "accel_50_70_start_s", "accel_50_70_end_s", "speed_at_pass_start_mph", "braking_60_0_mph_m",
    "braking_60_0_mph_ft", "braking_start_s", "braking_start_speed_mph", "braking_end_s", "braking_60_1_mph_m",
    "braking_time_s", "braking_peak_decel_mps2", "braking_peak_decel_g", "after_stop_max_speed_mph",
    "after_stop_min_speed_mph", "pedal_overlap_steps", "sport_mode_enabled_s")
EEC_KEYS = (
    "distance_km", "distance_mi", "cycle_distance_km", "trace_miss_pct", "trace_miss_s",
    "mean_abs_speed_error_cd_mph", "mean_abs_speed_error_cs_mph", "cd_cs_switch_time_s", "cd_cs_switch_soc",
    "cd_range_km", "cd_range_mi", "cd_battery_energy_kwh", "cd_battery_wh_per_mi", "cd_fuel_l",
    "cd_fuel_lge_per_100km", "cs_distance_km", "cs_fuel_l", "cs_fuel_lge_per_100km", "cs_battery_net_kwh",
    "tank_l", "tank_lge", "cs_range_km", "total_range_km", "utility_factor", "uf_fuel_lge_per_100km",
    "uf_fuel_wh_per_km", "uf_ac_electric_wh_per_km", "uf_total_wh_per_km", "uf_wtw_petroleum_wh_per_km",
    "uf_wtw_ghg_g_per_km", "fuel_total_l", "motor_max_temp_c", "inverter_max_temp_c", "motor_derated_s",
    "motor_shutdowns", "motor_fault_s", "audit_residual_pct", "cs_net_energy_pct_of_fuel",
    "cs_fuel_lge_per_100km_corrected")
EEC_LIST_KEYS = ("soc_used_pct", "trace_miss_pct_per_period")
FOUR_CYCLE_KEYS = ("cd_electric_wh_per_km", "cd_ac_electric_wh_per_km", "cs_fuel_lge_per_100km",
                   "cs_electric_wh_per_km", "cs_fuel_lge_per_100km_corrected")
EVENT_KEYS = {"cycle": (CYCLE_KEYS, ()), "performance": (PERFORMANCE_KEYS, ()), "eec": (EEC_KEYS, EEC_LIST_KEYS),
              "four_cycle": (FOUR_CYCLE_KEYS, ()), "ishigami": (("y",), ())}


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class InputSpec(_Model):
    """One input: a distribution (its parameters) or, for a grid, its levels."""
    dist: str = "uniform"
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    sd: float | None = None
    median: float | None = None
    sigma: float | None = None
    mode: float | None = None
    values: list[Any] | None = None
    weights: list[float] | None = None
    levels: int | None = Field(None, ge=2)
    integer: bool = False          # round every value to a whole number (a count, a gear)


class CycleEvent(_Model):
    type: Literal["cycle"]
    name: str | None = None
    cycle: str = "udds"
    dt_s: float = 0.01
    soc0: float | None = None


class PerformanceEvent(_Model):
    type: Literal["performance"]
    name: str | None = None
    mode: Literal["hybrid", "motor", "engine"] = "hybrid"
    dt_s: float = 0.01
    launch_target_mph: float = 70.0
    traction: bool = False


class EecEvent(_Model):
    type: Literal["eec"]
    name: str | None = None
    dt_s: float = 0.01
    trailer: bool = True
    uf: str = "fleet"
    factors: str = "ecocar_reference"


class FourCycleEvent(_Model):
    type: Literal["four_cycle"]
    name: str | None = None
    dt_s: float = 0.01


class IshigamiEvent(_Model):
    type: Literal["ishigami"]
    name: str | None = None
    a: float = 7.0
    b: float = 0.1


EVENT_MODELS = {"cycle": CycleEvent, "performance": PerformanceEvent, "eec": EecEvent,
                "four_cycle": FourCycleEvent, "ishigami": IshigamiEvent}


class Sampling(_Model):
    method: str | None = None      # default: lhs (saltelli with analysis sobol, morris with analysis morris)
    samples: int | None = Field(None, ge=1)
    seed: int = 0
    levels: int = Field(4, ge=2)   # morris: levels of the grid its trajectories walk


class Pareto(_Model):
    objectives: list[str]
    sense: list[Literal["min", "max"]] = ["min", "min"]


class MonteCarlo(_Model):
    percentiles: list[float] = [5.0, 50.0, 95.0]


class Bounds(_Model):
    low: float
    high: float


class Budget(_Model):
    evaluations: int | None = Field(None, ge=1)
    time_s: float | None = Field(None, gt=0)


class Calibration(_Model):
    parameters: dict[str, Bounds]
    fit: list[str]
    held_out: list[str] = []
    budget: Budget
    popsize: int = Field(5, ge=2)
    dt_s: float = 0.01
    seed: int = 0


class StudySpec(_Model):
    name: str = Field(..., pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    description: str = ""
    vehicle: str = cfgmod.DEFAULT_VEHICLE
    events: list[dict] = []
    outputs: list[str] = []
    inputs: dict[str, InputSpec] = {}
    sampling: Sampling = Sampling()
    analysis: list[str] | str = []
    pareto: Pareto | None = None
    monte_carlo: MonteCarlo = MonteCarlo()
    batch_size: int | None = Field(None, ge=1)
    calibrate: Calibration | None = None


class Study:
    """A checked study: the spec, the file it came from, its events (models), their names, the outputs
    (``event.key`` or ``event.key[i]``), the inputs in order and the analyses."""

    def __init__(self, spec: StudySpec, label: str, base_dir: Path):
        self.spec = spec
        self.label = label
        self.base_dir = base_dir
        self.events: list = []
        self.names: list[str] = []
        self.analyses: list[str] = []
        self.method: str = "lhs"
        self.vehicle: str = spec.vehicle
        self._check()

    # ---- checks, each a one-line StudyError naming the file and the key --------------------------
    def fail(self, key: str, msg: str):
        raise StudyError(f"{self.label}: {key}: {msg}")

    def _check(self):
        s = self.spec
        self.vehicle = self._vehicle_ref(s.vehicle)
        if not s.events:
            if s.calibrate is None:
                self.fail("events", "give at least one event (cycle, performance, eec, four_cycle or ishigami)")
        for i, ev in enumerate(s.events):
            typ = ev.get("type")
            if typ not in EVENT_MODELS:
                self.fail(f"events[{i}].type", f"{'missing' if typ is None else repr(typ)}: choose "
                          f"{', '.join(EVENT_TYPES)}")
            try:
                model = EVENT_MODELS[typ].model_validate(ev)
            except ValidationError as e:
                self.fail(_loc(f"events[{i}]", e), _msg(e))
            name = model.name or (_cycle_event_name(model.cycle) if typ == "cycle" else typ)
            if name in self.names:
                self.fail(f"events[{i}].name", f"two events named {name!r}: give each its own name")
            if not re.fullmatch(r"[A-Za-z0-9_-]+", name):
                self.fail(f"events[{i}].name", f"{name!r}: use letters, digits, _ and -")
            if typ == "cycle":
                model = model.model_copy(update={"cycle": self._cycle_ref(model.cycle, f"events[{i}].cycle")})
            if typ == "eec":
                from ..events.metrics import UTILITY_FACTORS, energy_factors
                if model.uf not in UTILITY_FACTORS:
                    self.fail(f"events[{i}].uf", f"{model.uf!r}: choose {', '.join(UTILITY_FACTORS)}")
                try:
                    energy_factors(model.factors)
                except InputError as e:
                    self.fail(f"events[{i}].factors", str(e))
                if "trailer.enabled" in s.inputs:
                    self.fail("inputs.trailer.enabled", "the E&EC event sets the emissions trailer itself "
                              "(events[].trailer: false drives it without)")
            for fld in ("dt_s",):
                dt = getattr(model, fld, None)
                if dt is not None and not (0.0005 <= dt <= 0.5):
                    self.fail(f"events[{i}].{fld}", f"{dt:g}: the time step must be between 0.0005 and 0.5 s")
            self.events.append(model)
            self.names.append(name)
        ishigami = any(isinstance(e, IshigamiEvent) for e in self.events)
        if ishigami and len(self.events) > 1:
            self.fail("events", "the ishigami test event runs alone (its inputs x1, x2, x3 are not vehicle fields)")
        self._check_inputs(ishigami)
        self._check_outputs()
        self._check_analyses()
        if s.calibrate is not None:
            self._check_calibration()

    def _vehicle_ref(self, v: str) -> str:
        if v in cfgmod.preset_names():
            return v
        p = Path(v)
        if not p.is_absolute():
            p = self.base_dir / p
        if not p.is_file():
            self.fail("vehicle", f"{v!r}: no such preset ({', '.join(cfgmod.preset_names())}) or file")
        return str(p)

    def _cycle_ref(self, c: str, key: str) -> str:
        from .. import cycles as cycmod
        if c in cycmod.names():
            return c
        p = Path(c)
        if not p.is_absolute():
            p = self.base_dir / p
        if not p.is_file():
            self.fail(key, f"{c!r}: no such shipped cycle ({', '.join(cycmod.names())}) or file")
        return str(p)

    def _check_inputs(self, ishigami: bool):
        s = self.spec
        if s.calibrate is not None and not s.inputs:
            return
        if not s.inputs:
            self.fail("inputs", "give at least one input (section.field: {low: ..., high: ...})")
        leaves = vehicle_leaf_paths()
        for path, inp in s.inputs.items():
            key = f"inputs.{path}"
            if ishigami:
                if path not in ISHIGAMI_INPUTS:
                    self.fail(key, f"the ishigami event's inputs are {', '.join(ISHIGAMI_INPUTS)}")
            else:
                check_vehicle_path(path, key, self.label, leaves)
            check_input(inp, key, self.label, self.spec.sampling.method == "grid")
        if ishigami and set(s.inputs) != set(ISHIGAMI_INPUTS):
            missing = [x for x in ISHIGAMI_INPUTS if x not in s.inputs]
            self.fail("inputs", f"the ishigami event needs x1, x2 and x3 ({', '.join(missing)} missing)")

    def _check_outputs(self):
        s = self.spec
        if s.calibrate is not None and not s.outputs:
            return
        if not s.outputs:
            self.fail("outputs", "name at least one output (EVENT.KEY, e.g. " + f"{self.names[0]}." +
                      f"{EVENT_KEYS[self.events[0].type][0][0]})")
        seen = set()
        for i, o in enumerate(s.outputs):
            full = self.output_name(o, f"outputs[{i}]")
            if full in seen:
                self.fail(f"outputs[{i}]", f"{o!r} is given twice")
            seen.add(full)
        self.outputs = [self.output_name(o, f"outputs[{i}]") for i, o in enumerate(s.outputs)]

    def output_name(self, o: str, key: str) -> str:
        m = re.fullmatch(r"(?:([A-Za-z0-9_-]+)\.)?([a-z0-9_]+)(?:\[(\d+)\])?", str(o))
        if not m:
            self.fail(key, f"{o!r}: write EVENT.KEY (e.g. {self.names[0]}.{EVENT_KEYS[self.events[0].type][0][0]})")
        ev, k, idx = m.groups()
        if ev is None:
            if len(self.events) != 1:
                self.fail(key, f"{o!r}: with several events write EVENT.KEY (events: {', '.join(self.names)})")
            ev = self.names[0]
        if ev not in self.names:
            self.fail(key, f"{o!r}: no event named {ev!r} (events: {', '.join(self.names)})")
        typ = self.events[self.names.index(ev)].type
        scalars, lists = EVENT_KEYS[typ]
        if idx is None and k not in scalars:
            hint = f"; {k} is a list: write {ev}.{k}[0]" if k in lists else ""
            self.fail(key, f"{o!r}: the {typ} event has no output {k!r}{hint} (docs/studies.md lists them)")
        if idx is not None and k not in lists:
            self.fail(key, f"{o!r}: {k!r} is not a list output of the {typ} event")
        return f"{ev}.{k}" + (f"[{idx}]" if idx is not None else "")

    def _check_analyses(self):
        s = self.spec
        an = [s.analysis] if isinstance(s.analysis, str) else list(s.analysis)
        for i, a in enumerate(an):
            if a not in ANALYSES:
                self.fail(f"analysis[{i}]" if not isinstance(s.analysis, str) else "analysis",
                          f"{a!r}: choose {', '.join(ANALYSES)}")
        self.analyses = list(dict.fromkeys(an))
        if "sobol" in self.analyses and "morris" in self.analyses:
            self.fail("analysis", "sobol and morris draw different samples: run them as two studies")
        method = s.sampling.method
        if method is not None and method not in METHODS:
            self.fail("sampling.method", f"{method!r}: choose {', '.join(METHODS)}")
        for a, m in (("sobol", "saltelli"), ("morris", "morris")):
            if a in self.analyses:
                if method not in (None, m):
                    self.fail("sampling.method", f"analysis {a} draws its own sample ({m}): leave sampling.method "
                              f"out or set it to {m}")
                method = m
        if method in ("saltelli", "morris") and method.replace("saltelli", "sobol") not in self.analyses:
            self.fail("sampling.method", f"{method} samples are made for analysis "
                      f"{'sobol' if method == 'saltelli' else 'morris'}: add it to analysis")
        self.method = method or "lhs"
        if self.method in ("saltelli", "morris"):
            for path, inp in s.inputs.items():
                if inp.dist == "discrete":
                    self.fail(f"inputs.{path}.dist", f"analysis {'sobol' if self.method == 'saltelli' else 'morris'} "
                              "needs continuous inputs, not a discrete one")
        if self.method == "grid" and s.sampling.samples is not None:
            self.fail("sampling.samples", "a grid's size is the product of its inputs' levels: leave samples out")
        if "pareto" in self.analyses:
            if s.pareto is None:
                self.fail("pareto", "analysis pareto needs pareto: {objectives: [OUTPUT, OUTPUT], sense: [min, min]}")
            if len(s.pareto.objectives) != 2 or len(s.pareto.sense) != 2:
                self.fail("pareto.objectives", "give two objectives and their two senses (min or max)")
            for i, o in enumerate(s.pareto.objectives):
                name = self.output_name(o, f"pareto.objectives[{i}]")
                if name not in self.outputs:
                    self.fail(f"pareto.objectives[{i}]", f"{o!r} is not one of the study's outputs")
        elif s.pareto is not None:
            self.fail("pareto", "add pareto to analysis, or leave this section out")
        for i, p in enumerate(s.monte_carlo.percentiles):
            if not (0.0 <= p <= 100.0):
                self.fail(f"monte_carlo.percentiles[{i}]", f"{p:g}: a percentile is between 0 and 100")

    def _check_calibration(self):
        from ..calibration.scoreboard import FIGURE
        c = self.spec.calibrate
        if self.spec.inputs or self.spec.analysis:
            self.fail("calibrate", "a calibration study fits calibrate.parameters: leave inputs and analysis out")
        if not c.parameters:
            self.fail("calibrate.parameters", "give at least one parameter with its bounds")
        leaves = vehicle_leaf_paths()
        from ..core.schema import field_catalogue
        types = {r["path"]: r["type"] for r in field_catalogue(cfgmod.VehicleConfig)}
        for path, b in c.parameters.items():
            key = f"calibrate.parameters.{path}"
            check_vehicle_path(path, key, self.label, leaves)
            if types.get(path) not in ("float", "float | None", "int"):
                self.fail(key, f"a fitted parameter is a number; {path} is {types.get(path, 'a switch')}")
            if not b.low < b.high:
                self.fail(f"{key}.low", f"the lower bound {b.low:g} is not below the upper bound {b.high:g}")
        if not c.fit:
            self.fail("calibrate.fit", "name at least one measured figure to fit")
        for part in ("fit", "held_out"):
            for i, k in enumerate(getattr(c, part)):
                if k not in FIGURE:
                    self.fail(f"calibrate.{part}[{i}]", f"{k!r}: no such measured figure (choose "
                              f"{', '.join(FIGURE)})")
        both = set(c.fit) & set(c.held_out)
        if both:
            self.fail("calibrate.held_out", f"{sorted(both)[0]!r} is also fitted: a held-out figure checks the fit")
        if c.budget.evaluations is None and c.budget.time_s is None:
            self.fail("calibrate.budget", "give evaluations, time_s or both")
        if not (0.0005 <= c.dt_s <= 0.5):
            self.fail("calibrate.dt_s", f"{c.dt_s:g}: the time step must be between 0.0005 and 0.5 s")

    # ---- what the runner needs -------------------------------------------------------------------
    @property
    def input_paths(self) -> list[str]:
        return list(self.spec.inputs)

    @property
    def is_ishigami(self) -> bool:
        return any(isinstance(e, IshigamiEvent) for e in self.events)

    def fingerprint(self) -> str:
        """A hash of everything that decides the samples and their results."""
        blob = json.dumps({"spec": self.spec.model_dump(mode="json"), "vehicle": self.vehicle,
                           "vehicle_text": _file_text(self.vehicle),
                           "events": [e.model_dump(mode="json") for e in self.events],
                           "cycle_text": [_file_text(e.cycle) for e in self.events if e.type == "cycle"]},
                          sort_keys=True)
        return hashlib.sha1(blob.encode()).hexdigest()[:16]

    def worker_payload(self) -> dict:
        """What a worker needs to run samples (plain data, the same on every machine)."""
        return {"fingerprint": self.fingerprint(), "vehicle": self.vehicle,
                "events": [e.model_dump(mode="json") for e in self.events], "names": list(self.names),
                "outputs": list(getattr(self, "outputs", [])), "inputs": self.input_paths}


def _file_text(ref: str) -> str | None:
    p = Path(ref)
    return p.read_text(encoding="utf-8", errors="replace") if p.is_file() else None


def _cycle_event_name(cycle: str) -> str:
    stem = Path(cycle).stem if ("/" in cycle or cycle.endswith(".csv")) else cycle
    return re.sub(r"[^A-Za-z0-9_-]", "_", stem)


def _loc(prefix: str, e: ValidationError) -> str:
    loc = e.errors()[0]["loc"]
    return ".".join([prefix] + [str(x) for x in loc]) if loc else prefix


def _msg(e: ValidationError) -> str:
    err = e.errors()[0]
    if err["type"] == "extra_forbidden":
        return "unknown field"
    return err["msg"].removeprefix("Value error, ")


_LEAVES: set | None = None


def vehicle_leaf_paths() -> set:
    """Every ``section.field`` a vehicle has (schema.field_catalogue) and every ``advancements.NAME``."""
    global _LEAVES
    if _LEAVES is None:
        from ..core.schema import field_catalogue
        _LEAVES = {r["path"] for r in field_catalogue(cfgmod.VehicleConfig)} - {"advancements", "name", "description"}
        _LEAVES |= {f"advancements.{n}" for n in adv.ADVANCEMENTS} | {"advancements.all"}
    return _LEAVES


def check_vehicle_path(path: str, key: str, label: str, leaves=None):
    """``path`` must be a value of a vehicle (a section.field, not a section), checked against the schema."""
    leaves = vehicle_leaf_paths() if leaves is None else leaves
    if path in leaves:
        return
    try:
        cfgmod.parse_overrides({path: 0})
    except InputError as e:   # "--set PATH: no field 'x' in a vehicle definition"
        raise StudyError(f"{label}: {key}: {str(e).split(': ', 1)[-1]}") from None
    raise StudyError(f"{label}: {key}: {path!r} is a section, not a field (write section.field)")


def check_input(inp: InputSpec, key: str, label: str, grid: bool):
    def fail(k, msg):
        raise StudyError(f"{label}: {key}{'.' + k if k else ''}: {msg}")
    if inp.dist not in DISTRIBUTIONS:
        fail("dist", f"unknown distribution {inp.dist!r} (choose {', '.join(DISTRIBUTIONS)})")
    given = {k for k in ("low", "high", "mean", "sd", "median", "sigma", "mode", "values", "weights", "levels")
             if getattr(inp, k) is not None}
    if grid:
        if inp.values is not None:
            if given - {"values"}:
                fail(sorted(given - {"values"})[0], "a grid input gives its values, or low, high and levels")
            if not inp.values:
                fail("values", "give at least one value")
            return
        for k in ("low", "high", "levels"):
            if k not in given:
                fail(k, "a grid input needs values: [...], or low, high and levels")
        if given - {"low", "high", "levels", "dist"}:
            fail(sorted(given - {"low", "high", "levels"})[0], "not a grid parameter (values, or low, high, levels)")
        if not inp.low < inp.high:
            fail("low", f"the lower bound {inp.low:g} is not below the upper bound {inp.high:g}")
        return
    if "levels" in given:
        fail("levels", "levels belong to a grid (sampling.method: grid)")
    if "values" in given and inp.dist != "discrete":
        fail("values", "values belong to a grid (sampling.method: grid) or a discrete distribution (dist: discrete)")
    need = set(DIST_PARAMS[inp.dist]) | ({"weights"} if inp.dist == "discrete" and inp.weights is not None else set())
    for k in DIST_PARAMS[inp.dist]:
        if k not in given:
            fail(k, f"a {inp.dist} input needs {', '.join(DIST_PARAMS[inp.dist])}")
    extra = given - need
    if extra:
        fail(sorted(extra)[0], f"not a parameter of the {inp.dist} distribution ({', '.join(DIST_PARAMS[inp.dist])})")
    if inp.dist in ("uniform", "triangular") and not inp.low < inp.high:
        fail("low", f"the lower bound {inp.low:g} is not below the upper bound {inp.high:g}")
    if inp.dist == "triangular" and not inp.low <= inp.mode <= inp.high:
        fail("mode", f"{inp.mode:g} is not between low {inp.low:g} and high {inp.high:g}")
    if inp.dist == "normal" and not inp.sd > 0:
        fail("sd", f"{inp.sd:g}: a standard deviation is above 0")
    if inp.dist == "lognormal":
        if not inp.median > 0:
            fail("median", f"{inp.median:g}: a lognormal's median is above 0")
        if not inp.sigma > 0:
            fail("sigma", f"{inp.sigma:g}: sigma (the standard deviation of the log) is above 0")
    if inp.dist == "discrete":
        if not inp.values:
            fail("values", "give at least one value")
        kinds = {type(v).__name__ if not isinstance(v, (int, float)) or isinstance(v, bool) else "number"
                 for v in inp.values}
        if len(kinds) > 1 or kinds - {"number", "str", "bool"}:
            fail("values", "the values must all be numbers, all strings or all true/false")
        if inp.weights is not None:
            if len(inp.weights) != len(inp.values):
                fail("weights", f"{len(inp.weights)} weights for {len(inp.values)} values")
            if any(w < 0 for w in inp.weights) or not math.fsum(inp.weights) > 0:
                fail("weights", "weights are at least 0 and not all 0")


def _read(path: Path) -> tuple[dict, str]:
    label = str(path)
    if not path.exists():
        raise StudyError(f"{label}: no such study file")
    text = read_user_text(path, label)
    try:
        data = yaml.load(text, Loader=cfgmod._UniqueKeyLoader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark else ""
        raise StudyError(f"{label}:{where}: not valid YAML ({getattr(e, 'problem', e)})") from None
    if not isinstance(data, dict):
        raise StudyError(f"{label}: a study file is a YAML mapping (name, vehicle, events, inputs, outputs, ...)")
    return data, label


def load_study(source) -> Study:
    """A checked :class:`Study` from a YAML file path, or from a mapping (named "study" in messages,
    paths relative to the current folder)."""
    if isinstance(source, Study):
        return source
    if isinstance(source, dict):
        data, label, base = dict(source), "study", Path.cwd()
    else:
        p = Path(source)
        data, label = _read(p)
        base = p.resolve().parent
    try:
        spec = StudySpec.model_validate(data)
    except ValidationError as e:
        raise StudyError(f"{label}: {_loc('', e).lstrip('.') or 'study'}: {_msg(e)}") from None
    return Study(spec, label, base)
