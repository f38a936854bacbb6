"""Calibration on the study engine: a global fit of vehicle parameters to measured figures, with a
held-out check.

    name: fit_motor
    vehicle: thesis
    calibrate:
      parameters:                                   # section.field: {low, high}
        motor.peak_torque_nm: {low: 300, high: 400}
      fit: [accel_0_60_motor_s]                     # figures of phevsim.calibration.scoreboard.FIGURES
      held_out: [accel_0_60_hybrid_s]               # reported, never fitted
      budget: {evaluations: 40, time_s: 600}        # either or both
      popsize: 5                                    # candidates per generation per parameter
      dt_s: 0.01
      seed: 0

The objective is the root mean square of the fitted figures' % errors, (simulated - measured) /
measured x 100, computed by ``scoreboard.simulate_figures`` for the vehicle with the candidate's
values as overrides (a figure the candidate does not reach counts 1000 %). ``scipy.optimize.
differential_evolution`` searches the bounds (Latin hypercube start, no local polish, the population
of a generation evaluated together on the dask cluster: ``updating="deferred"``, ``workers`` = a map
over the cluster). The budget: ``evaluations`` caps the optimiser's evaluations (its generations are
cut to fit: popsize x parameters candidates each, at least 5); ``time_s`` stops it after the generation during
which the time ran out. The best candidate and the base vehicle are then evaluated once more, on the
cluster, for the figure table (fitted and held-out errors, before and after).

Written to the results folder, which ``pandas.read_parquet(DIR)`` reads as the evaluations (every
name but one starts with ``_``, which pyarrow's dataset discovery skips):
``evaluations.parquet`` (every candidate and its objective, rewritten atomically after every
generation), ``_vehicle.yaml`` (``base:`` the study's vehicle plus the fitted values; the CLI accepts
it as ``--vehicle DIR/_vehicle.yaml``; a shipped preset is never written) and ``_analysis/``:
``calibration.json`` and ``calibration.csv`` (the fitted values against their bounds),
``figures.csv``, ``plots/calibration.png`` (the objective) and ``report.html``. A folder that holds
results already (a calibration's or a study's, of this layout or the earlier one with
``vehicle.yaml`` and ``calibration.json`` beside the evaluations) is kept unless ``--force``, which
deletes them first.
"""
from __future__ import annotations

import json
import math
import os
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..vehicle import config as cfgmod
from ..errors import InputError, SimulationError
from ..reporting.atomic import write_frame, write_text
from .spec import Study, StudyError

MISSING_FIGURE_PCT = 1000.0   # a figure the candidate does not reach (0-60 mph never reached)


def _groups(keys) -> tuple:
    from ..calibration.scoreboard import FIGURE, GROUPS
    need = {FIGURE[k].group for k in keys}
    return tuple(g for g in GROUPS if g in need)


def evaluate_figures(payload: dict, client_version: str, values: dict) -> dict:
    """A worker task: the simulated figures of the vehicle with ``values`` as overrides."""
    from .cluster import VersionMismatch, _worker_name, _worker_version
    mine = _worker_version()
    if mine != client_version:
        raise VersionMismatch(f"worker {_worker_name()} runs phevsim {mine}, the client {client_version}")
    from ..calibration.scoreboard import simulate_figures
    t0 = time.perf_counter()
    try:
        run = simulate_figures(payload["vehicle"], {k: float(v) for k, v in values.items()}, payload["groups"],
                               dt_s=payload["dt_s"])
        figs, err = {k: run.values.get(k) for k in payload["figures"]}, None
    except (InputError, SimulationError) as e:
        figs, err = {k: None for k in payload["figures"]}, " ".join(str(e).split())
    return {"figures": figs, "error": err, "run_time_s": time.perf_counter() - t0, "worker": _worker_name()}


def pct_errors(figs: dict, keys) -> dict:
    from ..calibration.scoreboard import FIGURE
    out = {}
    for k in keys:
        v = figs.get(k)
        m = FIGURE[k].measured
        out[k] = None if v is None or not math.isfinite(v) else 100.0 * (v - m) / m
    return out


