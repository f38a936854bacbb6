"""CLI commands of the validation workflow, registered on the command line's app:

* ``phevsim validate``: the calibration set's scoreboard (docs/spec.md), or (``--data``) the comparison with a measured log;
* ``phevsim advancements``: the advancement study (error reduced? yes/no/na per advancement/metric).

Their options for a measured log (``--data``, ``--map``, ...) are shared with ``phevsim report`` (``cli.report``).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import List, Optional

import typer
from rich.table import Table

from .common import JsonOpt, SetOpt, VehicleOpt, app, emit_json, err, fmt, guarded, out, print_warnings
from ..errors import InputError

SHORT = {"accel_0_60_hybrid_s": "0-60 hyb", "accel_0_60_motor_s": "0-60 mot", "motor_speed_at_60_mph_rpm": "rpm@60",
         "cd_range_km": "CD km", "cd_range_mi": "CD mi", "cd_cs_switch_time_s": "CD>CS s",
         "cd_battery_energy_kwh": "CD kWh", "cd_battery_wh_per_mi": "Wh/mi", "soc_used_period_1_pct": "SOC p1",
         "soc_used_period_2_pct": "SOC p2", "distance_mi": "dist mi", "accessory_load_w": "acc W",
         "charger_efficiency_pct": "chg eff"}

DataOpt = typer.Option(None, "--data", help="measured log (CSV, CAN .blf/.asc/.log, MDF, NMEA) to compare with; "
                       "'synthetic': the shipped synthetic log")
MapOpt = typer.Option(None, "--map", help="channel-map YAML of the log (docs/validation.md)")
CycleOpt = typer.Option(None, "--cycle", "-c", help="cycle the log drove (default: the E&EC event, eec)")
SegmentsOpt = typer.Option(None, "--segments",
                           help="alignment: auto (the default: per segment if the cycle has segments), eec|cycle (per segment), "
                                "none (one global offset)")
FilterOpt = typer.Option(None, "--filter", help="filter the measured data, e.g. moving_average:21, rolling_mean:200s")
OffsetOpt = typer.Option(None, "--offset", help="hand-set global offset t_measured - t_simulated, in s")


def _eec_progress():
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
    return Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f} %"),
                    TimeRemainingColumn(), console=err, transient=True,
                  disable=not err.is_terminal)


def _parse_segment_offsets(items) -> dict | None:
    if not items:
        return None
    outd = {}
    for it in items:
        if "=" not in it:
            raise InputError(f"--segment-offset {it!r}: expected NAME=SECONDS (or INDEX=SECONDS)")
        k, v = it.split("=", 1)
        k = k.strip()
        try:
            val = float(v)
        except ValueError:
            raise InputError(f"--segment-offset {it!r}: {v!r} is not a number of seconds") from None
        if not math.isfinite(val):
            raise InputError(f"--segment-offset {it!r}: {v.strip()!r} is not a finite number of seconds")
        outd[int(k) if k.isdigit() else k] = val
    return outd


def _check_offset(offset: Optional[float]):
    if offset is not None and not math.isfinite(offset):
        raise InputError(f"--offset {offset:g}: not a finite number of seconds")


def _console(need: int):
    """The output console, at least ``need`` columns wide when stdout is not a terminal (a pipe, a
    file), so that wide tables are not squeezed to rich's default 80 columns."""
    import sys

    from rich.console import Console
    return out if out.is_terminal or out.width >= need else Console(file=sys.stdout, width=need)


def print_scoreboard(rows, title: str, beside: dict | None = None):
    """The scoreboard of a vehicle; ``beside``: {preset: its rows}, printed as its simulated value and % error
    beside the vehicle's."""
    from ..calibration.scoreboard import fmt_error, fmt_pct, fmt_value
    beside = beside or {}
    t = Table(title=title)
    for c in ("figure", "unit", "measured", "simulated", "error", "% error"):
        t.add_column(c, justify="left" if c in ("figure", "unit") else "right", no_wrap=c == "figure")
    for name in beside:
        t.add_column(name, justify="right")
        t.add_column("% err", justify="right")

    def pct_cell(r):
        a = r["abs_error_pct"]
        style = None if a is None else ("green" if a <= 5 else "red" if a > 10 else "yellow")
        pct = fmt_pct(r["error_pct"])
        return f"[{style}]{pct}[/{style}]" if style else pct
    for i, r in enumerate(rows):
        cells = []
        for name, other in beside.items():
            o = other[i]
            cells += [fmt_value(o["simulated"]), pct_cell(o)]
        t.add_row(r["label"], r["unit"] or "", fmt_value(r["measured"]), fmt_value(r["simulated"]), fmt_error(r),
                  pct_cell(r), *cells)
    _console(100 + 18 * len(beside)).print(t)


