"""The validation report: one self-contained HTML file.

``build_report(vehicle, overrides, out_dir)`` runs the scoreboard's simulations (performance hybrid
and motor-only, steady 60 mph, the E&EC event) and writes ``out_dir/index.html`` with

* the scoreboard of the calibration set (docs/spec.md) (measured, simulated, error, % error),
* the performance figures (both modes) and the E&EC metrics and per-segment table,
* the energy audit of the E&EC event (``Result.audit.as_dict()``),
* trace-following plots: the performance events and the E&EC event (``phevsim.reporting.plotting``) and the
  E&EC speed error against the +-2 mph band,
* with a measured log (``data``/``channel_map``): the alignment offsets, the per-signal and
  per-segment comparisons and plots of measured against simulated traces.

Figures are PNG embedded as ``data:image/png;base64`` URIs; the page has no script, no external
URL and no stylesheet outside itself, so it opens from disk in any browser without a server.
An existing index.html is not overwritten unless ``force``.
"""
from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import math
import tempfile
from pathlib import Path

from ..vehicle.config import DEFAULT_VEHICLE
from ..errors import InputError

# The rows of every table of results (key of the summary or event figures, label, unit): the command
# line's tables, the GUI's and this report's show the same rows in the same order.
SUMMARY_ROWS = [
    ("distance_km", "distance driven", "km"), ("cycle_distance_km", "cycle distance", "km"),
    ("distance_error_pct", "distance error", "%"), ("trace_miss_pct", "trace miss (> 2 mph)", "% of driving"),
    ("trace_miss_s", "trace miss", "s"), ("mean_abs_speed_error_mph", "mean |speed error|", "mph"),
    ("stop_creep_mph", "creep at stops", "mph"), ("fuel_kg", "fuel", "kg"), ("fuel_l", "fuel", "L"),
    ("fuel_lge", "fuel", "Lge"), ("fuel_l_per_100km", "fuel consumption", "L/100 km"),
    ("fuel_mpg", "fuel economy (unadjusted)", "mpg (US)"),
    ("net_energy_pct_of_fuel", "CS net battery energy", "% of fuel energy"),
    ("fuel_l_per_100km_corrected", "fuel consumption, charge-corrected", "L/100 km"),
    ("fuel_mpg_corrected", "fuel economy, charge-corrected", "mpg (US)"),
    ("fuel_mpg_label", "fuel economy, EPA label-adjusted", "mpg (US)"),
    ("battery_energy_out_kwh", "battery energy out", "kWh"),
    ("battery_energy_in_kwh", "battery energy in", "kWh"), ("electric_wh_per_km", "electric energy", "Wh/km"),
    ("electric_wh_per_km_label", "electric energy, EPA label-adjusted", "Wh/km"),
    ("soc_start", "SOC start", "-"), ("soc_end", "SOC end", "-"),
    ("cd_cs_switch_time_s", "CD -> CS switch", "s"), ("positive_tractive_wh_per_km", "positive tractive", "Wh/km"),
    ("audit_residual_pct", "audit residual", "% of tractive"),
]

PERF_ROWS = [("accel_0_60_mph_s", "0-60 mph", "s"), ("accel_50_70_mph_s", "50-70 mph", "s"),
             ("braking_60_0_mph_m", "60-0 mph braking distance", "m"),
             ("braking_60_0_mph_ft", "60-0 mph braking distance", "ft"),
             ("launch_peak_accel_g", "peak acceleration (launch)", "g"),
             ("braking_peak_decel_g", "peak deceleration (braking)", "g"),
             ("launch_peak_speed_mph", "top speed in the launch", "mph"),
             ("launch_target_reached_s", "launch: reached its target after", "s"),
             ("launch_settle_s", "launch: settled within 1 mph of its target after", "s"),
             ("launch_end_speed_error_mph", "launch: speed - target at the end of its hold", "mph"),
             ("braking_start_speed_mph", "speed at brake application", "mph"),
             ("braking_60_1_mph_m", "60-1 mph braking distance", "m"),
             ("after_stop_max_speed_mph", "speed after the stop (max)", "mph"),
             ("after_stop_min_speed_mph", "lowest speed from 1 s after brake application", "mph")]

