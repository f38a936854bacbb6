"""The GUI's tables and result views (Dash components) built from a session's runs."""
from __future__ import annotations

import math

from dash import dcc, html

from ..reporting.report import EEC_ROWS, PERF_ROWS, SUMMARY_ROWS
from ..core.schema import unit_of
from . import figures as F

SUMMARY_LABELS = {k: (label, unit) for k, label, unit in SUMMARY_ROWS}
PERF_LABELS = {k: (label, unit) for k, label, unit in PERF_ROWS}
EEC_LABELS = {k: (label, unit) for k, label, unit in EEC_ROWS}
KIND_NAMES = {"cycle": "drive cycle", "performance": "performance events", "eec": "E&EC event",
              "four_cycle": "4-cycle"}


def fmt(x) -> str:
    """A value as the GUI shows it: 6 significant digits for a float, "-" for none or not finite."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return f"{x:.6g}" if math.isfinite(x) else "-"
    return str(x)


def _unit(key: str, labels: dict) -> str:
    if key in labels:
        return labels[key][1]
    u = unit_of(key)
    return "" if u == "-" else u


def _label(key: str, labels: dict) -> str:
    if key in labels:
        return labels[key][0]
    from ..core.schema import UNIT_SUFFIXES
    for suffix, _ in UNIT_SUFFIXES:   # the unit has its own column
        if key.endswith(suffix):
            key = key[:-len(suffix)]
            break
    return key.replace("_", " ")


def table(header, rows, cls="tbl", row_attrs=None, id=None):
    """An HTML table; ``rows`` are lists of cells (components or text); ``row_attrs(i)`` gives a row's
    attributes."""
    head = html.Thead(html.Tr([html.Th(h) for h in header]))
    body = []
    for i, r in enumerate(rows):
        attrs = row_attrs(i) if row_attrs else {}
        body.append(html.Tr([c if isinstance(c, html.Td) else html.Td(c) for c in r], **attrs))
    kw = {"id": id} if id else {}
    return html.Table([head, html.Tbody(body)], className=cls, **kw)


def key_value_table(values: dict, labels: dict, keys=None, cls="tbl kv", id=None):
    """metric | value | unit, one row per key (scalars only); each value cell carries ``data-key``."""
    keys = [k for k in (keys or values.keys()) if k in values and not isinstance(values[k], (dict, list))]
    rows = [[html.Td(_label(k, labels), title=k), html.Td(fmt(values[k]), className="num", **{"data-key": k}),
             _unit(k, labels)] for k in keys]
    return table(["metric", "value", "unit"], rows, cls=cls, id=id)


def summary_view(run):
    s = run.summary
    if s is None:
        return html.P("This run has no drive summary (a 4-cycle result: see Event).", className="note")
    first = [k for k, _, _ in SUMMARY_ROWS]
    keys = [k for k in first if k in s] + [k for k in s if k not in first]
    head = html.Div([html.H3(run.label), html.P(run_description(run), className="note")])
    return html.Div([head, key_value_table(s, SUMMARY_LABELS, keys, id="summary-table")])


def run_description(run) -> str:
    p = run.params
    bits = [f"{KIND_NAMES.get(run.kind, run.kind)}", f"vehicle {run.payload.get('vehicle').name}"]
    if run.kind == "cycle":
        bits.append(f"cycle {run.payload.get('cycle')}")
    if p.get("soc0") is not None and run.kind in ("cycle", "performance"):
        bits.append(f"SOC {p['soc0']:g}")
    bits.append(f"time step {p.get('dt_s', 0.01):g} s")
    if run.payload.get("output_dt_s"):
        bits.append(f"output every {run.payload['output_dt_s']:g} s")
    if run.payload.get("timeseries") is not None:
        bits.append(f"{len(run.payload['timeseries'])} samples per channel")
    if p.get("fault"):
        bits.append(f"fault {p['fault']}")
    return "; ".join(bits)


def _pct(e):
    return "-" if e is None else f"{100 * e:.1f} %"


def audit_tables(a: dict):
    comp = [[r["component"], fmt(r["in_pos_kwh"]), fmt(r["in_neg_kwh"]), fmt(r["out_pos_kwh"]), fmt(r["out_neg_kwh"]),
             fmt(r["loss_kwh"]), _pct(r["efficiency_driving"]), _pct(r["efficiency_backdriven"])]
            for r in a["components"]]
    t1 = table(["component", "in + [kWh]", "in − [kWh]", "out + [kWh]", "out − [kWh]", "loss [kWh]",
                "eff. driving", "eff. back-driven"], comp, id="audit-table")
    road = [[k, fmt(v)] for k, v in a["road"].items()]
    road += [["battery_internal_loss_kwh", fmt(a["battery_internal_loss_kwh"])],
             ["positive_tractive_wh_per_km", fmt(a["positive_tractive_wh_per_km"])],
             ["residual_kwh", f"{a['residual_kwh']:.3e}"], ["audit_residual_pct", f"{a['audit_residual_pct']:.3e}"]]
    t2 = table(["road load and closure", "value"], road, id="audit-road")
    return html.Div([html.H4("components (+ driving: source → wheels; − back-driven: wheels → source)"), t1,
                     html.H4("road load and closure (residual = sources − sinks − losses − stored change)"), t2])


def performance_view(run, figs: dict):
    df = run.timeseries
    rows = [k for k, _, _ in PERF_ROWS]
    t = key_value_table(figs, PERF_LABELS, rows, id="perf-table")
    rules = html.Ul([html.Li([html.Code(k), ": ", v]) for k, v in figs.get("rules", {}).items()], className="note")
    ev = F.performance_events(figs)
    title = f"{run.label}: speed against target, the measured events shaded"
    return html.Div([html.H3(f"performance events: {figs.get('vehicle')}, {figs.get('mode')}"), t, rules,
                     dcc.Graph(id="perf-speed-graph", figure=F.speed(df, title=title, events=ev),
                               config={"displaylogo": False}),
                     dcc.Graph(id="perf-torque-graph", figure=F.performance_torques(df, "torques, speeds and gear"),
                               config={"displaylogo": False})])


def eec_view(run, m: dict):
    t = key_value_table(m, EEC_LABELS, [k for k, _, _ in EEC_ROWS], id="eec-table")
    per = [[p["segment"], fmt(p["start_s"]), fmt(p["end_s"]), fmt(p["soc_used_pct"]), fmt(p["trace_miss_pct"]),
            fmt(p["distance_km"]), fmt(p["fuel_l"]), fmt(p["motor_max_temp_c"]), "CS" if p["mode_end"] else "CD"]
           for p in m["periods"]]
    tp = table(["segment", "start [s]", "end [s]", "SOC used [points]", "trace miss [%]", "distance [km]",
                "fuel [L]", "motor max [°C]", "mode at end"], per, id="eec-periods")
    opts = f"trailer {'on' if m.get('trailer') else 'off'}, UF curve {m.get('uf_curve')}, factors {m.get('energy_factors')}"
    return html.Div([html.H3(f"E&EC event: {m.get('vehicle')}"), html.P(opts, className="note"), t,
                     html.H4("per period"), tp])


def four_cycle_view(r: dict):
    def f(x, nd):
        return "-" if x is None else f"{x:.{nd}f}"
    rows = [[c["cycle"], f"{c['weight']:.2f}", f(c["cd_electric_wh_per_km"], 1), f(c["cd_trace_miss_pct"], 2),
             f(c["cs_fuel_lge_per_100km"], 2), f(c["cs_electric_wh_per_km"], 1), f(c["cs_trace_miss_pct"], 2)]
            for c in r["cycles"]]
    rows.append(["weighted", "1.00", f(r["cd_electric_wh_per_km"], 1), "", f(r["cs_fuel_lge_per_100km"], 2),
                 f(r["cs_electric_wh_per_km"], 1), ""])
    return html.Div([html.H3(f"4-cycle: {r['vehicle']}"),
                     table(["cycle", "weight", "CD Wh/km", "CD miss %", "CS Lge/100 km", "CS Wh/km", "CS miss %"],
                           rows, id="four-cycle-table"),
                     html.P(f"CD AC electric energy (charger efficiency): {f(r.get('cd_ac_electric_wh_per_km'), 1)} "
                            "Wh/km", className="note")])


def comparable(run) -> dict:
    """The scalars of a run to compare: its summary, its event figures (performance / E&EC) or, for a
    4-cycle, the weighted figures."""
    out = {}
    if run.summary:
        out.update({k: v for k, v in run.summary.items() if not isinstance(v, (dict, list))})
    figs = run.payload.get("figures") or {}
    if run.kind in ("performance", "eec"):
        out.update({k: v for k, v in figs.items() if not isinstance(v, (dict, list))})
    if run.kind == "four_cycle":
        out.update({k: figs.get(k) for k in ("cd_electric_wh_per_km", "cd_ac_electric_wh_per_km",
                                              "cs_fuel_lge_per_100km", "cs_electric_wh_per_km")})
        out["vehicle"] = figs.get("vehicle")
    return out


def differences_table(runs):
    """One row per figure, a column per run and the difference of each run from the first."""
    vals = [comparable(r) for r in runs]
    labels = {**SUMMARY_LABELS, **PERF_LABELS, **EEC_LABELS}
    order = []
    for k, _, _ in SUMMARY_ROWS + EEC_ROWS + PERF_ROWS:
        if k not in order and any(k in v for v in vals):
            order.append(k)
    for v in vals:
        for k in v:
            if k not in order:
                order.append(k)
    header = ["figure", "unit"] + [r.label for r in runs] + [f"Δ {r.label.split(' ')[0]} − {runs[0].label.split(' ')[0]}"
                                                              for r in runs[1:]]
    rows = []
    for k in order:
        cells = [html.Td(_label(k, labels), title=k), _unit(k, labels)]
        xs = [v.get(k) for v in vals]
        for i, x in enumerate(xs):
            cells.append(html.Td(fmt(x), className="num", **{"data-key": k, "data-run": runs[i].id}))
        for x in xs[1:]:
            d = (x - xs[0]) if F.finite(x) and F.finite(xs[0]) else None
            cells.append(html.Td(fmt(d), className="num delta"))
        rows.append(cells)
    return table(header, rows, id="compare-table")


def validation_tables(c: dict):
    """The comparison with a measured log: its source, the alignment and the metrics of every signal."""
    src = c.get("source") or {}
    al = c.get("alignment") or {}
    g = al.get("global") or {}
    info = [["file", src.get("file", "-").rsplit("/", 1)[-1]], ["format", src.get("format", "-")],
            ["samples", fmt(src.get("n_samples"))], ["duration [s]", fmt(src.get("duration_s"))],
            ["cycle simulated", c.get("cycle")], ["filter", c.get("filter") or "none"],
            ["global offset [s]", html.Td(fmt(g.get("offset_s")), **{"data-key": "offset_s"})],
            ["correlation", fmt(g.get("correlation"))]]
    parts = [table(["log", ""], info, id="val-source")]
    if src.get("warnings"):
        parts.append(html.Ul([html.Li(w) for w in src["warnings"]], className="warn"))
    segs = al.get("segments") or []
    if segs:
        parts.append(html.H4("per-segment alignment"))
        parts.append(table(["segment", "offset [s]", "correlation", "method", "note"],
                           [[s.get("name"), fmt(s.get("offset_s")), fmt(s.get("correlation")), s.get("method"),
                             s.get("note") or ""] for s in segs]))
    cols = [("n_samples", "samples"), ("mae", "MAE"), ("rmse", "RMSE"), ("mape_pct", "MAPE [%]"), ("r2", "R²"),
            ("mean_error", "bias"), ("mean_error_pct", "% error of the means"), ("error_min", "error min"),
            ("error_max", "error max"), ("trace_miss_pct", "trace miss [%]")]
    rows = []
    for name, s in (c.get("signals") or {}).items():
        rows.append([html.Td(name)] + [html.Td(fmt(s.get(k)), className="num", **{"data-key": f"{name}.{k}"})
                                       for k, _ in cols])
    parts.append(html.H4("per signal (error = simulated − measured; in the signal's unit)"))
    parts.append(table(["signal"] + [c for _, c in cols], rows, id="val-signals"))
    return html.Div(parts)
