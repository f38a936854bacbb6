"""The advancement study (docs/spec.md, 3): what each model advancement did to the error against
the measured figures.

For every named advancement (``phevsim.vehicle.advancements.ADVANCEMENTS``) two pairs of runs are compared,
on the two presets of its tier (reference: ``original`` and ``thesis``; complete model: ``thesis``
and ``pttr``):

* ``apply``  -- on the preset without the tier (``original``, or ``thesis``): ``original + NAME``
  ({"advancements.NAME": True} on the preset) against ``original``;
* ``remove`` -- on the preset with the tier (``thesis``, or ``pttr``): ``thesis`` against
  ``thesis - NAME`` ({"advancements.NAME": False}).

In both, *with* is the run that has the advancement and *without* the one that does not. For each
measured figure (``phevsim.calibration.scoreboard.FIGURES``, the selected groups) the % error
e = (sim - measured) / measured * 100 of both runs gives

    delta_abs_error_pct = |e_with| - |e_without|          (negative: the advancement reduced it)
    reduced = "na"  if |e_with - e_without| <= tol_pct   (the figure did not move; default 0.1 %
                                                          of the measured value)
              "yes" if |e_with| < |e_without|, else "no"

A figure a run does not reach (0-60 mph not reached) counts as an infinite |error|: reaching it is a
"yes", losing it a "no", neither an "na". The totals are the two presets' own errors, from the same
function as ``phevsim validate`` (``scoreboard.simulate_figures``), so they equal its scoreboard.

Runs are independent: they go to a ``concurrent.futures.ProcessPoolExecutor`` (spawned workers;
each loads the compiled kernel from numba's on-disk cache once) with a rich progress bar.
"""
from __future__ import annotations

import csv
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from ..vehicle import advancements as adv
from ..errors import InputError
from .scoreboard import FIGURE, figure_keys, groups_for, scoreboard_frame, simulate_figures

DIRECTIONS = {"apply": True, "remove": False}
PRESETS = ("original", "thesis", "pttr")


def direction_base(name: str, direction: str) -> str:
    """The preset a variant of advancement ``name`` starts from: its tier's preset without the tier
    (apply) or with it (remove)."""
    without, with_, _ = adv.TIERS[adv.ADVANCEMENTS[name].tier]
    return without if direction == "apply" else with_


def direction_label(name: str, direction: str) -> str:
    return f"on {direction_base(name, direction)}" if direction == "apply" else f"off {direction_base(name, direction)}"
DEFAULT_TOL_PCT = 0.1


def parse_only(text) -> list[str]:
    """Advancement names from "a,b" (or a list); every one must exist."""
    if text is None:
        return adv.names()
    items = text if isinstance(text, (list, tuple)) else str(text).split(",")
    names = [s.strip() for s in items if s and s.strip()]
    if not names:
        raise InputError("--only: give at least one advancement name")
    bad = [n for n in names if n not in adv.ADVANCEMENTS]
    if bad:
        raise InputError(f"--only {bad[0]!r}: no such advancement (see `phevsim vehicle advancements`)")
    return list(dict.fromkeys(names))


def tasks(names, groups) -> list[tuple]:
    """(task id, vehicle, overrides, groups) of every run: the presets, then each advancement applied to
    its tier's preset without it and removed from the one with it."""
    tiers = {adv.ADVANCEMENTS[n].tier for n in names}
    presets = [p for p in PRESETS if any(p in adv.TIERS[t][:2] for t in tiers)] if names else list(PRESETS[:2])
    out = [(p, p, {}, groups) for p in presets]
    for n in names:
        for d, on in DIRECTIONS.items():
            out.append((f"{d}:{n}", direction_base(n, d), {f"advancements.{n}": on}, groups))
    return out


def _run_task(task):
    """Worker: the simulated figures of one run. Top level, so that it pickles to a worker."""
    tid, vehicle, overrides, groups = task
    t0 = time.perf_counter()
    run = simulate_figures(vehicle, overrides, groups)
    return tid, run.values, time.perf_counter() - t0


def classify(err_with, err_without, tol_pct: float = DEFAULT_TOL_PCT) -> tuple[str, float]:
    """("yes"|"no"|"na", |e_with| - |e_without|) for two % errors (None/NaN: figure not reached)."""
    def bad(e):
        return e is None or not math.isfinite(e)
    if bad(err_with) and bad(err_without):
        return "na", float("nan")
    if bad(err_with):
        return "no", math.inf
    if bad(err_without):
        return "yes", -math.inf
    delta = abs(err_with) - abs(err_without)
    if abs(err_with - err_without) <= tol_pct:
        return "na", delta
    return ("yes" if delta < 0 else "no"), delta


