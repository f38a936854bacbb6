"""The result views: the run picker and the tabs on the right, and each tab's view of the selected run
(summary with the speed trace, time series, operating points, SOC & mode, energy audit, the event's
figures); the plots the server refines when zoomed. Compare is :mod:`.compare`'s; the Vehicle,
Validation and Downloads tabs are static parts of the page, only shown or hidden here."""
from __future__ import annotations

from dash import Input, Output, State, ctx, dcc, html, no_update

from . import compare
from . import figures as F
from . import views as V
from .page import autorange, zoomable
from .sessions import MAX_RUNS_PER_SESSION

DEFAULT_CHANNELS = ["speed_mph", "soc", "engine_power_kw", "motor_mech_power_kw"]
TABS = [("editor", "Vehicle"), ("summary", "Summary"), ("timeseries", "Time series"), ("maps", "Operating points"),
        ("soc", "SOC & mode"), ("audit", "Energy audit"), ("event", "Event"), ("compare", "Compare"),
        ("validation", "Validation"), ("downloads", "Downloads")]
STATIC_TABS = ("editor", "validation", "downloads")
GRAPH_CONFIG = {"displaylogo": False}


def header() -> list:
    """The run to look at (each run of the page, newest first), how many are kept, and the tabs."""
    return [
        html.Div([html.Span("run: ", className="note"),
                  dcc.Dropdown(id="run-select", options=[], value=None, placeholder="no runs yet", clearable=False,
                               style={"width": "520px", "display": "inline-block", "verticalAlign": "middle"}),
                  html.Span(id="runs-info", className="note", style={"marginLeft": "10px"})]),
        dcc.Tabs(id="tabs", value="editor", children=[dcc.Tab(label=lab, value=v) for v, lab in TABS])]


def speed_fig(run, rng=None):
    return F.speed(run.timeseries, x_range=rng, title=f"{run.label}: speed against target")


def soc_fig(run, rng=None):
    return F.soc_mode(run.timeseries, x_range=rng, title=f"{run.label}: SOC and mode",
                      segments=run.payload.get("segments"))


def render(tab, s, run, channels, compare_sel):
    """The view of tab ``tab`` for run ``run`` of session ``s``."""
    if run is None:
        return html.P("No runs yet: set up the vehicle and the event on the left and press Run.", className="note")
    if tab == "compare":
        return compare.view(s, compare_sel)
    if tab == "event":
        return _event_view(run)
    if tab == "summary":
        return _summary_view(run)
    if run.timeseries is None:
        return html.P("This run has no time series (the 4-cycle gives its table only: see Event).",
                      className="note")
    if tab == "timeseries":
        return _timeseries_view(run, channels)
    if tab == "maps":
        return _maps_view(run)
    if tab == "soc":
        return zoomable("soc-graph", soc_fig(run))
    if tab == "audit":
        a = run.payload.get("audit")
        return html.Div([dcc.Graph(id="sankey", figure=F.sankey(a, title=f"{run.label}: energy flow [kWh]"),
                                   config=GRAPH_CONFIG), V.audit_tables(a)])
    return html.P(f"unknown view {tab!r}", className="note")


def _event_view(run):
    figs = run.payload.get("figures")
    if run.kind == "performance":
        return V.performance_view(run, figs)
    if run.kind == "eec":
        return V.eec_view(run, figs)
    if run.kind == "four_cycle":
        return V.four_cycle_view(figs)
    return html.P("A drive-cycle run: its figures are in Summary.", className="note")


def _summary_view(run):
    if run.timeseries is None:
        return V.summary_view(run)
    return html.Div([html.Div(V.summary_view(run), className="col", style={"flex": "0 0 430px"}),
                     html.Div(zoomable("speed-graph", speed_fig(run)), className="col")], className="cols")


def _timeseries_view(run, channels):
    df = run.timeseries
    cols = [c for c in df.columns if c != "time_s"]
    chosen = [c for c in (channels or DEFAULT_CHANNELS) if c in cols] or cols[:2]
    return html.Div([
        dcc.Dropdown(id="ts-channels-dd", options=cols, value=chosen, multi=True, placeholder="pick channels"),
        html.P(f"{len(df)} samples per channel; the view is reduced to at most {2 * F.VIEW_BUCKETS} points "
               "a line (min-max per bucket) and refined when you zoom.", className="note"),
        zoomable("ts-graph", F.timeseries([(run.label, df)], chosen))])


def _maps_view(run):
    df, veh = run.timeseries, run.payload["vehicle"]
    dt = run.payload.get("output_dt_s") or 0.1
    return html.Div([dcc.Graph(id="engine-map", figure=F.engine_map(df, veh, dt), config=GRAPH_CONFIG),
                     dcc.Graph(id="motor-map", figure=F.motor_map(df, veh, dt), config=GRAPH_CONFIG)],
                    className="maps")


def register(gui):
    """The tabs' view, the time series' channels and zoom, the zoom of the speed and SOC plots."""
    app = gui.app

    @app.callback(Output("view", "children"), Output("editor-container", "style"),
                  Output("validation-container", "style"), Output("downloads-container", "style"),
                  Output("runs-info", "children"),
                  Input("tabs", "value"), Input("run-select", "value"), Input("runs-version", "data"),
                  State("session", "data"), State("ts-channels", "data"), State("compare-sel", "data"))
    def view(tab, run_id, _version, sid, channels, compare_sel):
        s = gui.session(sid)
        hide, showit = {"display": "none"}, {}
        styles = [showit if tab == t else hide for t in STATIC_TABS]
        info = (f"{len(s.runs)} of at most {MAX_RUNS_PER_SESSION} runs kept"
                + (f"; {s.dropped} older dropped" if s.dropped else "")) if s.runs else ""
        if tab in STATIC_TABS:
            return [], *styles, info
        run = gui.selected_run(s, run_id)
        return render(tab, s, run, channels, compare_sel), *styles, info

    @app.callback(Output("ts-graph", "figure"), Output("ts-channels", "data"),
                  Input("ts-channels-dd", "value"), Input("ts-graph-zoom", "data"),
                  State("session", "data"), State("run-select", "value"), prevent_initial_call=True)
    def ts_update(channels, relayout, sid, run_id):
        s = gui.session(sid)
        run = gui.selected_run(s, run_id)
        if run is None or run.timeseries is None:
            return no_update, no_update
        rng = F.x_range_from_relayout(relayout)
        if ctx.triggered_id == "ts-graph-zoom" and rng is None and not autorange(relayout):
            return no_update, no_update
        return F.timeseries([(run.label, run.timeseries)], channels, x_range=rng), channels

    for gid, builder in (("speed-graph", speed_fig), ("soc-graph", soc_fig)):
        _register_zoom(gui, gid, builder)


def _register_zoom(gui, gid, builder):
    """Plot ``gid`` of the selected run drawn again by ``builder(run, x_range)`` when zoomed."""
    @gui.app.callback(Output(gid, "figure"), Input(f"{gid}-zoom", "data"), State("session", "data"),
                      State("run-select", "value"), prevent_initial_call=True)
    def zoom(relayout, sid, run_id):
        s = gui.session(sid)
        run = gui.selected_run(s, run_id)
        rng = F.x_range_from_relayout(relayout)
        if run is None or run.timeseries is None or (rng is None and not autorange(relayout)):
            return no_update
        return builder(run, rng)
