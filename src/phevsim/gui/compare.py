"""The Compare tab: two or more runs of the page, their time series overlaid on one plot (refined when
zoomed) and every figure of each run with its difference from the first (:func:`.views.differences_table`)."""
from __future__ import annotations

from dash import Input, Output, State, ctx, dcc, html, no_update

from . import figures as F
from . import views as V
from .page import autorange, zoomable


def compare_fig(runs, channels, rng):
    return F.timeseries([(r.label, r.timeseries) for r in runs], channels or ["speed_mph"], x_range=rng)


def _table(runs):
    return V.differences_table(runs) if len(runs) >= 2 else html.P("pick two or more runs", className="note")


def view(s, sel):
    """The tab for session ``s``, with the runs and channels picked before (``sel``; default: the last
    two runs, speed and SOC)."""
    runs = list(s.runs.values())
    opts = [{"label": r.label, "value": r.id} for r in runs]
    chosen = [i for i in ((sel or {}).get("runs") or []) if i in s.runs] or [r.id for r in runs[-2:]]
    channels = (sel or {}).get("channels") or ["speed_mph", "soc"]
    with_ts = [r for r in runs if r.timeseries is not None]
    cols = sorted({c for r in with_ts for c in r.timeseries.columns if c != "time_s"})
    picked = [s.runs[i] for i in chosen]
    return html.Div([
        html.P("Pick two or more runs of this page: their time series overlay on the same plots, and the table "
               "gives every figure of each run with its difference from the first.", className="note"),
        dcc.Checklist(id="compare-runs", options=opts, value=chosen, labelStyle={"display": "block"}),
        dcc.Dropdown(id="compare-channels", options=cols, value=channels, multi=True),
        zoomable("compare-graph", compare_fig(picked, channels, None)),
        html.Div(id="compare-table", children=_table(picked))])


def register(gui):
    """The runs or channels picked (the plot, the table and the choice kept for the next visit), and the
    plot's zoom."""
    @gui.app.callback(Output("compare-graph", "figure"), Output("compare-table", "children"),
                      Output("compare-sel", "data"),
                      Input("compare-runs", "value"), Input("compare-channels", "value"),
                      Input("compare-graph-zoom", "data"), State("session", "data"), prevent_initial_call=True)
    def compare_update(run_ids, channels, relayout, sid):
        s = gui.session(sid)
        runs = [s.runs[i] for i in (run_ids or []) if i in s.runs]
        rng = F.x_range_from_relayout(relayout)
        if ctx.triggered_id == "compare-graph-zoom":
            if rng is None and not autorange(relayout):
                return no_update, no_update, no_update
            return compare_fig(runs, channels, rng), no_update, no_update
        return compare_fig(runs, channels, None), _table(runs), {"runs": run_ids, "channels": channels}