def objective(figs: dict, keys) -> float:
    """RMS of the % errors of ``keys``; a figure not reached counts MISSING_FIGURE_PCT."""
    e = pct_errors(figs, keys)
    return math.sqrt(sum((MISSING_FIGURE_PCT if x is None else x) ** 2 for x in e.values()) / len(keys))


def _nested(values: dict) -> dict:
    out: dict = {}
    for path, v in values.items():
        node = out
        parts = path.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = v
    return out


def _preset_dir() -> Path:
    return Path(str(resources.files("phevsim").joinpath(cfgmod.PRESET_DIR))).resolve()


def vehicle_yaml(study: Study, fitted: dict, out_path: Path) -> str:
    """The fitted vehicle: ``base:`` the study's vehicle (a preset name, or its path relative to the file)
    and the fitted values."""
    base = study.vehicle
    if base not in cfgmod.preset_names():
        base = os.path.relpath(Path(base).resolve(), out_path.resolve().parent)
    name = f"{Path(study.spec.vehicle).stem}_{study.spec.name}"
    head = (f"# written by `phevsim study` ({study.label}): {', '.join(fitted)} fitted to "
            f"{', '.join(study.spec.calibrate.fit)}\n")
    body = {"base": base, "name": name,
            "description": f"{study.spec.vehicle} calibrated by the study {study.spec.name}", **_nested(fitted)}
    return head + yaml.safe_dump(body, sort_keys=False)


