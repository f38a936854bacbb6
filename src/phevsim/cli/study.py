"""The study command: runs a design study and prints its counts and each analysis as tables (or one JSON
object)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from .common import JsonOpt, app, emit_json, err, guarded, out


SMALL_TABLE_ROWS = 20   # a study this small prints its samples


def _f(x, nd=4) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    if isinstance(x, float):
        return f"{x:.{nd}g}"
    return str(x)


def run_study_command(path, samples, workers, scheduler, out_dir, resume, force, as_json):
    from ..studies.runner import run_study
    res = run_study(path, samples=samples, workers=workers, scheduler=scheduler, out=out_dir, resume=resume,
                    force=force, progress=err.is_terminal and not as_json, console=err)
    d = res.as_dict()
    if as_json:
        emit_json(d)
        return
    if "calibration" in res.analyses:
        print_calibration(res.analyses["calibration"], out)
        out.print(f"wrote {res.out_dir}: _vehicle.yaml, evaluations.parquet (pandas.read_parquet reads the folder "
                  "as the evaluations); _analysis/ (report.html, calibration.json, calibration.csv, figures.csv, plots/)")
        return
    rate = (f" ({d['compute_s']:.1f} s running samples, {d['samples_per_s']:.1f} samples/s)"
            if d["samples_per_s"] else "")
    out.print(f"study {d['study']}: {d['samples']} samples ({d['computed']} run now on {d['workers']} workers, "
              f"{d['reused']} already finished), {d['failed']} failed; {d['elapsed_s']:.1f} s{rate}")
    a = res.analyses
    if len(res.table) <= SMALL_TABLE_ROWS:
        t = Table(title="samples")
        cols = ["sample", *res.study.input_paths, *res.study.outputs, "status"]
        for c in cols:
            t.add_column(c, justify="left" if c == "status" else "right")
        for _, row in res.table.iterrows():
            t.add_row(*[_f(row[c]) if c != "status" else (row[c] if row[c] == "ok" else f"failed: {row['error']}")
                        for c in cols])
        out.print(t)
    if "monte_carlo" in a:
        t = Table(title="Monte Carlo")
        first = next(iter(a["monte_carlo"].values()))
        pk = [k for k in first if k.startswith("p") and k[1:2].isdigit()]
        for c in ("output", "n", "mean", "std", "95 % of the mean", *[f"p{k[1:].replace('_', '.')}" for k in pk]):
            t.add_column(c, justify="left" if c == "output" else "right")
        for o, r in a["monte_carlo"].items():
            t.add_row(o, str(r["n"]), _f(r["mean"]), _f(r["std"]), f"{_f(r['ci95_low'])} - {_f(r['ci95_high'])}",
                      *[_f(r[k]) for k in pk])
        out.print(t)
    if "sobol" in a:
        t = Table(title="Sobol' indices (± 95 % confidence)")
        for c in ("output", "input", "S1", "ST"):
            t.add_column(c, justify="left" if c in ("output", "input") else "right")
        for o, r in a["sobol"].items():
            if "error" in r:
                t.add_row(o, "-", "not analysed", r["error"])
                continue
            for i, n in enumerate(r["inputs"]):
                t.add_row(o, n, f"{r['S1'][i]:.3f} ± {r['S1_conf'][i]:.3f}", f"{r['ST'][i]:.3f} ± {r['ST_conf'][i]:.3f}")
        out.print(t)
    if "morris" in a:
        t = Table(title="Morris screening")
        for c in ("output", "input", "mu*", "sigma"):
            t.add_column(c, justify="left" if c in ("output", "input") else "right")
        for o, r in a["morris"].items():
            if "error" in r:
                t.add_row(o, "-", "not analysed", r["error"])
                continue
            for i, n in enumerate(r["inputs"]):
                t.add_row(o, n, f"{_f(r['mu_star'][i])} ± {_f(r['mu_star_conf'][i])}", _f(r["sigma"][i]))
        out.print(t)
    if "pareto" in a:
        p = a["pareto"]
        out.print(f"Pareto front of {p['objectives'][0]} ({p['sense'][0]}) and {p['objectives'][1]} "
                  f"({p['sense'][1]}): {len(p['front'])} of {p['n']} samples (_analysis/pareto_front.csv)")
    out.print(f"wrote {res.out_dir}: results.parquet (pandas.read_parquet reads the folder as the table); "
              "the analyses in _analysis/ (report.html, analysis.json, CSVs, plots/)")


def print_calibration(s: dict, out):
    t = Table(title=f"calibration {s['study']}: fitted values against their bounds")
    for c in ("parameter", "low", "high", "base", "fitted", "in bounds", "at a bound"):
        t.add_column(c, justify="left" if c == "parameter" else "right")
    for r in s["parameters"]:
        t.add_row(r["parameter"], _f(r["low"]), _f(r["high"]), _f(r["base"]), _f(r["fitted"], 6),
                  f"{r['position_pct']:.1f} %", "yes" if r["at_bound"] else "no")
    out.print(t)
    t = Table(title="figures (fit and held out): % error = (simulated - measured) / measured x 100")
    for c in ("figure", "split", "measured", "base", "base error", "fitted", "fitted error"):
        t.add_column(c, justify="left" if c in ("figure", "split") else "right")
    for r in s["figures"]:
        pct = lambda x: "-" if x is None else f"{x:+.2f} %"  # noqa: E731
        t.add_row(r["figure"], r["split"], _f(r["measured"]), _f(r["base"]), pct(r["base_error_pct"]),
                  _f(r["fitted"]), pct(r["fitted_error_pct"]))
    out.print(t)
    out.print(f"{s['evaluations']} evaluations, {s['generations']} generations, {s['elapsed_s']:.1f} s on "
              f"{s['workers']} workers; stopped: {s['stopped']}")


# the command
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
    run_study_command(path, samples, workers, scheduler, out_dir, resume, force, as_json)