EEC_ROWS = [("distance_km", "distance driven", "km"), ("trace_miss_pct", "trace miss (> 2 mph)", "% of driving"),
            ("cd_cs_switch_time_s", "CD -> CS switch", "s"), ("cd_range_km", "CD range", "km"),
            ("cd_range_mi", "CD range", "mi"), ("cd_battery_energy_kwh", "battery energy over CD", "kWh"),
            ("cd_battery_wh_per_mi", "battery energy over CD", "Wh/mi"), ("cd_fuel_l", "CD fuel", "L"),
            ("cs_fuel_lge_per_100km", "CS fuel", "Lge/100 km"), ("cs_battery_net_kwh", "CS net battery energy", "kWh"),
            ("cs_net_energy_pct_of_fuel", "CS net battery energy", "% of CS fuel energy"),
            ("cs_fuel_lge_per_100km_corrected", "CS fuel, charge-corrected", "Lge/100 km"),
            ("tank_l", "fuel tank", "L"), ("total_range_km", "total range (CD, then the tank in CS)", "km"),
            ("utility_factor", "utility factor", "-"),
            ("uf_fuel_lge_per_100km", "UF fuel", "Lge/100 km"), ("uf_fuel_wh_per_km", "UF fuel", "Wh/km"),
            ("uf_ac_electric_wh_per_km", "UF AC electric", "Wh/km"), ("uf_total_wh_per_km", "UF total energy", "Wh/km"),
            ("uf_wtw_petroleum_wh_per_km", "UF WTW petroleum", "Wh/km"), ("uf_wtw_ghg_g_per_km", "UF WTW GHG", "g/km"),
            ("motor_max_temp_c", "motor max temperature", "°C"), ("motor_derated_s", "motor derated", "s"),
            ("motor_shutdowns", "motor shutdowns", "-"), ("motor_fault_s", "motor off by fault", "s"),
            ("audit_residual_pct", "audit residual", "% of tractive")]

CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 24px auto;
       max-width: 1250px; color: #222; line-height: 1.35; padding: 0 12px; }