def run_calibration(study: Study, workers=None, scheduler=None, out=None, force: bool = False, progress: bool = False,
                    console=None, processes: bool = True, client=None):
    from scipy.optimize import differential_evolution

    from ..calibration.scoreboard import FIGURE
    from ..reporting.jsonsafe import clean
    from .cluster import check_workers, open_client, version_fingerprint
    from .storage import StudyResult, default_out
    from .storage import ANALYSIS, CAL_EVALUATIONS, CAL_VEHICLE, atomic_parquet, atomic_text, clear_folder, holds_results
    c = study.spec.calibrate
    paths = list(c.parameters)
    d = len(paths)
    pop = max(5, c.popsize * d)   # differential_evolution's population: popsize x parameters, at least 5
    if c.budget.evaluations is not None and c.budget.evaluations < pop:
        raise StudyError(f"{study.label}: calibrate.budget.evaluations: {c.budget.evaluations} is less than one "
                         f"generation (popsize {c.popsize} x {d} parameters, at least 5: {pop} candidates)")
    maxiter = (c.budget.evaluations // pop - 1) if c.budget.evaluations is not None else 100000
    out_dir = Path(out) if out is not None else default_out(study)
    veh_path = out_dir / CAL_VEHICLE
    ana_dir = out_dir / ANALYSIS
    if out_dir.resolve() == _preset_dir() or _preset_dir() in out_dir.resolve().parents:
        raise StudyError(f"--out {out_dir}: the shipped presets are never rewritten; choose another folder")
    if out_dir.exists() and not out_dir.is_dir():
        raise StudyError(f"--out {out_dir}: is a file, not a folder")
    found = holds_results(out_dir)
    if found and not force:
        raise StudyError(f"--out {out_dir}: {found[0]} exists; pass --force to overwrite it, or choose another folder")
    base = cfgmod.load_vehicle_config(study.vehicle)
    base_values = {}
    for p in paths:
        node = base
        for part in p.split("."):
            node = getattr(node, part)
        base_values[p] = node
    keys = list(c.fit) + list(c.held_out)
    payload = {"vehicle": study.vehicle, "groups": _groups(keys), "dt_s": c.dt_s, "figures": keys, "params": paths}
    mine = version_fingerprint()
    if found:
        clear_folder(out_dir)   # --force: what the folder held goes, so that it reads as these evaluations
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    evals: list[dict] = []
    own = client is None
    cluster = None
    if own:
        client, cluster, n_workers = open_client(workers, scheduler, processes)
    else:
        n_workers = len(client.scheduler_info()["workers"])
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
    total = (maxiter + 1) * pop if c.budget.evaluations is not None else None
    stopped = {"reason": None}
    try:
        check_workers(client)

        def run_on_cluster(values_list):
            from .cluster import VersionMismatch
            futs = client.map(evaluate_figures, [payload] * len(values_list), [mine] * len(values_list),
                              values_list, pure=False)
            try:
                return client.gather(futs)
            except VersionMismatch as e:
                raise StudyError(f"{e}: start the workers from the same phevsim installation as the client") from None

        with Progress(TextColumn(f"calibration {study.spec.name}"), BarColumn(), MofNCompleteColumn(),
                      TextColumn("evaluations"), TimeElapsedColumn(), console=console, transient=True,
                      disable=not progress) as prog:
            task = prog.add_task("fit", total=total)

            def cluster_map(func, xs):
                """differential_evolution's map: one generation's candidates evaluated together on the
                cluster, each with the objective ``func`` is (the fit's RMS % error)."""
                xs = [np.asarray(x, float) for x in xs]
                res = run_on_cluster([dict(zip(paths, map(float, x))) for x in xs])
                objs = []
                for x, r in zip(xs, res):
                    obj = objective(r["figures"], c.fit) if r["error"] is None else math.inf
                    evals.append({"evaluation": len(evals), **dict(zip(paths, map(float, x))), "objective": obj,
                                  **{f"fig.{k}": r["figures"][k] for k in keys}, "error": r["error"],
                                  "run_time_s": r["run_time_s"], "worker": r["worker"]})
                    objs.append(obj if math.isfinite(obj) else 1e12)
                atomic_parquet(pd.DataFrame(evals), out_dir / CAL_EVALUATIONS)
                prog.update(task, advance=len(xs))
                return objs

            def stop(intermediate_result):
                if c.budget.time_s is not None and time.perf_counter() - t0 > c.budget.time_s:
                    stopped["reason"] = f"time budget ({c.budget.time_s:g} s) used"
                    return True
                return False

            de = differential_evolution(_Objective(payload, mine, list(c.fit)), [(c.parameters[p].low,
                                        c.parameters[p].high) for p in paths], maxiter=maxiter, popsize=c.popsize,
                                        init="latinhypercube", polish=False, updating="deferred",
                                        workers=cluster_map, callback=stop, rng=np.random.default_rng(c.seed))
            if stopped["reason"] is None:
                stopped["reason"] = (f"evaluation budget ({c.budget.evaluations}) used" if de.nit >= maxiter
                                     else f"converged: {de.message}")
        fitted = dict(zip(paths, map(float, de.x)))
        best, base_run = run_on_cluster([fitted, {}])
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
    err_best = pct_errors(best["figures"], keys)
    err_base = pct_errors(base_run["figures"], keys)
    fig_rows = [{"figure": k, "split": "fit" if k in c.fit else "held_out", "label": FIGURE[k].label,
                 "unit": FIGURE[k].unit, "measured": FIGURE[k].measured, "base": base_run["figures"][k],
                 "base_error_pct": err_base[k], "fitted": best["figures"][k], "fitted_error_pct": err_best[k]}
                for k in keys]
    par_rows = []
    for p in paths:
        lo, hi = c.parameters[p].low, c.parameters[p].high
        v = fitted[p]
        par_rows.append({"parameter": p, "low": lo, "high": hi, "base": base_values[p], "fitted": v,
                         "position_pct": 100.0 * (v - lo) / (hi - lo),
                         "at_bound": bool(min(v - lo, hi - v) <= 0.01 * (hi - lo))})

    def rms(split, errs):
        xs = [errs[r["figure"]] for r in fig_rows if r["split"] == split]
        if not xs:
            return None
        return math.sqrt(sum((MISSING_FIGURE_PCT if x is None else x) ** 2 for x in xs) / len(xs))
    summary = {"study": study.spec.name, "vehicle": study.spec.vehicle, "parameters": par_rows, "figures": fig_rows,
               "objective_base": rms("fit", err_base), "objective_fitted": rms("fit", err_best),
               "held_out_rms_error_pct_base": rms("held_out", err_base),
               "held_out_rms_error_pct_fitted": rms("held_out", err_best),
               "evaluations": len(evals), "budget": c.budget.model_dump(), "stopped": stopped["reason"],
               "generations": int(de.nit), "elapsed_s": time.perf_counter() - t0, "workers": n_workers,
               "vehicle_file": str(veh_path)}
    atomic_text(veh_path, vehicle_yaml(study, fitted, veh_path))
    cfgmod.load_vehicle_config(str(veh_path))   # the file the CLI will read: checked now
    ana_dir.mkdir(exist_ok=True)
    atomic_text(ana_dir / "calibration.json", json.dumps(clean(summary), indent=2) + "\n")
    write_frame(pd.DataFrame(par_rows), ana_dir / "calibration.csv")
    write_frame(pd.DataFrame(fig_rows), ana_dir / "figures.csv")
    table = pd.DataFrame(evals)
    files = [out_dir / CAL_EVALUATIONS, veh_path, ana_dir / "calibration.json", ana_dir / "calibration.csv",
             ana_dir / "figures.csv"]
    files += _calibration_report(study, summary, table, ana_dir)
    res = StudyResult(study, table, out_dir, computed=len(evals) + 2, elapsed_s=summary["elapsed_s"],
                      workers=n_workers, analyses={"calibration": summary}, files=files)
    res.failed = int(table["error"].notna().sum()) if len(table) else 0
    return res


class _Objective:
    """The fit's objective for one candidate (RMS % error of the fitted figures), evaluated where it is
    called; the study's map (``cluster_map``) evaluates a generation's candidates on the cluster with it."""

    def __init__(self, payload, version, fit):
        self.payload, self.version, self.fit = payload, version, fit

    def __call__(self, x):
        values = dict(zip(self.payload["params"], map(float, x)))
        r = evaluate_figures(self.payload, self.version, values)
        return objective(r["figures"], self.fit) if r["error"] is None else 1e12


def _calibration_report(study: Study, s: dict, table: pd.DataFrame, out_dir: Path) -> list:
    from ..reporting.report import _num
    from ..reporting.report import table as html_table
    from .plots import _plt, _save
    from .report import page
    files = []
    if len(table):
        plt = _plt()
        fig, ax = plt.subplots(figsize=(6.2, 3.8))
        obj = table["objective"].replace([np.inf], np.nan)
        ax.plot(table["evaluation"], obj, ".", color="0.6", ms=4, label="candidates")
        ax.plot(table["evaluation"], obj.cummin(), "-", color="tab:red", label="best so far")
        ax.set_xlabel("evaluation")
        ax.set_ylabel("RMS % error of the fitted figures")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"{study.spec.name}: differential evolution", fontsize=10)
        files.append(_save(fig, out_dir / "plots" / "calibration.png"))
    par = html_table(["parameter", "low", "high", "base", "fitted", "position in bounds", "at a bound"],
                     [[r["parameter"], _num(r["low"], 4), _num(r["high"], 4), _num(r["base"], 4), _num(r["fitted"], 4),
                       f"{r['position_pct']:.1f} %", "yes" if r["at_bound"] else "no"] for r in s["parameters"]])
    figs = html_table(["figure", "split", "measured", "base", "base error", "fitted", "fitted error"],
                      [[r["figure"], r["split"], _num(r["measured"], 4), _num(r["base"], 4),
                        "-" if r["base_error_pct"] is None else f"{r['base_error_pct']:+.2f} %", _num(r["fitted"], 4),
                        "-" if r["fitted_error_pct"] is None else f"{r['fitted_error_pct']:+.2f} %"]
                       for r in s["figures"]], numeric={2, 3, 4, 5, 6})
    from ..reporting.report import img
    body = (f"<h2>Calibration {study.spec.name}</h2><p class=\"meta\">vehicle <code>{s['vehicle']}</code>; "
            f"{s['evaluations']} evaluations in {s['generations']} generations, {s['elapsed_s']:.1f} s on "
            f"{s['workers']} workers; stopped: {s['stopped']}; fitted vehicle <code>_vehicle.yaml</code> in the "
            "results folder.</p>"
            f"<h3>fitted values against their bounds</h3>{par}<h3>figures (fit and held out)</h3>{figs}"
            + "".join(img(Path(f).read_bytes(), "objective") for f in files))
    path = out_dir / "report.html"
    write_text(path, page(f"phevsim calibration: {study.spec.name}", body))
    return files + [path]