@dataclass
class Study:
    """Result of :func:`run_study`. ``errors``: {task id: {metric: % error}} (task ids "original",
    "thesis", "apply:NAME", "remove:NAME"); ``values``: the simulated figures of each run;
    ``rows``: one per advancement and direction (see :meth:`rows`)."""
    metrics: list
    names: list
    values: dict
    errors: dict
    tol_pct: float
    workers: int
    elapsed_s: float
    run_s: dict = field(default_factory=dict)

    def cell(self, name: str, direction: str, metric: str) -> dict:
        base = direction_base(name, direction)
        with_id, without_id = ((f"apply:{name}", base) if direction == "apply" else (base, f"remove:{name}"))
        ew, eo = self.errors[with_id][metric], self.errors[without_id][metric]
        red, delta = classify(ew, eo, self.tol_pct)
        return {"reduced": red, "delta_abs_error_pct": delta, "error_pct_with": ew, "error_pct_without": eo,
                "simulated": self.values[f"apply:{name}" if direction == "apply" else f"remove:{name}"][metric]}

    def rows(self) -> list[dict]:
        """[{advancement, direction, run, metrics: {metric: cell}, yes, no, na}]; ``run``: the
        variant's own simulated values (original + NAME, or thesis - NAME)."""
        out = []
        for n in self.names:
            for d in DIRECTIONS:
                cells = {m: self.cell(n, d, m) for m in self.metrics}
                counts = {k: sum(1 for c in cells.values() if c["reduced"] == k) for k in ("yes", "no", "na")}
                out.append({"advancement": n, "title": adv.ADVANCEMENTS[n].title, "direction": d,
                            "tier": adv.ADVANCEMENTS[n].tier, "on": direction_base(n, d),
                            "metrics": cells, **counts})
        return out

    def totals(self) -> dict:
        """{preset: {"error_pct": {metric: e}, "simulated": {...}, "mean_abs_error_pct"}} of the presets run
        (original, thesis and, with a complete-model advancement, pttr)."""
        out = {}
        for p in (x for x in PRESETS if x in self.errors):
            e = self.errors[p]
            fin = [abs(x) for x in e.values() if x is not None and math.isfinite(x)]
            out[p] = {"error_pct": dict(e), "simulated": dict(self.values[p]),
                      "mean_abs_error_pct": sum(fin) / len(fin) if fin else None,
                      "unreached": [m for m, x in e.items() if x is None or not math.isfinite(x)]}
        return out

    def as_dict(self) -> dict:
        return {"metrics": [{"metric": m, "label": FIGURE[m].label, "unit": FIGURE[m].unit,
                             "measured": FIGURE[m].measured} for m in self.metrics],
                "tolerance_pct": self.tol_pct, "totals": self.totals(), "rows": self.rows(),
                "workers": self.workers, "elapsed_s": self.elapsed_s, "runs": len(self.values)}

    def csv_rows(self) -> tuple[list[str], list[dict]]:
        """The matrix as CSV: one row per advancement and direction, then the totals rows
        (advancement the preset, direction "total"). Per metric: ``M:reduced``
        (yes/no/na), ``M:delta_abs_error_pct`` and ``M:error_pct`` (the variant's own % error;
        for a totals row the preset's)."""
        header = ["advancement", "direction"]
        for m in self.metrics:
            header += [f"{m}:reduced", f"{m}:delta_abs_error_pct", f"{m}:error_pct"]
        header += ["yes", "no", "na", "mean_abs_error_pct"]
        rows = []
        for r in self.rows():
            d = {"advancement": r["advancement"], "direction": r["direction"], "yes": r["yes"], "no": r["no"],
                 "na": r["na"]}
            vid = f"apply:{r['advancement']}" if r["direction"] == "apply" else f"remove:{r['advancement']}"
            for m, c in r["metrics"].items():
                d[f"{m}:reduced"] = c["reduced"]
                d[f"{m}:delta_abs_error_pct"] = c["delta_abs_error_pct"]
                d[f"{m}:error_pct"] = self.errors[vid][m]
            fin = [abs(x) for x in self.errors[vid].values() if x is not None and math.isfinite(x)]
            d["mean_abs_error_pct"] = sum(fin) / len(fin) if fin else None
            rows.append(d)
        for p, t in self.totals().items():
            d = {"advancement": p, "direction": "total", "mean_abs_error_pct": t["mean_abs_error_pct"]}
            for m in self.metrics:
                d[f"{m}:error_pct"] = t["error_pct"][m]
            rows.append(d)
        return header, rows

    def write_csv(self, path) -> Path:
        from ..reporting.atomic import atomic_path
        path = Path(path)
        header, rows = self.csv_rows()

        def cellfmt(v):
            if v is None:
                return ""
            if isinstance(v, float):
                return "" if math.isnan(v) else repr(v)
            return v
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=header)
            w.writeheader()
            for r in rows:
                w.writerow({k: cellfmt(r.get(k)) for k in header})
        return path


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def run_study(names=None, metrics: str = "all", workers: int | None = None, tol_pct: float = DEFAULT_TOL_PCT,
              progress=None) -> Study:
    """Run the study: ``names`` (default every advancement), ``metrics`` performance | eec | all,
    ``workers`` processes (default: the available cores; 1 runs in this process).
    ``progress(done, total, task_id)`` is called after each run."""
    names = parse_only(names)
    groups = groups_for(metrics)
    if workers is None:
        workers = default_workers()
    if not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers {workers}: give a positive number of processes")
    if not (tol_pct >= 0):
        raise InputError(f"--tol {tol_pct}: the tolerance must be >= 0")
    todo = tasks(names, groups)
    values: dict = {}
    run_s: dict = {}
    t0 = time.perf_counter()
    if progress:
        progress(0, len(todo), None)
    if workers == 1:
        for i, task in enumerate(todo):
            tid, vals, dt = _run_task(task)
            values[tid], run_s[tid] = vals, dt
            if progress:
                progress(i + 1, len(todo), tid)
    else:
        import multiprocessing as mp
        with ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=mp.get_context("spawn")) as ex:
            futs = [ex.submit(_run_task, task) for task in todo]
            for i, fut in enumerate(as_completed(futs)):
                tid, vals, dt = fut.result()
                values[tid], run_s[tid] = vals, dt
                if progress:
                    progress(i + 1, len(todo), tid)
    keys = figure_keys(groups)
    errors = {}
    for tid, vals in values.items():
        df = scoreboard_frame(vals, keys)
        errors[tid] = {k: (None if not math.isfinite(df.at[k, "error_pct"]) else float(df.at[k, "error_pct"]))
                       for k in keys}
    return Study(keys, names, values, errors, tol_pct, workers, time.perf_counter() - t0, run_s)
