"""What one sample runs: the study's events on the sample's vehicle, and the outputs picked from them.

A worker keeps one :class:`Context` per study (the base vehicle's files read once, the cycles loaded
once, a ``simulate.RunCache`` of packed components and resampled cycles), so that a batch of samples
rebuilds only what its inputs change. The vehicle of a sample is resolved from the base vehicle's
files with the sample's inputs as overrides, exactly as ``phevsim run --vehicle V --set ...`` and
``phevsim.load_vehicle(V, overrides)`` resolve it; a cycle event returns the same summary as
``phevsim.core.simulate`` (its summary-only path skips the time-series table).

A sample whose inputs break a vehicle rule, or whose simulation goes non-finite, is a failed sample:
``status`` "failed" and the one-line message in ``error``; the study goes on.
"""
from __future__ import annotations

import math
import re

from ..vehicle import config as cfgmod
from ..errors import InputError, SimulationError
from .samplers import value_of


def ishigami(x1: float, x2: float, x3: float, a: float = 7.0, b: float = 0.1) -> float:
    """The Ishigami function, sin x1 + a sin^2 x2 + b x3^4 sin x1, a standard test of sensitivity analysis
    (x_i uniform on [-pi, pi]; with a 7, b 0.1: S1 0.314, S2 0.442, S3 0; ST1 0.558, ST2 0.442, ST3 0.244)."""
    return math.sin(x1) + a * math.sin(x2) ** 2 + b * x3 ** 4 * math.sin(x1)


def ishigami_indices(a: float = 7.0, b: float = 0.1) -> dict:
    """The analytic first and total order Sobol' indices of the Ishigami function."""
    pi = math.pi
    v1 = 0.5 * (1 + b * pi ** 4 / 5) ** 2
    v2 = a ** 2 / 8
    v13 = b ** 2 * pi ** 8 * (1 / 18 - 1 / 50)
    var = v1 + v2 + v13
    return {"S1": [v1 / var, v2 / var, 0.0], "ST": [(v1 + v13) / var, v2 / var, v13 / var]}


class Context:
    """A study's fixed parts on one worker."""

    def __init__(self, payload: dict):
        from .. import cycles as cycmod
        from ..core.simulate import RunCache
        from .spec import EVENT_MODELS
        self.payload = payload
        self.events = [EVENT_MODELS[e["type"]].model_validate(e) for e in payload["events"]]
        self.names = payload["names"]
        self.outputs = [_parse_output(o) for o in payload["outputs"]]
        self.ishigami = any(e.type == "ishigami" for e in self.events)
        self.cache = RunCache()
        self.cycles = {}
        self.chain = None
        self._base = None
        if not self.ishigami:
            self.chain = cfgmod._load_chain(payload["vehicle"])   # (raw data, label, origins), read once
            data, label, origins = self.chain
            self._base = cfgmod.resolve(data, {}, label, origins).model_dump()
            for e in self.events:
                if e.type == "cycle":
                    self.cycles[e.cycle] = cycmod.load_cycle(e.cycle)
        self._perf_cycles = {}

    def vehicle(self, overrides: dict):
        """The sample's vehicle: ``config.resolve`` of the base vehicle's files with the inputs as
        overrides. Inputs that are plain fields (no advancement switch) are set on the resolved base
        instead, which validates the same mapping (the advancement table and the defaults are applied
        already) with the same messages, without copying and merging the files' data again."""
        from pydantic import ValidationError
        data, label, origins = self.chain
        ov = cfgmod.parse_overrides(overrides)
        if any(p.startswith("advancements.") for p in ov):
            return cfgmod.resolve(data, ov, label, origins)
        d = dict(self._base)
        for path, value in ov.items():
            parts = path.split(".")
            node = d
            for part in parts[:-1]:
                node[part] = dict(node[part])
                node = node[part]
            node[parts[-1]] = value
        try:
            cfg = cfgmod.VehicleConfig.model_validate(d)
        except ValidationError as e:
            loc = e.errors()[0]["loc"]
            raise InputError(cfgmod._format_validation(e, cfgmod._source(loc, ov, label, origins))) from None
        cfgmod._check_consistency(cfg, lambda *paths: cfgmod._rule_source(paths, ov, label, origins))
        return cfg

    def evaluate(self, inputs: dict) -> dict:
        """{output: value} of one sample; raises InputError / SimulationError for a failed one."""
        inputs = {k: value_of(v) for k, v in inputs.items()}
        if self.ishigami:
            ev = self.events[0]
            results = {self.names[0]: {"y": ishigami(inputs["x1"], inputs["x2"], inputs["x3"], ev.a, ev.b)}}
        else:
            veh = self.vehicle(inputs)
            results = {name: self._run(ev, veh) for name, ev in zip(self.names, self.events)}
        out = {}
        for full, (ev, key, idx) in zip(self.payload["outputs"], self.outputs):
            v = results[ev].get(key)
            if idx is not None:
                v = v[idx] if isinstance(v, (list, tuple)) and idx < len(v) else None
            out[full] = None if v is None else float(v)
        return out

    def _run(self, ev, veh) -> dict:
        from ..core.simulate import simulate
        if ev.type == "cycle":
            return simulate(veh, self.cycles[ev.cycle], dt_s=ev.dt_s, soc0=ev.soc0, summary_only=True,
                            cache=self.cache).summary
        if ev.type == "performance":
            from ..events.performance import run_performance
            ov = ["traction.enabled=true"] if ev.traction else None
            figs, _ = run_performance(veh, ev.mode, ov, dt_s=ev.dt_s, launch_target_mph=ev.launch_target_mph)
            return figs
        if ev.type == "eec":
            from ..events.eec import run_eec
            m, _ = run_eec(veh, None, trailer=ev.trailer, uf_curve=ev.uf, factors=ev.factors, dt_s=ev.dt_s)
            return m
        if ev.type == "four_cycle":
            from ..events.eec import four_cycle
            return four_cycle(veh, None, dt_s=ev.dt_s)
        raise InputError(f"unknown event type {ev.type!r}")


def _parse_output(full: str):
    m = re.fullmatch(r"([A-Za-z0-9_-]+)\.([a-z0-9_]+)(?:\[(\d+)\])?", full)
    return m.group(1), m.group(2), (int(m.group(3)) if m.group(3) is not None else None)


def run_sample(ctx: Context, inputs: dict) -> tuple[dict, str, str | None]:
    """(outputs, status, error): "ok", or "failed" with the one-line message (outputs then null)."""
    try:
        out = ctx.evaluate(inputs)
    except (InputError, SimulationError) as e:
        return {o: None for o in ctx.payload["outputs"]}, "failed", " ".join(str(e).split())
    except Exception as e:   # anything else is recorded too, so that a long study goes on
        return {o: None for o in ctx.payload["outputs"]}, "failed", f"{type(e).__name__}: {' '.join(str(e).split())}"
    bad = [k for k, v in out.items() if v is not None and not math.isfinite(v)]
    if bad:
        return ({o: None for o in ctx.payload["outputs"]}, "failed",
                f"output {bad[0]} is not finite ({out[bad[0]]})")
    return out, "ok", None
