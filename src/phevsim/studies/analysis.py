"""Analyses of a study's table.

* ``monte_carlo``: for every output, over the samples that ran ("ok", finite value): the count, mean,
  standard deviation (n - 1), the 95 % interval of the mean (mean +- 1.96 sd / sqrt n), the
  percentiles asked (``monte_carlo.percentiles``, default 5, 50, 95) and how the estimate converges:
  the same figures over the first 10, 20, 50, 100, 200, 500, ... samples.
* ``sobol``: SALib's Sobol' analysis of the Saltelli sample (``SALib.analyze.sobol``, first and total
  order indices with their 95 % bootstrap confidence half-widths). Every sample must have run: a
  failed sample leaves a hole in the estimator's structure, and the output is reported as not analysed.
* ``morris``: SALib's Morris screening (mu, mu*, sigma and the confidence of mu*) on the unit-cube
  points of the trajectories: the elementary effects are per unit of each input's range (per unit of
  its probability, for a distribution).
* ``pareto``: the samples no other sample beats in both objectives (``pareto.objectives``, each
  minimised or maximised: ``pareto.sense``).

Each writes CSV and JSON in the study's ``_analysis/`` folder (beside the table, out of its parquet
dataset), a PNG in ``_analysis/plots/``, and a section of ``_analysis/report.html``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..reporting.atomic import write_frame, write_text
from ..reporting.jsonsafe import clean
from .spec import Study
from .storage import ok_values

CONVERGENCE_STEPS = (10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 50000, 100000)


def _stats(x: np.ndarray, percentiles) -> dict:
    n = len(x)
    if n == 0:
        return {"n": 0, "mean": None, "std": None, "ci95_low": None, "ci95_high": None,
                **{f"p{_pname(p)}": None for p in percentiles}}
    mean = float(np.mean(x))
    std = float(np.std(x, ddof=1)) if n > 1 else 0.0
    half = 1.96 * std / math.sqrt(n)
    out = {"n": n, "mean": mean, "std": std, "ci95_low": mean - half, "ci95_high": mean + half}
    for p in percentiles:
        out[f"p{_pname(p)}"] = float(np.percentile(x, p))
    return out


def _pname(p: float) -> str:
    return f"{p:g}".replace(".", "_")


def monte_carlo(table: pd.DataFrame, outputs, percentiles=(5.0, 50.0, 95.0)) -> dict:
    """{output: {n, failed, mean, std, ci95_low, ci95_high, pP..., convergence: [rows]}}; the samples
    in ``sample`` order (the order they were drawn), so the convergence is that of the design."""
    t = table.sort_values("sample")
    res = {}
    for o in outputs:
        x = ok_values(t, o)
        row = _stats(x, percentiles)
        row["failed"] = int((t["status"] != "ok").sum() + ((t["status"] == "ok") & ~np.isfinite(
            t[o].to_numpy(dtype=float))).sum())
        steps = [n for n in CONVERGENCE_STEPS if n < len(x)] + ([len(x)] if len(x) else [])
        row["convergence"] = [dict(_stats(x[:n], percentiles), n=n) for n in steps]
        res[o] = row
    return res


def _sample_ordered(table: pd.DataFrame, study: Study):
    """What SALib's estimators take: (the input names, their unit problem, the number of rows, and per
    output (name, its values in sample order, how many samples failed or gave no value))."""
    from .samplers import unit_problem
    names = study.input_paths
    t = table.sort_values("sample")
    failed = (t["status"] != "ok").to_numpy()
    per_output = []
    for o in study.outputs:
        y = t[o].to_numpy(dtype=float)
        per_output.append((o, y, int((~np.isfinite(y) | failed).sum())))
    return names, unit_problem(len(names), names), len(t), per_output


def sobol(table: pd.DataFrame, study: Study, seed: int = 0) -> dict:
    """{output: {inputs, S1, S1_conf, ST, ST_conf}} (or {error}) from the Saltelli sample."""
    from SALib.analyze import sobol as salib_sobol
    names, problem, n_rows, per_output = _sample_ordered(table, study)
    res = {}
    for o, y, bad in per_output:
        expected = (len(names) + 2) * max(1, n_rows // (len(names) + 2))
        if bad or len(y) != expected:
            res[o] = {"error": f"{bad} of {n_rows} samples failed or gave no value: the Sobol' estimators "
                               "need every sample of the Saltelli design" if bad else
                               f"{len(y)} rows is not a whole Saltelli design"}
            continue
        if float(np.var(y)) == 0.0:
            z = [0.0] * len(names)
            res[o] = {"inputs": names, "S1": z, "S1_conf": z, "ST": z, "ST_conf": z,
                      "note": "the output is the same in every sample: no input moves it"}
            continue
        si = salib_sobol.analyze(problem, y, calc_second_order=False, seed=seed)
        res[o] = {"inputs": names, "S1": [float(v) for v in si["S1"]], "S1_conf": [float(v) for v in si["S1_conf"]],
                  "ST": [float(v) for v in si["ST"]], "ST_conf": [float(v) for v in si["ST_conf"]]}
    return res


def morris(table: pd.DataFrame, study: Study, unit: np.ndarray, seed: int = 0) -> dict:
    from SALib.analyze import morris as salib_morris
    names, problem, n_rows, per_output = _sample_ordered(table, study)
    res = {}
    for o, y, bad in per_output:
        if bad:
            res[o] = {"error": f"{bad} of {n_rows} samples failed or gave no value: Morris' trajectories need "
                               "every sample"}
            continue
        si = salib_morris.analyze(problem, unit, y, num_levels=study.spec.sampling.levels, seed=seed)
        res[o] = {"inputs": names, **{k: [float(v) for v in si[k]] for k in ("mu", "mu_star", "sigma", "mu_star_conf")}}
    return res


def pareto_mask(f1: np.ndarray, f2: np.ndarray, sense=("min", "min")) -> np.ndarray:
    """True where a point is not dominated: no other point is as good in both objectives and better in
    one (each minimised, or maximised with sense "max")."""
    a = np.asarray(f1, float) * (1.0 if sense[0] == "min" else -1.0)
    b = np.asarray(f2, float) * (1.0 if sense[1] == "min" else -1.0)
    order = np.lexsort((b, a))   # by a, then b
    mask = np.zeros(len(a), bool)
    best = math.inf
    last = None
    for i in order:
        if b[i] < best:
            mask[i] = True
            best = b[i]
            last = (a[i], b[i])
        elif last is not None and (a[i], b[i]) == last:   # the same point twice: both on the front
            mask[i] = True
    return mask


def pareto(table: pd.DataFrame, study: Study) -> dict:
    p = study.spec.pareto
    o1, o2 = (study.output_name(o, "pareto") for o in p.objectives)
    t = table[(table["status"] == "ok")].copy()
    t = t[np.isfinite(t[o1].to_numpy(dtype=float)) & np.isfinite(t[o2].to_numpy(dtype=float))]
    mask = pareto_mask(t[o1].to_numpy(float), t[o2].to_numpy(float), p.sense)
    front = t[mask].sort_values(o1)
    return {"objectives": [o1, o2], "sense": list(p.sense), "n": int(len(t)),
            "front_samples": [int(s) for s in front["sample"]],
            "front": front[["sample", *study.input_paths, o1, o2]].to_dict(orient="records")}


def run_analyses(study: Study, table: pd.DataFrame, unit, out_dir) -> tuple[dict, list]:
    """Every analysis the study asks for, on its table; writes analysis.json, CSVs, plots/ and report.html
    in ``out_dir`` (the study's ``_analysis/`` folder). Returns (analyses, files written)."""
    from . import plots
    from .report import write_report
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    res: dict = {}
    files: list = []
    complete = len(table) > 0
    if "monte_carlo" in study.analyses and complete:
        res["monte_carlo"] = monte_carlo(table, study.outputs, study.spec.monte_carlo.percentiles)
        rows = [{"output": o, **{k: v for k, v in r.items() if k != "convergence"}}
                for o, r in res["monte_carlo"].items()]
        files.append(_csv(pd.DataFrame(rows), out_dir / "monte_carlo.csv"))
        conv = [{"output": o, **c} for o, r in res["monte_carlo"].items() for c in r["convergence"]]
        files.append(_csv(pd.DataFrame(conv), out_dir / "monte_carlo_convergence.csv"))
    if "sobol" in study.analyses and complete:
        res["sobol"] = sobol(table, study, study.spec.sampling.seed)
        rows = [{"output": o, "input": n, "S1": r["S1"][i], "S1_conf": r["S1_conf"][i], "ST": r["ST"][i],
                 "ST_conf": r["ST_conf"][i]} for o, r in res["sobol"].items() if "S1" in r
                for i, n in enumerate(r["inputs"])]
        files.append(_csv(pd.DataFrame(rows), out_dir / "sobol.csv"))
    if "morris" in study.analyses and complete and unit is not None:
        res["morris"] = morris(table, study, unit, study.spec.sampling.seed)
        rows = [{"output": o, "input": n, **{k: r[k][i] for k in ("mu", "mu_star", "sigma", "mu_star_conf")}}
                for o, r in res["morris"].items() if "mu" in r for i, n in enumerate(r["inputs"])]
        files.append(_csv(pd.DataFrame(rows), out_dir / "morris.csv"))
    if "pareto" in study.analyses and complete:
        res["pareto"] = pareto(table, study)
        files.append(_csv(pd.DataFrame(res["pareto"]["front"]), out_dir / "pareto_front.csv"))
    write_text(out_dir / "analysis.json", json.dumps(clean(res), indent=2) + "\n")
    files.append(out_dir / "analysis.json")
    pngs = plots.write_plots(study, table, res, out_dir / "plots")
    files.extend(pngs)
    files.append(write_report(study, table, res, pngs, out_dir))
    return res, files


def _csv(df: pd.DataFrame, path: Path) -> Path:
    return write_frame(df, path)