def print_log_comparison(cmp):
    con = _console(150)
    d = cmp.alignment_dict()
    t = Table(title=f"alignment of {cmp.source.get('file', 'the log')} (offset = t_measured - t_simulated)")
    for c in ("segment", "start [s]", "end [s]", "offset [s]", "r", "method", "note"):
        t.add_column(c, justify="right" if c in ("start [s]", "end [s]", "offset [s]", "r") else "left")
    g = d["global"]
    t.add_row("global", "", "", fmt(g["offset_s"]), fmt(g["correlation"], 4), g["method"], "")
    for s in d["segments"]:
        t.add_row(s["name"], fmt(s["start_s"], 0), fmt(s["end_s"], 0), fmt(s["offset_s"]), fmt(s["correlation"], 4),
                  s["method"], s.get("note") or "")
    con.print(t)
    t = Table(title=f"{cmp.result.vehicle.name} on {cmp.cycle} against the log (error = simulated - measured)"
              + (f", measured filtered {cmp.filter}" if cmp.filter else ""))
    for c in ("signal", "n", "error min", "error max", "mean error", "MAE", "RMSE", "MAPE %", "R2", "integral err %",
              "trace miss %"):
        t.add_column(c, justify="left" if c == "signal" else "right", no_wrap=c == "signal")
    for k, c in cmp.signals.items():
        x = c.as_dict()
        t.add_row(k, str(x["n_samples"]), fmt(x["error_min"]), fmt(x["error_max"]), fmt(x["mean_error"]),
                  fmt(x["mae"]), fmt(x["rmse"]), fmt(x["mape_pct"], 2), fmt(x["r2"], 4),
                  fmt(x["integral_error_pct"], 2), fmt(x["trace_miss_pct"], 2))
    con.print(t)
    if cmp.segments:
        t = Table(title="per segment (speed)")
        cols = ["segment", "offset [s]", "method", "MAE [m/s]", "R2", "trace miss %"]
        soc = any("soc_used_meas_pct" in r for r in cmp.segments)
        if soc:
            cols += ["SOC used sim", "SOC used meas"]
        for c in cols:
            t.add_column(c, justify="left" if c in ("segment", "method") else "right")
        for r in cmp.segments:
            row = [r["segment"], fmt(r["offset_s"]), r["method"], fmt(r["speed_mae_mps"]), fmt(r["speed_r2"], 4),
                   fmt(r["trace_miss_pct"], 2)]
            if soc:
                row += [fmt(r.get("soc_used_sim_pct"), 2), fmt(r.get("soc_used_meas_pct"), 2)]
            t.add_row(*row)
        con.print(t)


