"""The event commands: performance, eec, four-cycle."""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer
from rich.table import Table

from .. import cycles as cycmod
from .common import (FaultOpt, JsonOpt, SetOpt, VehicleOpt, app, check_new_file, emit_json, err, fmt, guarded, out,
                     print_warnings)
from ..errors import InputError
from ..events.performance import LAUNCH_TARGET_MPH, LAUNCH_TARGET_RANGE_MPH
from ..reporting.report import EEC_ROWS, PERF_ROWS
from ..core.simulate import simulate
from .run import write_timeseries


@app.command()
@guarded
def performance(vehicle: str = VehicleOpt,
                mode: str = typer.Option("hybrid", "--mode", help="hybrid (both axles, sport mode), motor, engine"),
                set_: Optional[List[str]] = SetOpt, dt: float = typer.Option(0.01, "--dt"),
                traction: bool = typer.Option(False, "--traction", help="turn the tyre traction limit on"),
                launch_target: float = typer.Option(
                    LAUNCH_TARGET_MPH, "--launch-target-mph",
                    help="the launch's target speed (above {:g}, at most {:g} mph)".format(*LAUNCH_TARGET_RANGE_MPH)),
                plot: Optional[Path] = typer.Option(None, "--plot", help="write the event plot (.png/.pdf/.svg)"),
                force: bool = typer.Option(False, "--force", help="overwrite an existing --plot file"),
                as_json: bool = JsonOpt):
    """Dynamic performance events: 0-60 mph, 50-70 mph and 60-0 mph braking (docs/spec.md, 12)."""
    from ..events.performance import MODES, run_performance
    if mode not in MODES:
        raise InputError(f"--mode {mode!r}: choose {', '.join(MODES)}")
    check_new_file(plot, force, "--plot")
    overrides = list(set_ or [])
    if traction:
        overrides.append("traction.enabled=true")
    figs, res = run_performance(vehicle, mode, overrides, dt_s=dt, launch_target_mph=launch_target)
    if plot is not None:
        from ..reporting.plotting import plot_performance
        plot_performance(res, figs, plot)
    if as_json:
        emit_json(figs)
        return
    t = Table(title=f"performance: {figs['vehicle']}, {mode}" + (", traction limit on" if traction else ""))
    t.add_column("figure")
    t.add_column("value", justify="right")
    t.add_column("unit")
    for k, label, unit in PERF_ROWS:
        v = figs.get(k)
        t.add_row(label, "not reached" if v is None else fmt(v, 2), unit)
    out.print(t)
    for k, rule in figs["rules"].items():
        out.print(f"[bold]{k}[/bold]: {rule}")
    print_warnings(figs["warnings"])
    if plot is not None:
        out.print(f"wrote {plot}")


