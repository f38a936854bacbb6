"""The commands that run a vehicle on a cycle and list what a run gives: run, audit, cycles, outputs."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import List, Optional

import typer
from rich.table import Table

from .. import cycles as cycmod
from .common import (FaultOpt, JsonOpt, SetOpt, VehicleOpt, app, check_new_file, emit_json, err, fmt, guarded, out,
                     print_warnings)
from ..errors import InputError
from ..reporting.report import SUMMARY_ROWS
from ..core.simulate import load_vehicle, simulate
from ..units import m_to_km, mps_to_mph


def write_timeseries(df, path: Path):
    """The time series as CSV or Parquet, written atomically (phevsim.reporting.atomic)."""
    from ..reporting.atomic import write_frame
    write_frame(df, path)


def print_summary(s: dict, title: str):
    t = Table(title=title)
    t.add_column("metric")
    t.add_column("value", justify="right")
    t.add_column("unit")
    for k, label, unit in SUMMARY_ROWS:
        t.add_row(label, fmt(s.get(k)), unit)
    out.print(t)
    print_warnings(s.get("warnings"))


SpeedUnitOpt = typer.Option(None, "--speed-unit", help="unit of a CSV 'speed' column: mps, mph, kmh")
IgnoreColumnsOpt = typer.Option(None, "--ignore-columns", help="columns of a cycle CSV to drop: a,b,c (else unknown "
                                "or unused columns are an error)")


def _columns(text):
    return [c.strip() for c in text.split(",") if c.strip()] if text else None


@app.command()
@guarded
def run(vehicle: str = VehicleOpt,
        cycle: str = typer.Option("udds", "--cycle", "-c", help="shipped cycle name or CSV file"),
        soc0: Optional[float] = typer.Option(None, help="initial SOC 0-1 (default 0.90)"),
        dt: float = typer.Option(0.01, "--dt", help="simulation time step [s]"),
        output_dt: Optional[float] = typer.Option(None, "--output-dt", help="time-series output interval [s], "
                                                  "a multiple of --dt (default: the one nearest 0.1 s)"),
        set_: Optional[List[str]] = SetOpt,
        speed_unit: Optional[str] = SpeedUnitOpt,
        ignore_columns: Optional[str] = IgnoreColumnsOpt,
        fault: Optional[str] = FaultOpt,
        out_file: Optional[Path] = typer.Option(None, "--out", help="write the time series (.csv or .parquet)"),
        channels: Optional[str] = typer.Option(None, "--channels", help="comma-separated time-series columns to keep in --out"),
        plot: Optional[Path] = typer.Option(None, "--plot", help="write a plot (.png/.pdf/.svg)"),
        force: bool = typer.Option(False, "--force", help="overwrite existing --out/--plot files"),
        controller: Optional[Path] = typer.Option(None, "--controller", help="a plug-in supervisory controller: "
                                                  "a Python file defining control(veh, inp, out, mem) "
                                                  "(docs/controllers.md)"),
        as_json: bool = JsonOpt):
    """Simulate a vehicle on a drive cycle and print the summary."""
    check_new_file(out_file, force, "--out")
    check_new_file(plot, force, "--plot")
    if channels is not None and plot is not None:
        raise InputError("--channels and --plot: the plot needs every channel; leave --channels out")
    veh = load_vehicle(vehicle, set_)
    cyc = cycmod.load_cycle(cycle, speed_unit, _columns(ignore_columns))
    chan = [c.strip() for c in channels.split(",") if c.strip()] if channels else None
    res = simulate(veh, cyc, dt_s=dt, output_dt_s=output_dt, soc0=soc0, fault=fault, channels=chan,
                   controller=controller)
    if out_file is not None:
        write_timeseries(res.timeseries, out_file)
    if plot is not None:
        from ..reporting.plotting import plot_run
        plot_run(res, plot)
    if as_json:
        emit_json(res.summary)
    else:
        print_summary(res.summary, f"{veh.name} on {cyc.name} (dt {dt} s)")
        for p in (out_file, plot):
            if p is not None:
                out.print(f"wrote {p}")


def print_audit(a: dict, title: str):
    t = Table(title=title)
    for c in ("component", "in + [kWh]", "in - [kWh]", "out + [kWh]", "out - [kWh]", "loss [kWh]",
              "eff driving", "eff back-driven"):
        t.add_column(c, justify="right" if c != "component" else "left")
    for r in a["components"]:
        e1 = r["efficiency_driving"]
        e2 = r["efficiency_backdriven"]
        t.add_row(r["component"], fmt(r["in_pos_kwh"]), fmt(r["in_neg_kwh"]), fmt(r["out_pos_kwh"]),
                  fmt(r["out_neg_kwh"]), fmt(r["loss_kwh"]), "-" if e1 is None else f"{100 * e1:.1f} %",
                  "-" if e2 is None else f"{100 * e2:.1f} %")
    out.print(t)
    road = Table(title="road load and closure")
    road.add_column("item")
    road.add_column("value", justify="right")
    for k, v in a["road"].items():
        road.add_row(k, fmt(v))
    road.add_row("positive_tractive_wh_per_km", fmt(a["positive_tractive_wh_per_km"], 1))
    road.add_row("battery_internal_loss_kwh", fmt(a["battery_internal_loss_kwh"]))
    road.add_row("residual_kwh", f"{a['residual_kwh']:.3e}")
    pct = a["audit_residual_pct"]
    road.add_row("audit_residual_pct", "-" if pct is None else f"{pct:.3e}")
    out.print(road)


@app.command()
@guarded
def audit(vehicle: str = VehicleOpt, cycle: str = typer.Option("udds", "--cycle", "-c"),
          soc0: Optional[float] = typer.Option(None), dt: float = typer.Option(0.01, "--dt"),
          set_: Optional[List[str]] = SetOpt, speed_unit: Optional[str] = SpeedUnitOpt,
          ignore_columns: Optional[str] = IgnoreColumnsOpt, as_json: bool = JsonOpt):
    """Energy flow audit: every component's energy in/out (positive and negative), losses, closure."""
    veh = load_vehicle(vehicle, set_)
    res = simulate(veh, cycmod.load_cycle(cycle, speed_unit, _columns(ignore_columns)), dt_s=dt, soc0=soc0)
    a = res.audit.as_dict()
    a["warnings"] = res.summary["warnings"]
    if as_json:
        emit_json(a)
    else:
        print_audit(a, f"energy audit: {veh.name} on {res.cycle.name}")
        print_warnings(a["warnings"])