@app.command()
@guarded
def validate(vehicle: str = VehicleOpt, set_: Optional[List[str]] = SetOpt,
             data: Optional[Path] = DataOpt, map_: Optional[Path] = MapOpt, cycle: Optional[str] = CycleOpt,
             segments: Optional[str] = SegmentsOpt, filter_: Optional[str] = FilterOpt, offset: Optional[float] = OffsetOpt,
             segment_offset: Optional[List[str]] = typer.Option(
                 None, "--segment-offset", help="hand-set a segment's offset: NAME=SECONDS (repeatable)"),
             signals: Optional[str] = typer.Option(None, "--signals", help="compare only these columns (a,b,c)"),
             soc0: Optional[float] = typer.Option(None, "--soc0", help="initial SOC of the simulated --cycle run"),
             dt: float = typer.Option(0.01, "--dt", help="simulation time step, in s"),
             beside: str = typer.Option("pttr,thesis,original", "--beside",
                                        help="presets whose scoreboard is shown beside the vehicle's (a,b; '' none)"),
             as_json: bool = JsonOpt):
    """Scoreboard of every measured figure of the calibration set (measured, simulated, error), with the
    presets of --beside alongside; with --data, the comparison of a measured log with the simulated cycle
    (alignment offsets, per-signal metrics)."""
    if data is None:
        given = [n for n, v in (("--map", map_), ("--cycle", cycle), ("--filter", filter_), ("--offset", offset),
                                ("--segment-offset", segment_offset or None), ("--signals", signals),
                                ("--soc0", soc0), ("--segments", segments))
                 if v is not None]
        if given:
            raise InputError(f"{given[0]}: only with a measured log (--data FILE)")
        from ..vehicle.config import preset_names
        from ..calibration.scoreboard import run_scoreboard
        names = [b.strip() for b in (beside or "").split(",") if b.strip()]
        bad = [b for b in names if b not in preset_names()]
        if bad:
            raise InputError(f"--beside {bad[0]!r}: no such preset (choose from {', '.join(preset_names())})")
        if as_json:
            rows, run = run_scoreboard(vehicle, set_, dt_s=dt)
        else:
            with _eec_progress() as prog:
                task = prog.add_task(f"E&EC {vehicle}", total=1.0)
                rows, run = run_scoreboard(vehicle, set_, dt_s=dt,
                                           eec_progress=lambda d, n: prog.update(task, completed=d / n))
        others = {b: run_scoreboard(b, dt_s=dt)[0] for b in names if b != run.vehicle or set_}
        from ..calibration.scoreboard import dyno_check
        dyno = dyno_check(vehicle, run.overrides)
        if as_json:
            emit_json({"scoreboard": rows, "vehicle": run.vehicle, "overrides": run.overrides,
                       "motor_dyno": dyno, "elapsed_s": run.elapsed_s,
                       "beside": {b: {"scoreboard": r, "motor_dyno": dyno_check(b)} for b, r in others.items()}})
            return
        print_scoreboard(rows, f"calibration-set scoreboard: {run.vehicle}"
                         + (f" (beside: {', '.join(others)})" if others else ""), others)
        out.print("error = simulated - measured (SOC used: points); % error = (sim - meas) / meas x 100")
        if dyno is not None:
            lo, hi = dyno["measured_range"]
            out.print(f"motor dyno (calibration set): combined motor + inverter efficiency at 1000/2000 rpm, 10-70 N m: "
                      f"simulated {100 * dyno['min']:.1f}-{100 * dyno['max']:.1f} %, measured {100 * lo:.0f}-"
                      f"{100 * hi:.0f} % ({dyno['inside']} of {dyno['n_points']} points inside; docs/calibration.md)")
        return
    _check_offset(offset)
    if str(data) == "synthetic" and not data.exists():   # the shipped synthetic log (validation.synthetic)
        from ..validation import synthetic
        data, shipped_map = synthetic.shipped()
        map_ = map_ or shipped_map
        cycle = cycle or synthetic.CYCLE
        if not as_json:
            out.print(f"the shipped SYNTHETIC log {data.name} (a phevsim run seen by an imaginary logger, not a "
                      f"measurement) against the {cycle}", markup=False)
    from ..calibration.scoreboard import compare_log
    sig = [s.strip() for s in signals.split(",") if s.strip()] if signals else None
    try:
        cmp = compare_log(vehicle, set_, data, map_, cycle=cycle, segments=segments or "auto", filter=filter_,
                          offset_s=offset, segment_offsets=_parse_segment_offsets(segment_offset), signals=sig,
                          soc0=soc0, dt_s=dt)
    except InputError as e:   # the hand-set offset is the user's --offset: name the option
        if offset is not None and str(e).startswith("align: offset "):
            raise InputError("--offset " + str(e)[len("align: offset "):]) from None
        raise
    if as_json:
        emit_json(cmp.as_dict())
    else:
        print_log_comparison(cmp)
        print_warnings(cmp.warnings)
    if not cmp.meaningful:
        import sys
        sys.stderr.write("phevsim: the comparison is not meaningful (see its warnings); exit 3\n")
        raise typer.Exit(3)


