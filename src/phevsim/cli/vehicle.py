"""The vehicle commands: vehicle list, show, fields, advancements."""
from __future__ import annotations

import sys
from typing import List, Optional

import typer
from rich.console import Console
from rich.table import Table

from ..vehicle import advancements as adv
from ..vehicle import config as cfgmod
from .common import JsonOpt, SetOpt, emit_json, guarded, out, vehicle_app
from ..errors import InputError
from ..core.simulate import load_vehicle


@vehicle_app.command("list")
@guarded
def vehicle_list(as_json: bool = JsonOpt):
    """List the shipped presets."""
    names = cfgmod.preset_names()
    if as_json:
        emit_json({"presets": names})
    else:
        for n in names:
            v = load_vehicle(n)
            out.print(f"{n}: {v.description}")


@vehicle_app.command("show")
@guarded
def vehicle_show(vehicle: str = typer.Argument(cfgmod.DEFAULT_VEHICLE), set_: Optional[List[str]] = SetOpt,
                 as_json: bool = JsonOpt):
    """Print the fully resolved vehicle definition (YAML, or JSON with --json)."""
    v = load_vehicle(vehicle, set_)
    if as_json:
        emit_json(v.model_dump(mode="json"))
    else:
        sys.stdout.write(cfgmod.dump_yaml(v))


def list_advancements(as_json: bool = False):
    """The named model advancements (switches), their tier and the parameters each governs, with the value
    without and with it (the tier's two presets: reference original -> thesis, complete thesis -> pttr)."""
    rows = []
    for n, a in adv.ADVANCEMENTS.items():
        without, with_, _flag = adv.TIERS[a.tier]
        rows.append({"name": n, "title": a.title, "tier": a.tier, "without_preset": without, "with_preset": with_,
                     "params": {p: {"without": o, "with": t} for p, (o, t) in a.params.items()}})
    if as_json:
        emit_json({"advancements": rows})
        return
    t = Table(title="advancements (set with --set advancements.NAME=false)")
    t.add_column("name")
    t.add_column("what")
    t.add_column("tier (without -> with)")
    t.add_column("parameters (without -> with)")
    for r in rows:
        t.add_row(r["name"], r["title"], f"{r['tier']} ({r['without_preset']} -> {r['with_preset']})",
                  "; ".join(f"{p}: {v['without']} -> {v['with']}" for p, v in r["params"].items()))
    out.print(t)
PRESET_ORDER = ("pttr", "thesis", "original", "stock", "series")


@vehicle_app.command("fields")
@guarded
def vehicle_fields(vehicle: str = typer.Option(cfgmod.DEFAULT_VEHICLE, "--vehicle", "-v",
                                               help="the vehicle whose values are listed beside the defaults"),
                   set_: Optional[List[str]] = SetOpt,
                   section: Optional[str] = typer.Option(None, "--section", help="only this section (e.g. motor)"),
                   markdown: bool = typer.Option(False, "--markdown", help="every preset's values side by side as "
                                                                          "Markdown tables (docs/parameters.md)"),
                   as_json: bool = JsonOpt):
    """Every vehicle parameter: path, unit, allowed range, default, the vehicle's value and meaning."""
    from ..core.schema import field_catalogue, parameter_tables, range_text, value_text
    if markdown:   # the tables of docs/parameters.md: every preset's values side by side
        names = sorted(cfgmod.preset_names(), key=lambda n: (PRESET_ORDER.index(n) if n in PRESET_ORDER else 99, n))
        typer.echo(parameter_tables(cfgmod.VehicleConfig, {n: load_vehicle(n) for n in names}), nl=False)
        return
    v = load_vehicle(vehicle, set_)
    rows = field_catalogue(cfgmod.VehicleConfig, v)
    if section is not None:
        rows = [r for r in rows if r["path"].split(".")[0] == section]
        if not rows:
            raise InputError(f"--section {section!r}: no such section (see `phevsim vehicle show`)")
    if as_json:
        emit_json({"vehicle": v.name, "fields": rows})
        return
    t = Table(title=f"vehicle parameters ({v.name}'s values; --set PATH=VALUE changes one)")
    for c in ("path", "unit", "range", "default", "value", "meaning"):
        t.add_column(c, overflow="fold")
    for r in rows:
        t.add_row(r["path"], r["unit"], range_text(r), "required" if r.get("required") else value_text(r["default"]),
                  value_text(r.get("value")), r["description"])
    Console(width=max(out.width, 160)).print(t) if not out.is_terminal else out.print(t)
@vehicle_app.command("advancements")
@guarded
def vehicle_advancements(as_json: bool = JsonOpt):
    """List the named advancements (switches), their tier and the parameters each governs (without -> with)."""
    list_advancements(as_json)
