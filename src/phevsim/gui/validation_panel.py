"""The Validation tab: the measured log, its channel map and a CAN log's DBC uploaded, the options of
the comparison, Compare (a job: :mod:`.run_panel`), and its result: the tables of every compared signal
and a plot of one signal measured against simulated (refined when zoomed)."""
from __future__ import annotations

from dash import Input, Output, State, ctx, dcc, html, no_update

from ..errors import InputError
from . import figures as F
from . import views as V
from .page import autorange, clean_msg, field, upload, zoomable
from .sessions import UploadError

UPLOADS = ("log", "map", "dbc")


def panel(cycle_opts: list) -> html.Div:
    """The tab (hidden until chosen)."""
    return html.Div(id="validation-container", style={"display": "none"}, children=[
        html.P("Compare the vehicle as set on the left with a measured log: upload the log (CSV, MDF, or a CAN "
               "log with its DBC) and its channel map (YAML); the log is aligned with the simulated cycle by "
               "cross-correlating speed, then every mapped signal is compared.", className="note"),
        html.Div([html.Div([upload("val-log-upload", "measured log (.csv, .mf4, .mdf, .blf, .asc, .log)"),
                            upload("val-map-upload", "channel map (.yaml)", ".yaml,.yml"),
                            upload("val-dbc-upload", "DBC for a CAN log (.dbc)", ".dbc")], className="col"),
                  html.Div([
                      field("cycle simulated", dcc.Dropdown(id="val-cycle", options=cycle_opts, value="eec",
                                                            clearable=False, style={"width": "220px"})),
                      field("alignment", dcc.Dropdown(id="val-segments", clearable=False, value="auto",
                                                      options=["auto", "global", "none", "cycle", "eec"],
                                                      style={"width": "220px"})),
                      field("filter (e.g. moving_average:21)", dcc.Input(id="val-filter", type="text", value="")),
                      field("offset [s] (empty: found by correlation)",
                            dcc.Input(id="val-offset", type="text", value="")),
                      field("initial SOC (empty: the event's)", dcc.Input(id="val-soc0", type="text", value="")),
                      html.Button("Compare", id="val-run", n_clicks=0, className="primary"),
                      html.Div(id="val-msg", className="err")], className="col")], className="cols"),
        html.Div(id="val-result")])


def register(gui):
    """The three uploads, the result shown when a comparison has finished, the plot's signal and zoom."""
    app = gui.app
    for kind in UPLOADS:
        _register_upload(gui, kind)

    @app.callback(Output("val-result", "children"), Input("validation-version", "data"), State("session", "data"))
    def validation_result(_v, sid):
        c = gui.session(sid).validation
        if not c:
            return html.P("no comparison yet", className="note")
        sigs = list(c["comparison"]["signals"])
        first = "speed_mps" if "speed_mps" in sigs else (sigs[0] if sigs else None)
        return html.Div([
            html.H3(f"{c['vehicle']} against the measured log"), V.validation_tables(c["comparison"]),
            field("signal", dcc.Dropdown(id="val-signal", options=sigs, value=first, clearable=False,
                                         style={"width": "260px"})),
            zoomable("val-graph", F.measured_vs_simulated(c["simulated"], c["measured"], first)
                     if first else F.empty("no signal in common"))])

    @app.callback(Output("val-graph", "figure"), Input("val-signal", "value"), Input("val-graph-zoom", "data"),
                  State("session", "data"), prevent_initial_call=True)
    def validation_graph(signal, relayout, sid):
        c = gui.session(sid).validation
        if not c or not signal:
            return no_update
        rng = F.x_range_from_relayout(relayout)
        if ctx.triggered_id == "val-graph-zoom" and rng is None and not autorange(relayout):
            return no_update
        return F.measured_vs_simulated(c["simulated"], c["measured"], signal, x_range=rng)


def _register_upload(gui, kind):
    """The upload of the log, the map (checked at once) or the DBC: kept in the session's folder."""
    @gui.app.callback(Output(f"val-{kind}-upload-msg", "children"), Output(f"val-{kind}-upload-msg", "className"),
                      Output(f"val-{kind}-upload", "contents"),
                      Input(f"val-{kind}-upload", "contents"), State(f"val-{kind}-upload", "filename"),
                      State("session", "data"), prevent_initial_call=True)
    def validation_upload(contents, filename, sid):
        if contents is None:
            return no_update, no_update, no_update
        s = gui.session(sid)
        try:
            token, path = gui.store.save_upload(sid, contents, filename, "validation")
        except UploadError as e:
            return str(e), "err", None
        if kind == "map":
            from ..validation import load_channel_map
            try:
                load_channel_map(path)
            except InputError as e:
                return clean_msg(e, s.folder), "err", None
        s.validation_files[kind] = token
        return f"{filename}: {path.stat().st_size / 1e6:.2f} MB uploaded", "ok", None