def _cell(c: dict) -> str:
    r = c["reduced"]
    if r == "yes":
        return "[green]yes[/green]"
    if r == "no":
        return "[red]no[/red]"
    return "[dim]na[/dim]"


def print_study(study):
    t = Table(title="advancement study: did the advancement reduce the |error| against the measured figure?")
    t.add_column("advancement", no_wrap=True)
    t.add_column("where", no_wrap=True)
    for m in study.metrics:
        t.add_column(SHORT.get(m, m), justify="center")
    t.add_column("yes/no", justify="right", no_wrap=True)
    for r in study.rows():
        t.add_row(r["advancement"], ("on " if r["direction"] == "apply" else "off ") + r["on"],
                  *[_cell(r["metrics"][m]) for m in study.metrics], f"{r['yes']}/{r['no']}")
    tot = study.totals()
    t.add_section()
    for p in tot:
        e = tot[p]["error_pct"]
        mean = tot[p]["mean_abs_error_pct"]
        t.add_row(f"[bold]{p}[/bold]", "% error", *[f"{e[m]:+.1f}" if e[m] is not None else "n/r"
                                                    for m in study.metrics],
                  f"|e| {mean:.1f}" if mean is not None else "-")
    # one row per advancement and direction, wider than 80 columns: piped output gets the width it needs
    need = 46 + sum(max(len(SHORT.get(m, m)), 6) + 3 for m in study.metrics) + 12
    con = _console(need)
    con.print(t)
    con.print("metrics: " + ", ".join(f"{SHORT.get(m, m)} = {m}" for m in study.metrics))
    con.print(f"yes/no: |% error| with the advancement below/above the one without (on P: P + it vs P, P the "
              f"preset without its tier, original or thesis; off P: P vs P - it, P the preset with it, thesis or "
              f"pttr); na: the figure moved by <= {study.tol_pct} % of "
              f"the measured value; n/r: not reached. The change of |% error| per cell is in --out / --json. "
              f"{len(study.values)} runs on {study.workers} worker(s) in {study.elapsed_s:.1f} s.")


@app.command("advancements")
@guarded
def advancements_cmd(out_file: Optional[Path] = typer.Option(None, "--out", help="write the matrix as CSV"),
                     workers: Optional[int] = typer.Option(None, "--workers", help="processes (default: the cores)"),
                     metrics: str = typer.Option("all", "--metrics", help="performance | eec | all"),
                     only: Optional[str] = typer.Option(None, "--only", help="advancements to study: NAME,NAME"),
                     tol: float = typer.Option(0.1, "--tol", help="na below this change of % error (points)"),
                     force: bool = typer.Option(False, "--force", help="overwrite an existing --out file"),
                     as_json: bool = JsonOpt):
    """Advancement study: each advancement applied alone on original and removed alone from thesis;
    per figure, did it reduce the |error| against the measured value (yes/no/na)?"""
    from ..calibration.advancement_study import parse_only, run_study
    from ..calibration.scoreboard import groups_for
    if out_file is not None:
        if out_file.suffix.lower() != ".csv":
            raise InputError(f"--out {out_file}: write a .csv file")
        if out_file.exists() and not force:
            raise InputError(f"--out {out_file}: the file exists; pass --force to overwrite it")
    parse_only(only)
    groups_for(metrics)
    if as_json:
        study = run_study(only, metrics, workers, tol)
    else:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
        with Progress(TextColumn("advancement study"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[last]}"),
                      TimeElapsedColumn(), console=err, transient=True,
                  disable=not err.is_terminal) as prog:
            task = prog.add_task("study", total=None, last="")
            study = run_study(only, metrics, workers, tol,
                              progress=lambda d, n, tid: prog.update(task, completed=d, total=n, last=tid or ""))
    if out_file is not None:
        study.write_csv(out_file)
    if as_json:
        d = study.as_dict()
        d["csv"] = str(out_file) if out_file else None
        emit_json(d)
        return
    print_study(study)
    if out_file is not None:
        out.print(f"wrote {out_file}")
