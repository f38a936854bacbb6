"""The study's figures (PNG, matplotlib): each output against each input, and one figure per analysis."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..reporting.atomic import atomic_path
from .spec import Study
from .storage import ok_values

MAX_PANELS = 6


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    with atomic_path(path) as tmp:   # (the temporary name keeps the suffix: matplotlib's format)
        fig.savefig(tmp, dpi=90)
    _plt().close(fig)
    return path


def _grid(n: int, max_cols: int, panel_w: float, panel_h: float):
    """A figure of ``n`` panels, ``max_cols`` a row at most: (figure, the panels in order)."""
    ncol = min(max_cols, n)
    nrow = int(np.ceil(n / ncol))
    fig, axes = _plt().subplots(nrow, ncol, figsize=(panel_w * ncol, panel_h * nrow), squeeze=False)
    panels = [axes[k // ncol][k % ncol] for k in range(nrow * ncol)]
    for ax in panels[n:]:   # the last row's empty places
        ax.axis("off")
    return fig, panels[:n]


def _finish(fig, title: str, path: Path) -> Path:
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def _numeric(table: pd.DataFrame, col: str) -> bool:
    return pd.api.types.is_numeric_dtype(table[col]) and not pd.api.types.is_bool_dtype(table[col])


def sweep(study: Study, table: pd.DataFrame, path: Path) -> Path | None:
    """Each output (rows) against each input (columns); failed samples marked on the axis."""
    ins = study.input_paths[:MAX_PANELS]
    outs = study.outputs[:MAX_PANELS]
    ok = table[table["status"] == "ok"]
    if ok.empty or not ins or not outs:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(outs), len(ins), figsize=(3.2 * len(ins) + 0.5, 2.6 * len(outs) + 0.5),
                             squeeze=False)
    for i, o in enumerate(outs):
        for j, p in enumerate(ins):
            ax = axes[i][j]
            x = ok[p] if _numeric(ok, p) else ok[p].astype(str)
            ax.plot(x, ok[o], ".", ms=4, alpha=0.7)
            bad = table[table["status"] != "ok"]
            if len(bad) and _numeric(table, p):
                ax.plot(bad[p], np.full(len(bad), np.nanmin(ok[o]) if ok[o].notna().any() else 0.0), "x",
                        color="tab:red", ms=5, label="failed")
            if i == len(outs) - 1:
                ax.set_xlabel(p, fontsize=8)
            if j == 0:
                ax.set_ylabel(o, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
    fig.suptitle(f"{study.spec.name}: outputs against inputs ({len(ok)} samples ran, "
                 f"{len(table) - len(ok)} failed)", fontsize=10)
    return _save(fig, path)


def mc_histograms(study: Study, table: pd.DataFrame, mc: dict, path: Path) -> Path:
    outs = study.outputs[:MAX_PANELS * 2]
    fig, panels = _grid(len(outs), 3, 4.2, 3.0)
    for ax, o in zip(panels, outs):
        x = ok_values(table, o)
        r = mc[o]
        if len(x):
            ax.hist(x, bins=min(40, max(5, len(x) // 5)), color="tab:blue", alpha=0.75)
            ax.axvline(r["mean"], color="k", lw=1.2, label=f"mean {r['mean']:.4g}")
            pk = [k2 for k2 in r if k2.startswith("p") and k2 != "p50" and r[k2] is not None]
            for k2 in pk:
                ax.axvline(r[k2], color="tab:red", lw=0.9, ls="--")
            ax.legend(fontsize=7)
        ax.set_title(o, fontsize=8)
        ax.tick_params(labelsize=7)
    return _finish(fig, f"{study.spec.name}: distributions (dashed: the outer percentiles)", path)


def mc_convergence(study: Study, mc: dict, path: Path) -> Path:
    outs = study.outputs[:MAX_PANELS * 2]
    fig, panels = _grid(len(outs), 3, 4.2, 3.0)
    for ax, o in zip(panels, outs):
        conv = [c for c in mc[o]["convergence"] if c["mean"] is not None]
        if conv:
            n = [c["n"] for c in conv]
            ax.fill_between(n, [c["ci95_low"] for c in conv], [c["ci95_high"] for c in conv], alpha=0.3,
                            label="95 % interval of the mean")
            ax.plot(n, [c["mean"] for c in conv], "o-", ms=3, label="mean")
            ax.set_xscale("log")
            from matplotlib.ticker import NullFormatter, ScalarFormatter
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.legend(fontsize=7)
        ax.set_title(o, fontsize=8)
        ax.set_xlabel("samples", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    return _finish(fig, f"{study.spec.name}: convergence of the mean with the sample count", path)


def sobol_bars(study: Study, si: dict, path: Path) -> Path | None:
    outs = [o for o in study.outputs if "S1" in si.get(o, {})][:MAX_PANELS * 2]
    if not outs:
        return None
    fig, panels = _grid(len(outs), 2, 5.5, 3.2)
    for ax, o in zip(panels, outs):
        r = si[o]
        x = np.arange(len(r["inputs"]))
        ax.bar(x - 0.2, r["S1"], 0.4, yerr=r["S1_conf"], label="first order S1", capsize=2)
        ax.bar(x + 0.2, r["ST"], 0.4, yerr=r["ST_conf"], label="total ST", capsize=2)
        ax.set_xticks(x, r["inputs"], rotation=20, ha="right", fontsize=7)
        ax.set_title(o, fontsize=8)
        ax.axhline(0, color="k", lw=0.6)
        ax.legend(fontsize=7)
        ax.tick_params(labelsize=7)
    return _finish(fig, f"{study.spec.name}: Sobol' indices (95 % confidence)", path)


def morris_scatter(study: Study, mo: dict, path: Path) -> Path | None:
    outs = [o for o in study.outputs if "mu_star" in mo.get(o, {})][:MAX_PANELS * 2]
    if not outs:
        return None
    fig, panels = _grid(len(outs), 2, 5.0, 3.4)
    for ax, o in zip(panels, outs):
        r = mo[o]
        ax.errorbar(r["mu_star"], r["sigma"], xerr=r["mu_star_conf"], fmt="o", ms=4, capsize=2)
        for name, x, y in zip(r["inputs"], r["mu_star"], r["sigma"]):
            ax.annotate(name, (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.set_xlabel("mu* (mean |elementary effect|)", fontsize=8)
        ax.set_ylabel("sigma", fontsize=8)
        ax.set_title(o, fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    return _finish(fig, f"{study.spec.name}: Morris screening", path)


def pareto_plot(study: Study, table: pd.DataFrame, pa: dict, path: Path) -> Path:
    plt = _plt()
    o1, o2 = pa["objectives"]
    ok = table[table["status"] == "ok"]
    front = pd.DataFrame(pa["front"])
    fig, ax = plt.subplots(figsize=(6.2, 4.4))
    ax.plot(ok[o1], ok[o2], ".", color="0.6", ms=5, label=f"samples ({len(ok)})")
    if len(front):
        ax.plot(front[o1], front[o2], "o-", color="tab:red", ms=5, label=f"Pareto front ({len(front)})")
    ax.set_xlabel(f"{o1} ({pa['sense'][0]})")
    ax.set_ylabel(f"{o2} ({pa['sense'][1]})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{study.spec.name}: Pareto front", fontsize=10)
    return _save(fig, path)


def write_plots(study: Study, table: pd.DataFrame, res: dict, plot_dir: Path) -> list[Path]:
    out = [sweep(study, table, plot_dir / "sweep.png")]
    if "monte_carlo" in res:
        out.append(mc_histograms(study, table, res["monte_carlo"], plot_dir / "monte_carlo.png"))
        out.append(mc_convergence(study, res["monte_carlo"], plot_dir / "monte_carlo_convergence.png"))
    if "sobol" in res:
        out.append(sobol_bars(study, res["sobol"], plot_dir / "sobol.png"))
    if "morris" in res:
        out.append(morris_scatter(study, res["morris"], plot_dir / "morris.png"))
    if "pareto" in res:
        out.append(pareto_plot(study, table, res["pareto"], plot_dir / "pareto.png"))
    return [p for p in out if p is not None]
