"""The study's HTML section (``study_section``) and page (``DIR/report.html``): self-contained, the
figures embedded as PNG data URIs, no script and no external link (the validation report's style)."""
from __future__ import annotations

import datetime as _dt
from pathlib import Path

import pandas as pd

from ..reporting.atomic import write_text
from ..reporting.report import CSS, _e, _num, img, table
from .spec import Study
from .storage import SECTION


def _mc_html(mc: dict) -> str:
    if not mc:
        return ""
    pcols = [k for k in next(iter(mc.values())) if k.startswith("p") and k[1:2].isdigit()]
    head = ["output", "n", "failed", "mean", "std", "95 % interval of the mean", *[f"{k[1:].replace('_', '.')} %"
                                                                                    for k in pcols]]
    rows = []
    for o, r in mc.items():
        ci = "-" if r["mean"] is None else f"{_num(r['ci95_low'], 4)} – {_num(r['ci95_high'], 4)}"
        rows.append([o, r["n"], r["failed"], _num(r["mean"], 4), _num(r["std"], 4), ci, *[_num(r[k], 4) for k in pcols]])
    return table(head, rows, numeric=set(range(1, len(head))) - {5})


def _sobol_html(si: dict) -> str:
    rows, notes = [], []
    for o, r in si.items():
        if "error" in r:
            notes.append(f"<p class=\"note\">{_e(o)}: not analysed: {_e(r['error'])}</p>")
            continue
        for i, n in enumerate(r["inputs"]):
            rows.append([o, n, f"{r['S1'][i]:.3f} ± {r['S1_conf'][i]:.3f}", f"{r['ST'][i]:.3f} ± {r['ST_conf'][i]:.3f}"])
    return table(["output", "input", "first order S1 (± 95 %)", "total ST (± 95 %)"], rows, numeric={2, 3}) + "".join(notes)


def _morris_html(mo: dict) -> str:
    rows, notes = [], []
    for o, r in mo.items():
        if "error" in r:
            notes.append(f"<p class=\"note\">{_e(o)}: not analysed: {_e(r['error'])}</p>")
            continue
        for i, n in enumerate(r["inputs"]):
            rows.append([o, n, _num(r["mu"][i], 4), f"{_num(r['mu_star'][i], 4)} ± {_num(r['mu_star_conf'][i], 4)}",
                         _num(r["sigma"][i], 4)])
    return table(["output", "input", "mu", "mu* (± 95 %)", "sigma"], rows, numeric={2, 3, 4}) + "".join(notes)


def _pareto_html(pa: dict, study: Study) -> str:
    o1, o2 = pa["objectives"]
    head = ["sample", *study.input_paths, o1, o2]
    rows = [[r["sample"], *[_num(r[p], 4) if isinstance(r[p], float) else r[p] for p in study.input_paths],
             _num(r[o1], 4), _num(r[o2], 4)] for r in pa["front"]]
    return (f"<p>{len(pa['front'])} of {pa['n']} samples are on the front ({_e(o1)} {pa['sense'][0]}, "
            f"{_e(o2)} {pa['sense'][1]}).</p>" + table(head, rows))


def study_section(study: Study, tbl: pd.DataFrame, res: dict, pngs=()) -> str:
    """The study as an HTML fragment: what it ran, the sample counts, each analysis and the figures."""
    s = study.spec
    ok = int((tbl["status"] == "ok").sum())
    parts = [f"<h2>Study {_e(s.name)}</h2>"]
    if s.description:
        parts.append(f"<p>{_e(s.description)}</p>")
    ev = ", ".join(f"{n} ({e.type})" for n, e in zip(study.names, study.events))
    parts.append(f'<p class="meta">vehicle <code>{_e(s.vehicle)}</code>; events: {_e(ev)}; sampling '
                 f"{_e(study.method)} (seed {s.sampling.seed}); {len(tbl)} samples, {ok} ran, "
                 f"{len(tbl) - ok} failed.</p>")
    in_rows = [[p, i.dist if study.method != "grid" else "grid",
                ", ".join(f"{k} {getattr(i, k)}" for k in ("low", "high", "mean", "sd", "median", "sigma", "mode",
                                                           "values", "weights", "levels")
                          if getattr(i, k) is not None)] for p, i in s.inputs.items()]
    parts.append("<h3>inputs</h3>" + table(["input", "distribution", "parameters"], in_rows, numeric=()))
    failed = tbl[tbl["status"] != "ok"]
    if len(failed):
        msgs = failed["error"].fillna("").value_counts().head(5)
        parts.append("<h3>failed samples</h3>" + table(["message", "samples"], [[m, n] for m, n in msgs.items()],
                                                        numeric={1}))
    if "monte_carlo" in res:
        parts.append("<h3>Monte Carlo</h3>" + _mc_html(res["monte_carlo"]))
    if "sobol" in res:
        parts.append("<h3>Sobol' indices</h3>" + _sobol_html(res["sobol"]))
    if "morris" in res:
        parts.append("<h3>Morris screening</h3>" + _morris_html(res["morris"]))
    if "pareto" in res:
        parts.append("<h3>Pareto front</h3>" + _pareto_html(res["pareto"], study))
    for p in pngs:
        parts.append(img(Path(p).read_bytes(), Path(p).stem))
    return "\n".join(parts)


def page(title: str, body: str) -> str:
    from .. import __version__
    stamp = _dt.datetime.now().isoformat(timespec="seconds")
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{_e(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{_e(title)}</h1>\n"
            f'<p class="meta">phevsim {_e(__version__)}; written {_e(stamp)}.</p>\n' + body + "\n</body>\n</html>\n")


def write_report(study: Study, tbl: pd.DataFrame, res: dict, pngs, out_dir) -> Path:
    """Writes ``out_dir/report.html`` (the study's page) and ``out_dir/section.html`` (its section alone)."""
    path = Path(out_dir) / "report.html"
    section = study_section(study, tbl, res, pngs)
    write_text(Path(out_dir) / SECTION, section + "\n")
    write_text(path, page(f"phevsim study: {study.spec.name}", section))
    return path
