"""``phevsim compare A B [C ...] --event run|performance|eec|four-cycle``: the same event on several
vehicles, the figures side by side with each one's difference from the first vehicle (the reference),
in the figure's unit and in %. Registered on phevsim.cli.app."""
from __future__ import annotations

from typing import List, Optional

import typer
from rich.table import Table

from .common import JsonOpt, SetOpt, app, emit_json, fmt, guarded, print_warnings
from .validation import _console
from ..errors import InputError
from ..reporting.report import EEC_ROWS, PERF_ROWS, SUMMARY_ROWS

EVENTS = ("run", "performance", "eec", "four-cycle")
FOUR_CYCLE_ROWS = [("cd_electric_wh_per_km", "CD electric (weighted)", "Wh/km"),
                   ("cd_ac_electric_wh_per_km", "CD AC electric (weighted)", "Wh/km"),
                   ("cs_fuel_lge_per_100km", "CS fuel (weighted)", "Lge/100 km"),
                   ("cs_fuel_lge_per_100km_corrected", "CS fuel, charge-corrected (weighted)", "Lge/100 km"),
                   ("cs_electric_wh_per_km", "CS electric (weighted)", "Wh/km")]
ROWS = {"run": SUMMARY_ROWS, "performance": PERF_ROWS, "eec": EEC_ROWS, "four-cycle": FOUR_CYCLE_ROWS}


def event_figures(event: str, vehicle: str, overrides, cycle: str, soc0, dt_s: float, mode: str) -> dict:
    """The figures of one event on one vehicle (the dict its own command prints with --json)."""
    if event == "run":
        from ..cycles import load_cycle
        from ..core.simulate import simulate
        return simulate(vehicle if overrides is None else _veh(vehicle, overrides), load_cycle(cycle),
                        dt_s=dt_s, soc0=soc0).summary
    if event == "performance":
        from ..events.performance import run_performance
        return run_performance(vehicle, mode, overrides, dt_s=dt_s)[0]
    if event == "eec":
        from ..events.eec import run_eec
        return run_eec(vehicle, overrides, dt_s=dt_s)[0]
    from ..events.eec import four_cycle
    return four_cycle(vehicle, overrides, dt_s=dt_s)


def _veh(vehicle, overrides):
    from ..core.simulate import load_vehicle
    return load_vehicle(vehicle, overrides)


def compare(vehicles: list[str], event: str = "run", overrides=None, cycle: str = "udds", soc0=None,
            dt_s: float = 0.01, mode: str = "hybrid") -> dict:
    """{"event", "vehicles", "reference", "figures": [{key, label, unit, values, difference,
    difference_pct}], "warnings": {vehicle: [...]}}: difference = value - the first vehicle's value,
    difference_pct = that in % of the first's (null where either is null or the first is 0)."""
    if event not in EVENTS:
        raise InputError(f"--event {event!r}: choose {', '.join(EVENTS)}")
    if len(vehicles) < 2:
        raise InputError(f"compare: give at least two vehicles (got {len(vehicles)})")
    if event != "run" and (cycle != "udds" or soc0 is not None):
        raise InputError("--cycle/--soc0: only with --event run")
    results = {}
    labels = []
    for v in vehicles:
        label = v if v not in labels else f"{v} ({labels.count(v) + 1})"
        labels.append(label)
        results[label] = event_figures(event, v, overrides, cycle, soc0, dt_s, mode)
    ref = labels[0]
    figures = []
    for key, label, unit in ROWS[event]:
        vals = {n: _number(results[n].get(key)) for n in labels}
        r = vals[ref]
        diff = {n: (None if vals[n] is None or r is None else vals[n] - r) for n in labels[1:]}
        pct = {n: (None if diff[n] is None or r == 0 else 100.0 * diff[n] / abs(r)) for n in labels[1:]}
        figures.append({"key": key, "label": label, "unit": unit, "values": vals, "difference": diff,
                        "difference_pct": pct})
    return {"event": event, "vehicles": labels, "reference": ref, "figures": figures,
            "warnings": {n: results[n].get("warnings", []) for n in labels},
            "names": {n: results[n].get("vehicle", n) for n in labels}}


def _number(x):
    if isinstance(x, bool) or x is None:
        return None
    try:
        return float(x)
    except (TypeError, ValueError):
        return None


@app.command("compare")
@guarded
def compare_cmd(vehicles: List[str] = typer.Argument(..., help="two or more presets or YAML files; the first is "
                                                     "the reference"),
                event: str = typer.Option("run", "--event", "-e", help="run | performance | eec | four-cycle"),
                cycle: str = typer.Option("udds", "--cycle", "-c", help="with --event run: the cycle"),
                soc0: Optional[float] = typer.Option(None, "--soc0", help="with --event run: the initial SOC"),
                mode: str = typer.Option("hybrid", "--mode", help="with --event performance: hybrid, motor, engine"),
                dt: float = typer.Option(0.01, "--dt", help="simulation time step [s]"),
                set_: Optional[List[str]] = SetOpt,
                as_json: bool = JsonOpt):
    """The same event on several vehicles: the figures side by side, with the difference from the first."""
    r = compare(vehicles, event, set_, cycle, soc0, dt, mode)
    if as_json:
        emit_json(r)
        return
    ref = r["reference"]
    t = Table(title=f"compare: {event}" + (f" on {cycle}" if event == "run" else "") + f" (difference from {ref})")
    t.add_column("figure")
    t.add_column("unit")
    for n in r["vehicles"]:
        t.add_column(n, justify="right")
    for n in r["vehicles"][1:]:
        t.add_column(f"{n} - {ref}", justify="right")
    for f in r["figures"]:
        cells = [fmt(f["values"][n]) for n in r["vehicles"]]
        for n in r["vehicles"][1:]:
            d, p = f["difference"][n], f["difference_pct"][n]
            cells.append("-" if d is None else f"{d:+.3f}" + ("" if p is None else f" ({p:+.1f} %)"))
        t.add_row(f["label"], f["unit"], *cells)
    _console(40 + 30 * len(r["vehicles"])).print(t)
    for n, ws in r["warnings"].items():
        if ws:
            _console(120).print(f"{n}:", markup=False)
            print_warnings(ws)