def export_cycle(name: str, out_file: Optional[Path], force: bool):
    """A shipped cycle as CSV (time_s, speed_mps, grade and, where it has them, key, shifter and
    brake_hold), to stdout or to ``out_file`` (atomically; an existing file only with --force)."""
    import pandas as pd
    if name.lower() not in cycmod.BUILTIN:
        raise InputError(f"--export {name!r}: not a shipped cycle ({', '.join(cycmod.names())})")
    if out_file is not None:
        if out_file.exists() and not force:
            raise InputError(f"--out {out_file}: the file exists; pass --force to overwrite it")
        if out_file.suffix.lower() != ".csv":
            raise InputError(f"--out {out_file}: write a .csv file")
    c = cycmod.load_cycle(name)
    df = pd.DataFrame({"time_s": c.time_s, "speed_mps": c.speed_mps, "grade": c.grade})
    for col, default in (("key", 2), ("shifter", 4), ("brake_hold", 0)):
        x = getattr(c, col)
        if (x != default).any():
            df[col] = x
    text = df.to_csv(index=False, float_format="%.6g")
    if out_file is None:
        sys.stdout.write(text)
    else:
        from ..reporting.atomic import write_text
        write_text(out_file, text)
        err.print(f"wrote {out_file}")


@app.command()
@guarded
def cycles(as_json: bool = JsonOpt,
           export: Optional[str] = typer.Option(None, "--export", help="write the shipped cycle NAME as CSV "
                                                 "(to stdout, or to --out)"),
           out_file: Optional[Path] = typer.Option(None, "--out", help="with --export: the CSV file to write"),
           force: bool = typer.Option(False, "--force", help="with --export --out: overwrite an existing file")):
    """List the shipped drive cycles (with their source and licence), or export one as CSV."""
    if export is not None:
        return export_cycle(export, out_file, force)
    if out_file is not None or force:
        raise InputError("--out/--force: only with --export NAME")
    rows = []
    for name in cycmod.names():
        c = cycmod.load_cycle(name)
        rows.append({"name": name, "description": cycmod.BUILTIN[name][0], "duration_s": c.duration_s,
                     "distance_km": m_to_km(c.distance_m), "top_speed_mph": mps_to_mph(c.top_speed_mps),
                     "source": cycmod.SOURCES.get(name, "")})
    if as_json:
        emit_json({"cycles": rows})
        return
    t = Table(title="shipped cycles (phevsim cycles --export NAME writes one as CSV)")
    for col in ("name", "description", "duration [s]", "distance [km]", "top speed [mph]", "source and licence"):
        t.add_column(col, overflow="fold")
    for r in rows:
        t.add_row(r["name"], r["description"], f"{r['duration_s']:.0f}", f"{r['distance_km']:.2f}",
                  f"{r['top_speed_mph']:.1f}", r["source"])
    out.print(t)


@app.command()
@guarded
def outputs(as_json: bool = JsonOpt,
            markdown: bool = typer.Option(False, "--markdown", help="print the tables of docs/outputs.md")):
    """List the time-series channels a run records and the accounts it books, each with the component that
    declares it, its unit and what it holds (an account's role: how the energy audit counts it)."""
    from ..core import accounts as acmod
    if markdown:
        out.print(f"## Time-series channels\n\n{acmod.channel_table_markdown()}\n## Accounts\n\n"
                  f"{acmod.account_table_markdown()}", markup=False, highlight=False, soft_wrap=True, end="")
        return
    chans = [{"name": n, "owner": acmod.CHANNEL_OWNER[n], **c._asdict()} for n, c in acmod.CHANNEL_DECL.items()]
    accs = [{"name": n, "owner": acmod.ACCOUNT_OWNER[n], **a._asdict()} for n, a in acmod.ACCOUNT_DECL.items()]
    if as_json:
        emit_json({"channels": chans, "accounts": accs})
        return
    for title, rows, cols in (("time-series channels (--out)", chans, ("name", "owner", "unit", "kind", "doc")),
                              ("accounts (phevsim audit)", accs, ("name", "owner", "unit", "role", "doc"))):
        t = Table(title=title)
        for col in cols:
            t.add_column(col, overflow="fold")
        for r in rows:
            t.add_row(*(str(r[c]) for c in cols))
        out.print(t)