h1 { font-size: 1.6em; border-bottom: 2px solid #333; padding-bottom: 4px; }
h2 { font-size: 1.25em; margin-top: 1.8em; border-bottom: 1px solid #bbb; }
h3 { font-size: 1.05em; margin-top: 1.2em; }
table { border-collapse: collapse; margin: 8px 0 16px; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; }
th { background: #eef1f5; text-align: left; }
td.n { text-align: right; font-variant-numeric: tabular-nums; }
tr.bad td { background: #fff1f0; }
tr.good td { background: #f1fbf1; }
img { max-width: 100%; border: 1px solid #ddd; margin: 6px 0 14px; display: block; }
p.note, .meta { color: #555; font-size: 0.9em; }
code { background: #f4f4f4; padding: 0 3px; }
"""


def _e(x) -> str:
    return html.escape(str(x), quote=True)


def _num(x, nd=3) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, (int,)):
        return str(x)
    try:
        xf = float(x)
    except (TypeError, ValueError):
        return _e(x)
    if not math.isfinite(xf):
        return "-"
    ax = abs(xf)
    if ax != 0 and (ax >= 1e6 or ax < 1e-3):
        return f"{xf:.3e}"
    return f"{xf:.{nd}f}"


def table(header, rows, numeric=None, row_class=None) -> str:
    """An HTML table; cells are escaped; ``numeric``: indexes of right-aligned columns."""
    numeric = set(range(1, len(header))) if numeric is None else set(numeric)
    out = ["<table>", "<tr>" + "".join(f"<th>{_e(h)}</th>" for h in header) + "</tr>"]
    for i, r in enumerate(rows):
        cls = row_class(i) if row_class else None
        tr = f'<tr class="{_e(cls)}">' if cls else "<tr>"
        out.append(tr + "".join(f'<td class="n">{_e(c)}</td>' if j in numeric else f"<td>{_e(c)}</td>"
                                for j, c in enumerate(r)) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def png_data_uri(png: bytes) -> str:
    if not png.startswith(b"\x89PNG\r\n\x1a\n"):
        raise ValueError("not a PNG")
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def img(png: bytes, alt: str) -> str:
    return f'<img src="{png_data_uri(png)}" alt="{_e(alt)}">'


def _from_plotting(fn, *args) -> bytes:
    """PNG bytes of a phevsim.reporting.plotting function that writes to a path."""
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "figure.png"
        fn(*args, p)
        return p.read_bytes()


def _fig_png(fig, dpi=100) -> bytes:
    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


def speed_error_png(result, title: str) -> bytes:
    """Trace following: v - v_target over the run, with the +-2 mph trace-miss band."""
    from . import plotting  # noqa: F401  (sets the Agg backend)
    import matplotlib.pyplot as plt
    df = result.timeseries
    fig, ax = plt.subplots(figsize=(13, 3.6), constrained_layout=True)
    ax.plot(df.time_s, df.speed_mph - df.target_speed_mph, "C0", lw=0.5)
    ax.axhspan(-2, 2, color="C2", alpha=0.12, label="+-2 mph")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("v - v_target [mph]")
    ax.set_title(f"{title}: trace miss {result.summary['trace_miss_pct']:.2f} % of driving time")
    ax.legend(loc="upper right")
    return _fig_png(fig)


def comparison_png(sim, aligned, signals, title: str, max_signals: int = 8) -> bytes:
    """Measured (aligned) against simulated traces, one panel per signal."""
    from . import plotting  # noqa: F401
    import matplotlib.pyplot as plt
    sigs = list(signals)[:max_signals]
    fig, axs = plt.subplots(len(sigs), 1, figsize=(13, 2.6 * len(sigs) + 0.6), sharex=True,
                            constrained_layout=True, squeeze=False)
    for ax, s in zip(axs[:, 0], sigs):
        ax.plot(sim.time_s, sim[s], "C0", lw=0.6, label="simulated")
        ax.plot(aligned.time_s, aligned[s], "C3", lw=0.6, alpha=0.8, label="measured (aligned)")
        ax.set_ylabel(s)
        ax.legend(loc="upper right")
    axs[0, 0].set_title(title)
    axs[-1, 0].set_xlabel("simulated time [s]")
    return _fig_png(fig)


def _scoreboard_html(rows, beside: dict | None = None) -> str:
    """The scoreboard table; ``beside``: {preset: its rows}, their simulated values and % errors alongside."""
    from ..calibration.scoreboard import fmt_error, fmt_pct, fmt_value
    beside = beside or {}
    body = []
    for i, r in enumerate(rows):
        extra = []
        for other in beside.values():
            extra += [fmt_value(other[i]["simulated"]), fmt_pct(other[i]["error_pct"])]
        body.append([r["label"], r["unit"] or "", fmt_value(r["measured"]), fmt_value(r["simulated"]), fmt_error(r),
                     fmt_pct(r["error_pct"]), *extra, r["source"]])

    def cls(i):
        a = rows[i]["abs_error_pct"]
        return None if a is None else ("good" if a <= 5 else "bad" if a > 10 else None)
    head = ["figure", "unit", "measured", "simulated", "error", "% error"]
    for name in beside:
        head += [name, f"{name} % error"]
    return table(head + ["simulated by"], body, numeric=set(range(2, len(head))), row_class=cls)


def _perf_html(perf: dict) -> str:
    modes = list(perf)
    body = [[label, unit] + [("not reached" if perf[m].get(k) is None else _num(perf[m].get(k), 2)) for m in modes]
            for k, label, unit in PERF_ROWS]
    return table(["figure", "unit"] + modes, body, numeric=set(range(2, 2 + len(modes))))


def _eec_html(m: dict) -> str:
    out = [table(["metric", "value", "unit"], [[label, _num(m.get(k)), unit] for k, label, unit in EEC_ROWS],
                 numeric={1})]
    out.append("<h3>per segment</h3>")
    out.append(table(["segment", "start [s]", "end [s]", "SOC used [points]", "trace miss [%]", "distance [km]",
                      "fuel [L]", "motor max [°C]"],
                     [[p["segment"], _num(p["start_s"], 0), _num(p["end_s"], 0), _num(p["soc_used_pct"], 2),
                       _num(p["trace_miss_pct"], 2), _num(p["distance_km"], 2), _num(p["fuel_l"], 3),
                       _num(p["motor_max_temp_c"], 0)] for p in m["periods"]]))
    return "\n".join(out)


def _pct(x):
    return "-" if x is None else f"{100 * x:.1f} %"


def _audit_html(a: dict) -> str:
    out = [table(["component", "in + [kWh]", "in - [kWh]", "out + [kWh]", "out - [kWh]", "loss [kWh]",
                  "eff. driving", "eff. back-driven"],
                 [[r["component"], _num(r["in_pos_kwh"]), _num(r["in_neg_kwh"]), _num(r["out_pos_kwh"]),
                   _num(r["out_neg_kwh"]), _num(r["loss_kwh"]), _pct(r["efficiency_driving"]),
                   _pct(r["efficiency_backdriven"])] for r in a["components"]])]
    road = [[ROAD_LABELS.get(k, (k, ""))[0], ROAD_LABELS.get(k, (k, ""))[1], _num(v)] for k, v in a["road"].items()]
    for k in ("positive_tractive_wh_per_km", "battery_internal_loss_kwh", "residual_kwh", "audit_residual_pct"):
        v = a.get(k)
        if isinstance(v, (int, float)) or v is None:
            label, unit = ROAD_LABELS.get(k, (k, ""))
            road.append([label, unit, _num(v)])
    out.append("<h3>road load and closure</h3>")
    out.append(table(["item", "unit", "value"], road, numeric={2}))
    return "\n".join(out)


# the audit's road-load keys as the report names them (the --json keys stay as they are)
ROAD_LABELS = {
    "tractive_pos_kwh": ("tractive energy, positive (wheels driven)", "kWh"),
    "tractive_neg_kwh": ("tractive energy, negative (wheels back-driven)", "kWh"),
    "required_pos_kwh": ("required energy, positive (the trace driven)", "kWh"),
    "required_neg_kwh": ("required energy, negative", "kWh"),
    "aero_kwh": ("aerodynamic drag", "kWh"), "rolling_kwh": ("rolling resistance", "kWh"),
    "parasitic_kwh": ("parasitic drag", "kWh"), "brake_front_kwh": ("friction brakes, front", "kWh"),
    "brake_rear_kwh": ("friction brakes, rear", "kWh"), "grade_pos_kwh": ("grade, climbing", "kWh"),
    "grade_neg_kwh": ("grade, descending", "kWh"), "kinetic_change_kwh": ("change of kinetic energy", "kWh"),
    "shift_inertia_exchange_kwh": ("inertia exchanged at gear changes and lock-ups", "kWh"),
    "accessories_kwh": ("accessories", "kWh"),
    "positive_tractive_wh_per_km": ("positive tractive energy per km", "Wh/km"),
    "battery_internal_loss_kwh": ("battery internal loss", "kWh"),
    "residual_kwh": ("closure residual", "kWh"), "audit_residual_pct": ("closure residual", "% of positive tractive"),
}


def _warnings_html(groups) -> str:
    """The plausibility warnings of each run (phevsim.vehicle.plausibility), or a line saying there are none."""
    rows = [[where, w["code"], w["figure"], _num(w["value"]), _num(w["limit"]), w["message"]]
            for where, ws in groups for w in (ws or [])]
    if not rows:
        return "<p>No plausibility warning: every figure is within the physics the model checks.</p>"
    return table(["run", "code", "figure", "value", "limit", "message"], rows, numeric={3, 4})


def _validation_html(cmp) -> tuple[str, int]:
    """The measured-log section; returns (html, number of figures)."""
    out = []
    src = cmp.source
    out.append(f"<p>Log <code>{_e(src.get('file', '?'))}</code> ({_e(src.get('format', '?'))}, "
               f"{_e(src.get('n_samples', '?'))} samples over {_num(src.get('duration_s'), 1)} s), "
               f"against the simulated <code>{_e(cmp.cycle)}</code> run"
               + (f"; measured data filtered with <code>{_e(cmp.filter)}</code>" if cmp.filter else "") + ".</p>")
    for w in src.get("warnings") or []:
        out.append(f'<p class="note">import note: {_e(w)}</p>')
    al = cmp.alignment_dict()
    g = al["global"]
    out.append("<h3>alignment (offset = t_measured - t_simulated)</h3>")
    rows = [["global", "", "", _num(g["offset_s"]), _num(g["correlation"], 4), g["method"], ""]]
    for s in al["segments"]:
        rows.append([s["name"], _num(s["start_s"], 0), _num(s["end_s"], 0), _num(s["offset_s"]),
                     _num(s["correlation"], 4), s["method"], s.get("note") or ""])
    out.append(table(["segment", "start [s]", "end [s]", "offset [s]", "correlation r", "method", "note"], rows,
                     numeric={1, 2, 3, 4}))
    out.append("<h3>per signal (error = simulated - measured)</h3>")
    rows = []
    for k, c in cmp.signals.items():
        d = c.as_dict()
        rows.append([k, d["n_samples"], _num(d["error_min"]), _num(d["error_max"]), _num(d["mean_error"]),
                     _num(d["mae"]), _num(d["rmse"]), _num(d["mape_pct"], 2), _num(d["r2"], 4),
                     _num(d["integral_error_pct"], 2), _num(d["scale"], 4),
                     "-" if d["trace_miss_pct"] is None else _num(d["trace_miss_pct"], 2)])
    out.append(table(["signal", "n", "error min", "error max", "mean error", "MAE", "RMSE", "MAPE [%]", "R²",
                      "integral error [%]", "scale", "trace miss [%]"], rows))
    if cmp.segments:
        out.append("<h3>per segment</h3>")
        has_soc = any("soc_used_meas_pct" in r for r in cmp.segments)
        hdr = ["segment", "offset [s]", "method", "speed MAE [m/s]", "speed R²", "trace miss [%]"]
        if has_soc:
            hdr += ["SOC used sim [points]", "SOC used meas [points]"]
        rows = []
        for r in cmp.segments:
            row = [r["segment"], _num(r["offset_s"]), r["method"], _num(r["speed_mae_mps"]), _num(r["speed_r2"], 4),
                   "-" if r["trace_miss_pct"] is None else _num(r["trace_miss_pct"], 2)]
            if has_soc:
                row += [_num(r.get("soc_used_sim_pct"), 2), _num(r.get("soc_used_meas_pct"), 2)]
            rows.append(row)
        out.append(table(hdr, rows, numeric=set(range(1, len(hdr))) - {2}))
    for w in getattr(cmp, "warnings", []) or []:
        out.append(f'<p class="note">warning [{_e(w["code"])}]: {_e(w["message"])}</p>')
    n = 0
    sigs = list(cmp.signals)
    sim = cmp.result.timeseries
    per = 8
    for i in range(0, len(sigs), per):            # every compared signal, 8 panels a figure
        part = sigs[i:i + per]
        out.append(img(comparison_png(sim, cmp.aligned, part, f"{cmp.result.vehicle.name} on {cmp.cycle}: "
                                      f"simulated against measured ({i + 1}-{i + len(part)} of {len(sigs)})",
                                      max_signals=per),
                       f"measured against simulated traces {i + 1}-{i + len(part)}"))
        n += 1
    return "\n".join(out), n


def read_study_section(study_dir) -> tuple[str, int]:
    """(the HTML section of the design study in folder ``study_dir`` (``phevsim study --out``), the number of
    its figures); an InputError naming the folder when it holds none."""
    from ..studies.storage import ANALYSIS, SECTION
    d = Path(study_dir)
    path = d / ANALYSIS / SECTION
    if not d.is_dir():
        raise InputError(f"--study {study_dir}: not a folder (give the --out folder of `phevsim study`)")
    if not path.is_file():
        raise InputError(f"--study {study_dir}: no {ANALYSIS}/{SECTION}: not a study's folder, or one whose "
                         "analyses have not run (`phevsim study FILE --out DIR --resume` finishes them)")
    html = path.read_text(encoding="utf-8")
    return html, html.count("<img ")


BESIDE = ("pttr", "thesis", "original")   # the presets whose scoreboard the report shows beside the vehicle's


def build_report(vehicle=DEFAULT_VEHICLE, overrides=None, out_dir=".", force: bool = False, data=None, channel_map=None,
                 cycle: str | None = None, segments: str = "auto", filter: str | None = None,
                 offset_s: float | None = None, dt_s: float = 0.01, eec_progress=None, beside=BESIDE,
                 study=None) -> dict:
    """Simulate, then write ``out_dir/index.html``. ``study``: the folder of a design study
    (``phevsim study --out``), whose section (its analyses and plots) the report ends with. Returns
    {"report": path, "figures": n, "bytes": size, "vehicle": name, "scoreboard": rows}."""
    from .. import __version__
    from .plotting import plot_eec, plot_performance
    from ..calibration.scoreboard import compare_log, run_scoreboard
    out_dir = Path(out_dir)
    index = out_dir / "index.html"
    if index.exists() and not force:
        raise InputError(f"--out {out_dir}: {index} exists; pass --force to overwrite it")
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out {out_dir}: not a directory")
    if channel_map is not None and data is None:
        raise InputError("--map: give the measured log with --data")
    study_html = None
    if study is not None:   # (read first: a wrong folder fails before the simulations)
        study_html, study_figures = read_study_section(study)
    rows, run = run_scoreboard(vehicle, overrides, dt_s=dt_s, keep_results=True, eec_progress=eec_progress)
    others = {b: run_scoreboard(b, dt_s=dt_s)[0] for b in beside if b != run.vehicle or overrides}
    cmp = None
    if data is not None:
        reuse = run.results["eec"] if (cycle or "eec") == "eec" else None
        cmp = compare_log(vehicle, overrides, data, channel_map, cycle=cycle, segments=segments, filter=filter,
                          offset_s=offset_s, dt_s=dt_s, result=reuse)
    res_eec = run.results["eec"]
    nfig = 0
    parts = [f"<h1>phevsim validation report: {_e(run.vehicle)}</h1>"]
    ov = ", ".join(f"{k}={v}" for k, v in run.overrides.items()) or "none"
    stamp = _dt.datetime.now().isoformat(timespec="seconds")
    parts.append(f'<p class="meta">vehicle <code>{_e(vehicle)}</code> ({_e(res_eec.vehicle.description)}); '
                 f"overrides: <code>{_e(ov)}</code>; time step {_e(dt_s)} s; phevsim {_e(__version__)}; "
                 f"written {_e(stamp)}.</p>")
    toc = [("scoreboard", "Scoreboard"), ("warnings", "Plausibility warnings"), ("performance", "Performance events"),
           ("eec", "Emissions & Energy Consumption event"), ("audit", "Energy audit")]
    if data is not None:
        toc.append(("log", "Comparison with the measured log"))
    if study_html is not None:
        toc.append(("study", "Design study"))
    parts.append('<nav><h2>Contents</h2><ol>' + "".join(f'<li><a href="#{a}">{_e(t)}</a></li>' for a, t in toc)
                 + "</ol></nav>")
    parts.append('<h2 id="scoreboard">Scoreboard: the measured figures of the calibration set</h2>')
    parts.append("<p>error = simulated − measured (SOC used: percentage points); "
                 "% error = (simulated − measured) / measured × 100. Rows within 5 % are green, beyond 10 % red."
                 + (f" Beside the vehicle: {', '.join(_e(b) for b in others)}, simulated and % error." if others else "")
                 + "</p>")
    parts.append(_scoreboard_html(rows, others))
    parts.append('<h2 id="warnings">Plausibility warnings</h2>')
    parts.append("<p>Each run's figures checked against the physics the model knows (tyre grip, the sources' "
                 "power, trace miss, time step, charge balance; README, \"Plausibility warnings\").</p>")
    parts.append(_warnings_html([(f"performance, {m}", run.performance[m].get("warnings")) for m in run.performance]
                                + [("E&EC", run.eec.get("warnings"))]))
    parts.append('<h2 id="performance">Performance events</h2>')
    parts.append(_perf_html(run.performance))
    for mode in ("hybrid", "motor"):
        if mode not in run.results:
            continue                                   # a vehicle without a motor has no motor-only run
        parts.append(f"<h3>trace following: performance, {mode}</h3>")
        parts.append(img(_from_plotting(plot_performance, run.results[mode], run.performance[mode]),
                         f"performance cycle, {mode}: speed against target, pedals, torques, speeds, gear"))
        nfig += 1
    parts.append('<h2 id="eec">Emissions &amp; Energy Consumption event</h2>')
    parts.append(_eec_html(run.eec))
    parts.append("<h3>trace following: E&amp;EC</h3>")
    parts.append(img(_from_plotting(plot_eec, res_eec, run.eec),
                     "E&EC event: speed against target, SOC, mode, power, temperatures"))
    parts.append(img(speed_error_png(res_eec, f"E&EC, {run.vehicle}"), "E&EC speed error against the 2 mph band"))
    nfig += 2
    parts.append('<h2 id="audit">Energy audit of the E&amp;EC event</h2>')
    parts.append("<p>Per component: energy in and out, positive (driving: source → wheels) and negative "
                 "(back-driven) flow, loss and efficiency each way; then the road load and the closure "
                 "(see README, <code>phevsim audit</code>).</p>")
    parts.append(_audit_html(res_eec.audit.as_dict()))
    if cmp is not None:
        parts.append('<h2 id="log">Comparison with the measured log</h2>')
        h, n = _validation_html(cmp)
        parts.append(h)
        nfig += n
    if study_html is not None:
        parts.append(f'<section id="study"><p class="meta">the design study of folder <code>{_e(study)}</code> '
                     "(<code>phevsim study</code>; its own page: <code>_analysis/report.html</code>)</p>")
        parts.append(study_html + "</section>")
        nfig += study_figures
    doc = ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
           f"<title>phevsim validation report: {_e(run.vehicle)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
           + "\n".join(parts) + "\n</body>\n</html>\n")
    from .atomic import write_text
    write_text(index, doc)
    return {"report": str(index), "figures": nfig, "bytes": index.stat().st_size, "vehicle": run.vehicle,
            "scoreboard": rows, "comparison": cmp.as_dict() if cmp is not None else None}
