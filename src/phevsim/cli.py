"""phevsim command line: a thin layer over the Python API (see README for every command)."""
from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import List, Optional

import typer
from rich.console import Console
from rich.table import Table

from . import advancements as adv
from . import config as cfgmod
from . import cycles as cycmod
from .cli_common import (API_FLAGS, FaultOpt, JsonOpt, SetOpt, VehicleOpt, app, check_new_file,  # noqa: F401
                         cli_message, emit_json, err, fmt, guarded, out, print_warnings, vehicle_app)
from .errors import InputError
from .jsonsafe import clean
from .performance import LAUNCH_TARGET_MPH, LAUNCH_TARGET_RANGE_MPH
from .report import EEC_ROWS, PERF_ROWS, SUMMARY_ROWS  # noqa: F401  (the rows of the tables below)
from .simulate import load_vehicle, simulate
from .units import m_to_km, mps_to_mph


def write_timeseries(df, path: Path):
    """The time series as CSV or Parquet, written atomically (phevsim.atomic)."""
    from .atomic import write_frame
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
        from .plotting import plot_run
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


def _version(value: bool):
    if value:
        from . import __version__
        sys.stdout.write(f"phevsim {__version__}\n")
        raise typer.Exit(0)


@app.callback()
def _main_options(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                               help="print the version and exit")):
    """phevsim: forward-looking PHEV simulator (PTTR reference vehicle)."""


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
        from .atomic import write_text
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
    from . import accounts as acmod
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
    from .performance import MODES, run_performance
    if mode not in MODES:
        raise InputError(f"--mode {mode!r}: choose {', '.join(MODES)}")
    check_new_file(plot, force, "--plot")
    overrides = list(set_ or [])
    if traction:
        overrides.append("traction.enabled=true")
    figs, res = run_performance(vehicle, mode, overrides, dt_s=dt, launch_target_mph=launch_target)
    if plot is not None:
        from .plotting import plot_performance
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

    from .eec import eec_metrics, eec_vehicle
    from .metrics import UTILITY_FACTORS, energy_factors
    from .simulate import Fault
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
        from .plotting import plot_eec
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
    from .eec import four_cycle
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


@app.command()
@guarded
def calibrate(what: str = typer.Argument(..., help="pttr | table | performance | eec | driver | energy"),
              vehicle: Optional[str] = typer.Option(None, "--vehicle", "-v",
                                                    help="performance, eec, energy: preset or YAML file (default "
                                                         "thesis, whose calibrations these are); pttr, table: pttr"),
              as_json: bool = JsonOpt):
    """Re-run a calibration against the measured figures and print the tuned values and residuals.

    pttr: every tuning of the complete model (the motor's losses, the launch, the event's CD energy), the values
    found beside the preset's; table: the tuned-parameter table docs/calibration.md carries (Markdown);
    performance, eec, driver, energy: the reference model's (thesis's) calibrations."""
    from . import calibration
    if what == "driver" and vehicle is not None:
        raise InputError("calibrate driver --vehicle: the pedal map is tuned on the original preset (the "
                         "reference's 7.6 % trace miss); --vehicle does not apply")
    if what in ("pttr", "table"):
        if vehicle not in (None, "pttr"):
            raise InputError(f"calibrate {what} --vehicle {vehicle}: the complete model's calibration is the pttr "
                             "preset's; for a vehicle of your own, `phevsim study` calibrates on the same engine")
        if what == "table":
            if as_json:
                emit_json({"rows": calibration.tuned_parameter_rows("pttr")})
            else:
                sys.stdout.write(calibration.tuned_parameter_table("pttr"))
            return
        result = calibration.calibrate_complete("pttr")
    else:
        vehicle = vehicle or "thesis"
        if what == "performance":
            result = calibration.calibrate_performance(vehicle)
        elif what == "eec":
            result = calibration.calibrate_eec(vehicle)
        elif what == "driver":
            result = calibration.calibrate_pedal_map()
        elif what == "energy":
            result = calibration.energy_gap(vehicle)
        else:
            raise InputError(f"calibrate {what!r}: choose pttr, table, performance, eec, driver or energy")
    if as_json:
        emit_json(result)
    else:
        out.print_json(json.dumps(clean(result)))


# the presets' columns in docs/parameters.md: the default vehicle, the reference model, then the others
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
    from .schema import field_catalogue, parameter_tables, range_text, value_text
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


@app.command()
@guarded
def study(path: Path = typer.Argument(..., help="the study file (YAML; docs/studies.md)"),
          samples: Optional[int] = typer.Option(None, "--samples", help="samples to draw (replaces sampling.samples)"),
          workers: Optional[int] = typer.Option(None, "--workers", help="LocalCluster worker processes (default: the cores)"),
          scheduler: Optional[str] = typer.Option(None, "--scheduler", help="an existing dask scheduler, tcp://HOST:PORT"),
          out_dir: Optional[Path] = typer.Option(None, "--out", help="results folder (default results/NAME)"),
          resume: bool = typer.Option(False, "--resume", help="continue the study the --out folder holds"),
          force: bool = typer.Option(False, "--force", help="start again in a folder that holds results"),
          as_json: bool = JsonOpt):
    """Design study on dask.distributed: sweep, Monte Carlo, Sobol/Morris sensitivity, Pareto, calibration."""
    from .studies import cli as study_cli
    study_cli.run(path, samples, workers, scheduler, out_dir, resume, force, as_json, out, err, emit_json)


@vehicle_app.command("advancements")
@guarded
def vehicle_advancements(as_json: bool = JsonOpt):
    """List the named advancements (switches), their tier and the parameters each governs (without -> with)."""
    list_advancements(as_json)


@app.command()
@guarded
def gui(host: str = typer.Option("127.0.0.1", "--host", help="address to listen on (default: this machine only)"),
        port: int = typer.Option(8050, "--port", help="port to listen on (0: any free port)"),
        workers: int = typer.Option(2, "--workers", help="simulation worker processes")):
    """Start the browser GUI: a local web application (prints its address; Ctrl+C stops it)."""
    from .gui import serve
    if not 0 <= port <= 65535:
        raise InputError(f"--port {port}: must be between 0 and 65535")
    if workers < 1:
        raise InputError(f"--workers {workers}: at least 1")
    serve(host=host, port=port, workers=workers)


def main():
    try:
        rc = app(standalone_mode=False)
    except typer.TyperException as e:   # the parser's errors (bad option or value): one line, exit 2
        msg = e.format_message() if hasattr(e, "format_message") else str(e)
        if type(e).__name__ == "NoArgsIsHelpError":   # `phevsim` alone: the help, as before
            print(msg, file=sys.stderr)
        else:
            print(f"phevsim: error: {' '.join(msg.split())}", file=sys.stderr)
        sys.exit(getattr(e, "exit_code", 2))
    except (KeyboardInterrupt, typer.Abort):
        err.print("phevsim: interrupted")
        sys.exit(130)
    sys.exit(rc if isinstance(rc, int) else 0)


if __name__ == "__main__":
    main()


# the commands of the validation workflow and of compare live in their own modules and register on `app`
from . import cli_validation  # noqa: E402,F401
from . import cli_compare  # noqa: E402,F401