@app.command()
@guarded
def eec(vehicle: str = VehicleOpt, set_: Optional[List[str]] = SetOpt,
        fault: Optional[str] = FaultOpt,
        no_trailer: bool = typer.Option(False, "--no-trailer", help="drive without the emissions trailer"),
        uf: str = typer.Option("fleet", "--uf", help="utility factor curve: fleet or multiday"),
        factors: str = typer.Option("ecocar_reference", "--factors", help="well-to-wheel factor set"),
        dt: float = typer.Option(0.01, "--dt"),
        plot: Optional[Path] = typer.Option(None, "--plot", help="write the event plot (.png/.pdf/.svg)"),
        out_file: Optional[Path] = typer.Option(None, "--out", help="write the time series (.csv or .parquet)"),
        force: bool = typer.Option(False, "--force", help="overwrite existing --plot/--out files"),
        as_json: bool = JsonOpt):
    """The on-road Emissions & Energy Consumption event: CD -> CS, thermal, faults, competition metrics."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from ..events.eec import eec_metrics, eec_vehicle
    from ..events.metrics import UTILITY_FACTORS, energy_factors
    from ..core.simulate import Fault
    check_new_file(plot, force, "--plot")
    check_new_file(out_file, force, "--out")
    if uf not in UTILITY_FACTORS:
        raise InputError(f"--uf {uf!r}: choose {', '.join(UTILITY_FACTORS)}")
    energy_factors(factors)
    flt = Fault.parse(fault)
    veh = eec_vehicle(vehicle, set_, trailer=not no_trailer)
    cyc = cycmod.load_cycle("eec")
    with Progress(TextColumn("E&EC {task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f} %"),
                  TimeRemainingColumn(), console=err, transient=True,
                  disable=not err.is_terminal) as prog:
        task = prog.add_task(veh.name, total=1.0)
        res = simulate(veh, cyc, dt_s=dt, soc0=1.0, fault=flt,
                       progress=lambda done, total: prog.update(task, completed=done / total))
    m = eec_metrics(res, uf, factors)
    if out_file is not None:
        write_timeseries(res.timeseries, out_file)
    if plot is not None:
        from ..reporting.plotting import plot_eec
        plot_eec(res, m, plot)
    if as_json:
        emit_json(m)
        return
    t = Table(title=f"E&EC: {veh.name}" + (" (no trailer)" if no_trailer else " with trailer")
              + (f", fault {fault}" if fault else ""))
    t.add_column("metric")
    t.add_column("value", justify="right")
    t.add_column("unit")
    for k, label, unit in EEC_ROWS:
        t.add_row(label, fmt(m.get(k)), unit)
    out.print(t)
    p = Table(title="per segment")
    for c in ("segment", "SOC used [%]", "trace miss [%]", "distance [km]", "fuel [L]", "motor max [°C]"):
        p.add_column(c)
    for r in m["periods"]:
        p.add_row(r["segment"], f"{r['soc_used_pct']:.1f}", f"{r['trace_miss_pct']:.2f}", f"{r['distance_km']:.2f}",
                  f"{r['fuel_l']:.2f}", f"{r['motor_max_temp_c']:.0f}")
    out.print(p)
    print_warnings(m["warnings"])
    for q in (plot, out_file):
        if q is not None:
            out.print(f"wrote {q}")


@app.command("four-cycle")
@guarded
def four_cycle_cmd(vehicle: str = VehicleOpt, set_: Optional[List[str]] = SetOpt, as_json: bool = JsonOpt):
    """EcoCAR 4-cycle: 505, HWFET, US06 city, US06 highway weighted 0.29/0.12/0.14/0.45 (CD and CS)."""
    from ..events.eec import four_cycle
    r = four_cycle(vehicle, set_)
    if as_json:
        emit_json(r)
        return
    t = Table(title=f"4-cycle: {r['vehicle']}")
    for c in ("cycle", "weight", "CD Wh/km", "CD miss %", "CS Lge/100 km", "CS net % of fuel",
              "CS Lge/100 km corrected", "CS Wh/km", "CS miss %"):
        t.add_column(c)

    def f(x, nd):
        return "-" if x is None else f"{x:.{nd}f}"
    for row in r["cycles"]:
        t.add_row(row["cycle"], f"{row['weight']:.2f}", f(row["cd_electric_wh_per_km"], 1),
                  f(row["cd_trace_miss_pct"], 2), f(row["cs_fuel_lge_per_100km"], 2),
                  f(row["cs_net_energy_pct_of_fuel"], 2), f(row["cs_fuel_lge_per_100km_corrected"], 2),
                  f(row["cs_electric_wh_per_km"], 1), f(row["cs_trace_miss_pct"], 2))
    t.add_row("weighted", "1.00", f(r["cd_electric_wh_per_km"], 1), "", f(r["cs_fuel_lge_per_100km"], 2), "",
              f(r["cs_fuel_lge_per_100km_corrected"], 2), f(r["cs_electric_wh_per_km"], 1), "")
    out.print(t)
    print_warnings(r["warnings"])
