"""The Dash application of ``phevsim gui``: the layout and every callback.

:class:`Gui` holds the three parts of a server: the Dash app, the pool of worker processes that run
the simulations (:mod:`.jobs`) and the sessions with their runs and uploads (:mod:`.sessions`).
"""
from __future__ import annotations

import functools
import io
import math
import re
from pathlib import Path

import yaml
from dash import ALL, Dash, Input, Output, State, ctx, dcc, html, no_update

from .. import config as cfgmod
from .. import cycles as cycmod
from ..errors import InputError
from ..simulate import load_vehicle
from . import editor as ed
from . import figures as F
from . import jobs
from . import views as V
from .sessions import MAX_RUNS_PER_SESSION, MAX_UPLOAD_BYTES, SessionStore, UploadError

POLL_FAST_MS, POLL_FAST_S = 100, 3.0  # how often a page asks for its job's progress: every 0.1 s for 3 s,
POLL_MS = 400                         # then every 0.4 s
DEFAULT_CHANNELS = ["speed_mph", "soc", "engine_power_kw", "motor_mech_power_kw"]
EVENTS = [("cycle", "Drive cycle"), ("performance", "Performance events"), ("eec", "E&EC event"),
          ("four_cycle", "4-cycle")]
TABS = [("editor", "Vehicle"), ("summary", "Summary"), ("timeseries", "Time series"), ("maps", "Operating points"),
        ("soc", "SOC & mode"), ("audit", "Energy audit"), ("event", "Event"), ("compare", "Compare"),
        ("validation", "Validation"), ("downloads", "Downloads")]
STATIC_TABS = ("editor", "validation", "downloads")
# inputs whose errors are shown beside them, and the option names the library's messages start with
FIELD_ERRORS = ("soc0", "dt", "output-dt", "cycle", "cycle-fault", "perf-launch", "eec-fault", "eec-uf")
OPTION_FIELDS = {"--soc0": "soc0", "--dt": "dt", "--output-dt": "output-dt", "--launch-target-mph": "perf-launch",
                 "--speed-unit": "cycle", "--uf": "eec-uf", "--factors": "eec-uf",
                 # the Python API's messages name its arguments
                 "soc0": "soc0", "dt_s": "dt", "output_dt_s": "output-dt", "launch_target_mph": "perf-launch",
                 "speed_unit": "cycle"}

CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 0; color: #222;
       font-size: 14px; background: #f6f7f9; }
header { background: #1d3557; color: #fff; padding: 8px 16px; display: flex; align-items: baseline; gap: 16px; }
header h1 { font-size: 20px; margin: 0; }
header .info { font-size: 12px; opacity: 0.85; }
.main { display: flex; gap: 12px; padding: 10px; align-items: flex-start; }
.left { width: 340px; flex: none; background: #fff; border: 1px solid #dde; border-radius: 6px; padding: 10px 12px; }
.right { flex: 1; min-width: 0; background: #fff; border: 1px solid #dde; border-radius: 6px; padding: 8px 12px; }
.left h2 { font-size: 15px; margin: 12px 0 6px; border-bottom: 1px solid #ddd; }
.field { margin: 5px 0; }
.field label { display: block; font-size: 12px; color: #444; }
.field input[type=text] { width: 150px; padding: 3px 5px; }
.err { color: #b00020; font-size: 12px; white-space: normal; }
.err:empty { display: none; }
.ok { color: #1b7a1b; font-size: 12px; }
.note { color: #555; font-size: 12px; }
.upload { border: 1px dashed #889; border-radius: 5px; padding: 6px; text-align: center; cursor: pointer;
          font-size: 12px; color: #335; background: #fafbff; }
button { padding: 5px 14px; margin-right: 6px; border-radius: 4px; border: 1px solid #669; background: #eef;
         cursor: pointer; }
button.primary { background: #1d3557; color: #fff; border-color: #1d3557; }
button:disabled { opacity: 0.45; cursor: default; }
progress { width: 100%; height: 14px; }
.tbl { border-collapse: collapse; font-size: 13px; margin: 6px 0 14px; }
.tbl th, .tbl td { border: 1px solid #d4d7de; padding: 2px 7px; }
.tbl th { background: #eef1f5; text-align: left; }
.tbl td.num { text-align: right; font-variant-numeric: tabular-nums; }
.cols { display: flex; gap: 18px; flex-wrap: wrap; align-items: flex-start; }
.col { flex: 1; min-width: 320px; }
.param-row { display: grid; grid-template-columns: 250px 190px 70px 150px 1fr; gap: 6px; align-items: start;
             padding: 2px 0; border-bottom: 1px dotted #eee; }
.param-row.edited code { background: #fff3c4; }
.param-row.bad code { background: #ffd9d9; }
.param-row input[type=text] { width: 180px; padding: 2px 4px; font-family: monospace; }
.param-row .desc { font-size: 12px; color: #555; }
.param-row .err { grid-column: 2 / 6; }
.warn { color: #8a5a00; font-size: 12px; }
"""

INDEX = """<!DOCTYPE html>
<html lang="en"><head>{%metas%}<title>{%title%}</title>{%favicon%}{%css%}<style>""" + CSS + """</style></head>
<body>{%app_entry%}<footer>{%config%}{%scripts%}{%renderer%}</footer></body></html>"""

# An upload over the limit is refused by the browser before it is read (dcc.Upload max_size); this
# small listener puts the message beside that upload (dcc.Upload reports nothing for a refused file).
UPLOAD_LIMIT_JS = """
function(sid) {
    if (window._phevsimUploadLimit) { return window.dash_clientside.no_update; }
    window._phevsimUploadLimit = true;
    const limit = %d;
    function check(ev, files) {
        const box = ev.target && ev.target.closest ? ev.target.closest('[data-upload-msg]') : null;
        if (!box || !files) { return; }
        for (const f of files) {
            if (f.size > limit) {
                const mb = (f.size / 1e6).toFixed(1);
                window.dash_clientside.set_props(box.getAttribute('data-upload-msg'), {
                    children: f.name + ': ' + mb + ' MB, over the ' + (limit / 1e6) +
                              ' MB upload limit; nothing was uploaded', className: 'err'});
            }
        }
    }
    document.addEventListener('change', ev => check(ev, ev.target.files), true);
    document.addEventListener('drop', ev => check(ev, ev.dataTransfer && ev.dataTransfer.files), true);
    return window.dash_clientside.no_update;
}
""" % MAX_UPLOAD_BYTES


# Plots whose view is refined on the server when zoomed. Their relayout events pass through this filter
# first: only a change of the time range (or back to the whole range) asks the server, so that the
# resize events plotly sends after a new figure cannot overtake (and so cancel) a zoom's answer.
ZOOMABLE = ("ts-graph", "speed-graph", "soc-graph", "compare-graph", "val-graph")
ZOOM_FILTER_JS = """
function(r) {
    if (r) {
        for (const k of Object.keys(r)) {
            if (k.startsWith('xaxis') && (k.endsWith('.range') || k.endsWith('.range[0]') || k.endsWith('.autorange'))) {
                return r;
            }
        }
    }
    return window.dash_clientside.no_update;
}
"""


def zoomable(gid: str, figure) -> html.Div:
    """A plot whose view the server refines on zoom (see :data:`ZOOMABLE`)."""
    return html.Div([dcc.Graph(id=gid, figure=figure, config={"displaylogo": False}), dcc.Store(id=f"{gid}-zoom")])


@functools.lru_cache(maxsize=1)
def _eec_duration_s() -> float:
    return cycmod.load_cycle("eec").duration_s


def _clean_msg(msg: str, folder: Path) -> str:
    """A message without the server's temporary folder in the file names it gives."""
    msg = " ".join(str(msg).split())
    return re.sub(re.escape(str(folder)) + r"/[a-z]+/", "", msg)


def _field(label, component, err_id=None, style=None, id=None):
    kids = [html.Label(label), component]
    if err_id:
        kids.append(html.Div(id=err_id, className="err"))
    kw = {"id": id} if id else {}
    return html.Div(kids, className="field", style=style, **kw)


def _upload(id_, text, accept=None):
    msg = f"{id_}-msg"
    return html.Div([dcc.Upload(id=id_, children=html.Div(text), className="upload", max_size=MAX_UPLOAD_BYTES,
                                accept=accept),
                     html.Div(id=msg, className="note")], **{"data-upload-msg": msg})


def _param_input(row: dict, text: str):
    pid = {"type": "param", "path": row["path"]}
    opts = ed.choices(row)
    if opts:
        return dcc.Dropdown(id=pid, options=[{"label": o, "value": o} for o in opts], value=text, clearable=False,
                            style={"width": "180px", "fontSize": "13px"})
    return dcc.Input(id=pid, type="text", value=text, debounce=True, spellCheck=False,
                     placeholder="null" if "None" in row["type"] else None)


MAX_FILTERED_ROWS = 80   # a filter shows at most this many fields at once


def editor_rows(rows: list[dict], shown: dict, edits: dict, errors: dict) -> list:
    """The editor's rows for catalogue ``rows``: the text shown (the user's own where edited), unit,
    range, description and the error beside it."""
    out = []
    for r in rows:
        p = r["path"]
        text = edits.get(p, shown.get(p, ed.show(r.get("value"), r)))
        cls = "param-row bad" if p in errors else "param-row edited" if p in edits else "param-row"
        out.append(html.Div([
            html.Code(p, title=f"type {r['type']}; default {ed.show(r.get('default'), r) or 'null'}"),
            _param_input(r, text), html.Span(r["unit"] if r["unit"] != "-" else ""),
            html.Span(ed.range_text(r), className="note"), html.Span(r["description"], className="desc"),
            html.Div(errors.get(p, ""), id={"type": "param-error", "path": p}, className="err")],
            className=cls, id={"type": "param-row", "path": p}))
    return out


def select_rows(rows: list[dict], section: str, query: str | None) -> tuple[list[dict], str]:
    """The catalogue rows the editor shows: those whose path holds ``query`` (any section), else the
    rows of ``section``; and a note on what is shown."""
    q = (query or "").strip().lower()
    if q:
        hits = [r for r in rows if q in r["path"].lower() or q in (r["description"] or "").lower()]
        note = f"{len(hits)} field(s) match {q!r}" + (f"; the first {MAX_FILTERED_ROWS} shown"
                                                       if len(hits) > MAX_FILTERED_ROWS else "")
        return hits[:MAX_FILTERED_ROWS], note
    sel = [r for r in rows if ed.section_of(r["path"]) == section]
    return sel, f"{section}: {len(sel)} field(s)"


def editor_panel(cfg, section: str = "chassis") -> html.Div:
    rows = ed.catalogue(cfg)
    counts: dict[str, int] = {}
    for r in rows:
        counts[ed.section_of(r["path"])] = counts.get(ed.section_of(r["path"]), 0) + 1
    opts = [{"label": f"{sec} ({counts[sec]})", "value": sec} for sec in ed.sections() if counts.get(sec)]
    sel, note = select_rows(rows, section, None)
    return html.Div([
        html.P("Every parameter of the vehicle, by section, with its unit, allowed range and meaning. A field you "
               "change is marked; a value that is not allowed gets its error beside it, and the vehicle cannot run "
               "until it is fixed. Lists are written [1, 2, 3]; an empty optional field is null.", className="note"),
        html.Div([dcc.Dropdown(id="editor-section", options=opts, value=section, clearable=False,
                               style={"width": "260px", "display": "inline-block", "verticalAlign": "middle"}),
                  dcc.Input(id="editor-filter", type="text", placeholder="or find fields (e.g. mass, motor.)",
                            debounce=True, style={"marginLeft": "12px", "width": "260px"}),
                  html.Span(note, id="editor-note", className="note", style={"marginLeft": "10px"})]),
        html.Div(editor_rows(sel, {}, {}, {}), id="editor-rows")])


class Gui:
    """A phevsim GUI server's parts: ``app`` (Dash), ``pool`` (worker processes), ``store`` (sessions)."""

    def __init__(self, workers: int = 2, store: SessionStore | None = None):
        self.pool = jobs.WorkerPool(workers)
        self.store = store or SessionStore(on_drop=self.pool.cancel_session)
        if self.store.on_drop is None:
            self.store.on_drop = self.pool.cancel_session
        self.app = Dash(__name__, title="phevsim", suppress_callback_exceptions=True, update_title=None,
                        assets_ignore=".*")
        self.app.index_string = INDEX
        # a callback request carries at most one upload (100 MB, base64: 4/3) and its other arguments
        self.app.server.config["MAX_CONTENT_LENGTH"] = int(MAX_UPLOAD_BYTES * 4 / 3) + 8 * 2**20
        self.app.layout = self.layout
        self._closed = False
        self._register()

    def close(self):
        if self._closed:
            return
        self._closed = True
        self.pool.shutdown()
        self.store.cleanup()

    # --------------------------------------------------------------------------------- layout
    def layout(self):
        sid = self.store.new_id()
        self.store.get(sid)
        cfg = load_vehicle(cfgmod.DEFAULT_VEHICLE)
        presets = cfgmod.preset_names()
        from ..metrics import UTILITY_FACTORS
        import importlib.resources as res
        factors = list(yaml.safe_load(res.files("phevsim").joinpath("data", "energy_factors.yaml").read_text()))
        cycle_opts = [{"label": n, "value": n} for n in cycmod.names() if n != "performance"]
        left = html.Div([
            html.H2("Vehicle"),
            _field("preset or uploaded file", dcc.Dropdown(id="vehicle-preset", clearable=False,
                                                           options=[{"label": p, "value": p} for p in presets],
                                                           value=cfgmod.DEFAULT_VEHICLE)),
            _upload("vehicle-upload", "drop or click: a vehicle YAML", ".yaml,.yml,.txt"),
            html.Div(id="vehicle-status", className="note"),
            html.Button("Reset edits", id="reset-edits", n_clicks=0, style={"marginTop": "4px"}),
            html.H2("Event"),
            dcc.RadioItems(id="event", options=[{"label": lab, "value": v} for v, lab in EVENTS], value="cycle",
                           labelStyle={"display": "block"}),
            html.Div(id="panel-cycle", children=[
                _field("drive cycle", dcc.Dropdown(id="cycle-name", options=cycle_opts, value="udds", clearable=False),
                       "cycle-error"),
                _upload("cycle-upload", "drop or click: a cycle CSV (time_s, speed_mps | speed_mph | speed_kmh)",
                        ".csv,.txt"),
                _field("speed unit of a bare 'speed' column", dcc.Dropdown(
                    id="speed-unit", options=[{"label": u, "value": u} for u in ("mps", "mph", "kmh")], value=None,
                    placeholder="from the column name")),
                _field("motor fault (inverter@T, inverter@T1..T2, inverter@T!)",
                       dcc.Input(id="cycle-fault", type="text", value="", debounce=True), "cycle-fault-error"),
            ]),
            html.Div(id="panel-performance", style={"display": "none"}, children=[
                _field("mode", dcc.RadioItems(id="perf-mode", value="hybrid", inline=True,
                                              options=[{"label": m, "value": m} for m in ("hybrid", "motor", "engine")])),
                dcc.Checklist(id="perf-traction", options=[{"label": " tyre traction limit", "value": "on"}], value=[]),
                _field("launch target [mph]", dcc.Input(id="perf-launch", type="text", value="70", debounce=True),
                       "perf-launch-error"),
            ]),
            html.Div(id="panel-eec", style={"display": "none"}, children=[
                dcc.Checklist(id="eec-trailer", options=[{"label": " emissions trailer", "value": "on"}], value=["on"]),
                _field("motor fault (inverter@T, inverter@T1..T2, inverter@T!)",
                       dcc.Input(id="eec-fault", type="text", value="", debounce=True), "eec-fault-error"),
                _field("utility factor curve", dcc.Dropdown(id="eec-uf", options=list(UTILITY_FACTORS), value="fleet",
                                                            clearable=False), "eec-uf-error"),
                _field("well-to-wheel factors", dcc.Dropdown(id="eec-factors", options=factors,
                                                             value="ecocar_reference", clearable=False)),
                html.Div(f"from 100 % SOC, {_eec_duration_s():,.0f} s at the time step below".replace(",", " "),
                         className="note"),
            ]),
            html.Div(id="panel-four_cycle", style={"display": "none"}, children=[
                html.Div("505, HWFET, US06 city and highway, CD from 90 % SOC and CS", className="note")]),
            _field("initial SOC (0-1)", dcc.Input(id="soc0", type="text", value="0.9", debounce=True), "soc0-error",
                   id="row-soc0"),
            _field("time step [s]", dcc.Input(id="dt", type="text", value="0.01", debounce=True), "dt-error"),
            _field("output interval [s] (empty: the multiple of the step nearest 0.1 s)",
                   dcc.Input(id="output-dt", type="text", value="", debounce=True), "output-dt-error",
                   id="row-output-dt"),
            html.Div([html.Button("Run", id="run", n_clicks=0, className="primary"),
                      html.Button("Cancel", id="cancel", n_clicks=0, disabled=True)], style={"marginTop": "8px"}),
            html.Div(id="run-error", className="err"),
            html.Progress(id="progress", max=1, value=0, style={"marginTop": "6px"}),
            html.Div(id="status", className="note"),
        ], className="left")
        validation = html.Div(id="validation-container", style={"display": "none"}, children=[
            html.P("Compare the vehicle as set on the left with a measured log: upload the log (CSV, MDF, or a CAN "
                   "log with its DBC) and its channel map (YAML); the log is aligned with the simulated cycle by "
                   "cross-correlating speed, then every mapped signal is compared.", className="note"),
            html.Div([html.Div([_upload("val-log-upload", "measured log (.csv, .mf4, .mdf, .blf, .asc, .log)"),
                                _upload("val-map-upload", "channel map (.yaml)", ".yaml,.yml"),
                                _upload("val-dbc-upload", "DBC for a CAN log (.dbc)", ".dbc")], className="col"),
                      html.Div([
                          _field("cycle simulated", dcc.Dropdown(id="val-cycle", options=cycle_opts, value="eec",
                                                                 clearable=False, style={"width": "220px"})),
                          _field("alignment", dcc.Dropdown(id="val-segments", clearable=False, value="auto",
                                                           options=["auto", "global", "none", "cycle", "eec"],
                                                           style={"width": "220px"})),
                          _field("filter (e.g. moving_average:21)", dcc.Input(id="val-filter", type="text", value="")),
                          _field("offset [s] (empty: found by correlation)",
                                 dcc.Input(id="val-offset", type="text", value="")),
                          _field("initial SOC (empty: the event's)", dcc.Input(id="val-soc0", type="text", value="")),
                          html.Button("Compare", id="val-run", n_clicks=0, className="primary"),
                          html.Div(id="val-msg", className="err")], className="col")], className="cols"),
            html.Div(id="val-result")])
        downloads = html.Div(id="downloads-container", style={"display": "none"}, children=[
            html.H3("Downloads"),
            html.P("The time series of the run selected above, as CSV or Parquet (SI units, the unit in each column's "
                   "name):", className="note"),
            html.Button("time series (CSV)", id="dl-csv-btn", n_clicks=0),
            html.Button("time series (Parquet)", id="dl-parquet-btn", n_clicks=0),
            html.Div(id="dl-ts-msg", className="err"),
            html.P("The vehicle as edited, fully resolved: a YAML file the command line accepts "
                   "(phevsim run --vehicle FILE.yaml):", className="note"),
            html.Button("vehicle (YAML)", id="dl-vehicle-btn", n_clicks=0),
            html.Div(id="dl-vehicle-msg", className="err"),
            html.P("The HTML validation report of the vehicle as edited (scoreboard, performance, E&EC, energy audit; "
                   "it runs those events first, some seconds):", className="note"),
            html.Button("build the HTML report", id="report-build", n_clicks=0),
            html.Div(id="report-msg", className="note"),
            dcc.Download(id="dl-ts"), dcc.Download(id="dl-vehicle"), dcc.Download(id="dl-report")])
        right = html.Div([
            html.Div([html.Span("run: ", className="note"),
                      dcc.Dropdown(id="run-select", options=[], value=None, placeholder="no runs yet", clearable=False,
                                   style={"width": "520px", "display": "inline-block", "verticalAlign": "middle"}),
                      html.Span(id="runs-info", className="note", style={"marginLeft": "10px"})]),
            dcc.Tabs(id="tabs", value="editor", children=[dcc.Tab(label=lab, value=v) for v, lab in TABS]),
            html.Div(id="editor-container", children=editor_panel(cfg)),
            validation, downloads,
            html.Div(id="view"),
        ], className="right")
        return html.Div([
            dcc.Store(id="session", data=sid), dcc.Store(id="job", data=None), dcc.Store(id="finished", data=None), dcc.Store(id="runs-version", data=0),
            dcc.Store(id="validation-version", data=0), dcc.Store(id="ts-channels", data=DEFAULT_CHANNELS),
            dcc.Store(id="compare-sel", data=None), dcc.Store(id="upload-js", data=0),
            dcc.Interval(id="poll", interval=POLL_MS, disabled=True),
            html.Header([html.H1("phevsim"), html.Span("plug-in hybrid vehicle simulator", className="info"),
                         html.Span(f"this page's session keeps its last {MAX_RUNS_PER_SESSION} runs "
                                   "(the oldest is dropped first)", className="info")]),
            html.Div([left, right], className="main")])

    # --------------------------------------------------------------------------------- helpers
    def session(self, sid):
        return self.store.get(sid)

    def vehicle_source(self, s) -> tuple[str, str]:
        """(source for load_vehicle, label) of the session's vehicle."""
        v = s.vehicle.get("source") or cfgmod.DEFAULT_VEHICLE
        if v.startswith("upload:"):
            path = self.store.upload_path(s.id, v.split(":", 1)[1])
            if path is None:
                return cfgmod.DEFAULT_VEHICLE, cfgmod.DEFAULT_VEHICLE
            return str(path), path.name
        return v, v

    def current_vehicle(self, s):
        """The session's vehicle as edited (VehicleConfig), or raises InputError naming what is wrong."""
        source, _ = self.vehicle_source(s)
        out = ed.resolve(source, dict(s.vehicle.get("edits") or {}))
        if out["vehicle"] is None:
            bad = sorted(out["errors"])
            raise InputError(out["general"] or f"the vehicle has {len(bad)} field(s) in error ({', '.join(bad[:3])}"
                                                 f"{', ...' if len(bad) > 3 else ''}): fix them in the Vehicle tab")
        return out["vehicle"]

    def run_options(self, s):
        return [{"label": r.label, "value": r.id} for r in reversed(list(s.runs.values()))]

    def selected_run(self, s, run_id):
        if run_id in s.runs:
            return s.runs[run_id]
        return next(reversed(list(s.runs.values())), None) if s.runs else None

    # --------------------------------------------------------------------------------- callbacks
    def _register(self):
        app = self.app
        app.clientside_callback(UPLOAD_LIMIT_JS, Output("upload-js", "data"), Input("session", "data"))
        for gid in ZOOMABLE:
            app.clientside_callback(ZOOM_FILTER_JS, Output(f"{gid}-zoom", "data"), Input(gid, "relayoutData"),
                                    prevent_initial_call=True)

        @app.callback(Output("panel-cycle", "style"), Output("panel-performance", "style"), Output("panel-eec", "style"),
                      Output("panel-four_cycle", "style"), Output("row-soc0", "style"), Output("row-output-dt", "style"),
                      Input("event", "value"))
        def panels(event):
            show = lambda on: {} if on else {"display": "none"}  # noqa: E731
            return (show(event == "cycle"), show(event == "performance"), show(event == "eec"),
                    show(event == "four_cycle"), show(event in ("cycle", "performance")),
                    show(event in ("cycle", "eec")))

        # ---- the vehicle: preset, upload, parameter editor
        @app.callback(Output("vehicle-upload-msg", "children"), Output("vehicle-upload-msg", "className"),
                      Output("vehicle-preset", "options"), Output("vehicle-preset", "value"),
                      Output("vehicle-upload", "contents"),
                      Input("vehicle-upload", "contents"), State("vehicle-upload", "filename"),
                      State("session", "data"), State("vehicle-preset", "options"), prevent_initial_call=True)
        def vehicle_upload(contents, filename, sid, options):
            if contents is None:
                return no_update, no_update, no_update, no_update, no_update
            s = self.session(sid)
            try:
                token, path = self.store.save_upload(sid, contents, filename, "vehicles")
                load_vehicle(str(path))
            except UploadError as e:
                return str(e), "err", no_update, no_update, None
            except InputError as e:
                return _clean_msg(e, s.folder), "err", no_update, no_update, None
            value = f"upload:{token}"
            opts = [o for o in options if not str(o["value"]).startswith("upload:") or o["label"] != f"file: {filename}"]
            opts.append({"label": f"file: {filename}", "value": value})
            return f"{filename}: loaded", "ok", opts, value, None

        param_ids = {"type": "param", "path": ALL}

        @app.callback(Output(param_ids, "value"), Output({"type": "param-error", "path": ALL}, "children"),
                      Output({"type": "param-row", "path": ALL}, "className"), Output("vehicle-status", "children"),
                      Input("vehicle-preset", "value"), Input(param_ids, "value"), Input("reset-edits", "n_clicks"),
                      State(param_ids, "id"), State("session", "data"))
        def edit_vehicle(preset, texts, _reset, ids, sid):
            """Record what was typed into the fields shown, check the vehicle, show each field's error."""
            s = self.session(sid)
            trig = ctx.triggered_id
            paths = [i["path"] for i in ids]
            fresh = not s.vehicle or trig in ("vehicle-preset", "reset-edits") or s.vehicle.get("source") != preset
            if fresh:
                s.vehicle = {"source": preset, "edits": {}, "shown": {}, "errors": {}}
            else:   # a field whose text differs from what the page was given is an edit
                edits, shown = s.vehicle["edits"], s.vehicle["shown"]
                for p, t in zip(paths, texts):
                    if t != edits.get(p, shown.get(p, t)):
                        edits[p] = t
            source, label = self.vehicle_source(s)
            edits = s.vehicle["edits"]
            try:
                out = ed.resolve(source, edits)
            except InputError as e:   # the source itself went bad (it was checked when chosen)
                msg = _clean_msg(e, s.folder)
                return [no_update] * len(ids), [""] * len(ids), ["param-row"] * len(ids), html.Span(msg, className="err")
            shown_cfg = out["vehicle"]
            if shown_cfg is None:
                try:
                    shown_cfg = load_vehicle(source, {p: v for p, v in out["overrides"].items() if p not in out["errors"]})
                except InputError:
                    shown_cfg = out["base"]
            shown = ed.values(shown_cfg)
            s.vehicle["shown"], s.vehicle["errors"] = shown, dict(out["errors"])
            new_vals = [no_update if p in edits else shown.get(p, t) for p, t in zip(paths, texts)]
            errs = [out["errors"].get(p, "") for p in paths]
            cls = ["param-row bad" if p in out["errors"] else "param-row edited" if p in edits else "param-row"
                   for p in paths]
            bad = sorted(out["errors"])
            if out["general"]:
                status = html.Span(out["general"], className="err")
            elif bad:
                status = html.Span(f"{label}: {len(bad)} field(s) in error: {', '.join(bad[:4])}"
                                   f"{', ...' if len(bad) > 4 else ''}", className="err")
            else:
                status = f"{label}" + (f", {len(edits)} field(s) edited" if edits else ", as shipped" if
                                       not source.endswith((".yaml", ".yml", ".txt")) else "")
            return new_vals, errs, cls, status

        @app.callback(Output("editor-rows", "children"), Output("editor-note", "children"),
                      Input("editor-section", "value"), Input("editor-filter", "value"), State("session", "data"),
                      prevent_initial_call=True)
        def editor_section(section, query, sid):
            """The fields of one section, or those a filter finds, with the page's edits and errors."""
            s = self.session(sid)
            source, _ = self.vehicle_source(s)
            v = s.vehicle or {}
            try:
                cfg = load_vehicle(source)
            except InputError as e:
                return html.Span(_clean_msg(e, s.folder), className="err"), ""
            rows, note = select_rows(ed.catalogue(cfg), section, query)
            return editor_rows(rows, v.get("shown", {}), v.get("edits", {}), v.get("errors", {})), note

        # ---- cycle upload
        @app.callback(Output("cycle-upload-msg", "children"), Output("cycle-upload-msg", "className"),
                      Output("cycle-name", "options"), Output("cycle-name", "value"), Output("cycle-upload", "contents"),
                      Input("cycle-upload", "contents"), State("cycle-upload", "filename"), State("speed-unit", "value"),
                      State("session", "data"), State("cycle-name", "options"), prevent_initial_call=True)
        def cycle_upload(contents, filename, unit, sid, options):
            if contents is None:
                return no_update, no_update, no_update, no_update, no_update
            s = self.session(sid)
            try:
                token, path = self.store.save_upload(sid, contents, filename, "cycles")
                c = cycmod.load_cycle(str(path), unit)
            except UploadError as e:
                return str(e), "err", no_update, no_update, None
            except InputError as e:
                return _clean_msg(e, s.folder), "err", no_update, no_update, None
            value = f"upload:{token}"
            opts = [o for o in options if o.get("label") != f"file: {filename}"]
            opts.append({"label": f"file: {filename}", "value": value})
            return (f"{filename}: {c.duration_s:g} s, {c.distance_m / 1000:.2f} km", "ok", opts, value, None)

        # ---- validation uploads
        for kind in ("log", "map", "dbc"):
            self._validation_upload(kind)

        # ---- run, cancel, progress: "start" submits a job, "poll" shows its progress until it has
        # finished, "finish" shows its result; "cancel" stops it. They are apart so that a poll's
        # answer never stands in for a click's.
        def O(id_, prop, dup=True):
            return Output(id_, prop, allow_duplicate=dup)

        def common(dup):
            c = {"job": O("job", "data", dup), "poll": O("poll", "disabled", dup),
                 "interval": O("poll", "interval", dup), "progress": O("progress", "value", dup),
                 "status": O("status", "children", dup), "run_disabled": O("run", "disabled", dup),
                 "cancel_disabled": O("cancel", "disabled", dup), "report_disabled": O("report-build", "disabled", dup),
                 "val_disabled": O("val-run", "disabled", dup), "report_msg": O("report-msg", "children", dup),
                 "val_msg": O("val-msg", "children", dup), "run_error": O("run-error", "children", dup)}
            for f in FIELD_ERRORS:
                c[f"err:{f}"] = O(f"{f}-error", "children", dup)
            return c

        start_outs = common(False)
        finish_outs = {**common(True), "runs_version": O("runs-version", "data", False),
                       "run_options": O("run-select", "options", False), "run_value": O("run-select", "value", False),
                       "report": O("dl-report", "data", False), "val_version": O("validation-version", "data", False),
                       "tab": O("tabs", "value", False)}
        states = {"sid": State("session", "data"), "event": State("event", "value"), "cycle": State("cycle-name", "value"),
                  "speed_unit": State("speed-unit", "value"), "soc0": State("soc0", "value"), "dt": State("dt", "value"),
                  "output_dt": State("output-dt", "value"), "cycle_fault": State("cycle-fault", "value"),
                  "perf_mode": State("perf-mode", "value"), "perf_traction": State("perf-traction", "value"),
                  "perf_launch": State("perf-launch", "value"), "eec_trailer": State("eec-trailer", "value"),
                  "eec_fault": State("eec-fault", "value"), "eec_uf": State("eec-uf", "value"),
                  "eec_factors": State("eec-factors", "value"), "val_cycle": State("val-cycle", "value"),
                  "val_segments": State("val-segments", "value"), "val_filter": State("val-filter", "value"),
                  "val_offset": State("val-offset", "value"), "val_soc0": State("val-soc0", "value")}

        @app.callback(output=start_outs, inputs={"run": Input("run", "n_clicks"), "report": Input("report-build", "n_clicks"),
                                                 "validate": Input("val-run", "n_clicks")},
                      state=states, prevent_initial_call=True)
        def start(run, report, validate, **st):
            out = {k: no_update for k in start_outs}
            s = self.session(st["sid"])
            trig = ctx.triggered_id
            if s.job is not None:
                now = self.pool.status(s.job["id"])
                if now is not None and now["state"] not in jobs.FINISHED:
                    out["run_error"] = "a job of this page is running: wait for it or cancel it"
                    out.update(job=s.job["id"], poll=False)   # (in case the page missed that it started)
                    return out
            for f in FIELD_ERRORS:
                out[f"err:{f}"] = ""
            out["run_error"] = ""
            purpose = {"run": "run", "report-build": "report", "val-run": "validate"}[trig]
            try:
                spec = self.job_spec(purpose, s, st)
            except _FieldError as e:
                if e.field == "val":
                    out["val_msg"] = e.message
                elif e.field == "report":
                    out["report_msg"] = html.Span(e.message, className="err")
                elif e.field in FIELD_ERRORS:
                    out[f"err:{e.field}"] = e.message
                else:
                    out["run_error"] = e.message
                return out
            job_id = self.pool.submit(s.id, spec["kind"], spec["params"], spec["label"])
            s.job = {**spec, "id": job_id, "params": None}
            if purpose == "validate":
                out["val_msg"] = ""
            if purpose == "report":
                out["report_msg"] = "building the report..."
            out.update(job=job_id, poll=False, interval=POLL_FAST_MS, progress=0, run_disabled=True,
                       cancel_disabled=False, report_disabled=True, val_disabled=True,
                       status=f"{spec['label']}: submitted")
            return out

        @app.callback(O("status", "children"), Input("cancel", "n_clicks"), State("session", "data"),
                      prevent_initial_call=True)
        def cancel(_n, sid):
            s = self.session(sid)
            if s.job and self.pool.cancel(s.job["id"]):
                return "cancelling..."
            return no_update

        @app.callback(O("progress", "value"), O("status", "children"), Output("finished", "data"),
                      O("poll", "interval"), Input("poll", "n_intervals"), State("job", "data"),
                      State("session", "data"), prevent_initial_call=True)
        def poll(_n, jid, sid):
            """The running job's progress; its id in ``finished`` once it has ended."""
            s = self.session(sid)
            j = self.pool.status(jid) if jid else None
            if j is None or s.job is None or s.job["id"] != jid:
                return no_update, no_update, jid if jid else no_update, no_update
            label = s.job["label"]
            slow = POLL_MS if j["elapsed_s"] > POLL_FAST_S else POLL_FAST_MS
            if j["state"] == jobs.QUEUED:
                ready = j.get("workers_ready", 0)
                return 0, (f"{label}: waiting for a worker" + ("" if ready else
                           " (starting; the very first start compiles the simulation, about 30 s)")), no_update, slow
            if j["state"] == jobs.RUNNING:
                p = j["progress"]
                return (p, f"{label}: running" + (f", {100 * p:.0f} %" if p is not None else "")
                        + f" ({j['elapsed_s']:.1f} s)", no_update, slow)
            return no_update, no_update, jid, no_update

        @app.callback(output=finish_outs, inputs={"jid": Input("finished", "data")},
                      state={"sid": State("session", "data"), "runs_version": State("runs-version", "data"),
                             "val_version": State("validation-version", "data"), "tab": State("tabs", "value")},
                      prevent_initial_call=True)
        def finish(jid, **st):
            """The page's outputs for its job that has ended (given again if asked again)."""
            out = {k: no_update for k in finish_outs}
            s = self.session(st["sid"])
            if not jid:
                return out
            if s.final is not None and s.final[0] == jid:
                return dict(s.final[1])
            j = self.pool.status(jid)
            if s.job is None or s.job["id"] != jid or j is None or j["state"] not in jobs.FINISHED:
                return out
            job, s.job = s.job, None
            out = self._finished(out, s, job, j, st)
            s.final = (jid, dict(out))
            return out

        # ---- the result views
        @app.callback(Output("view", "children"), Output("editor-container", "style"),
                      Output("validation-container", "style"), Output("downloads-container", "style"),
                      Output("runs-info", "children"),
                      Input("tabs", "value"), Input("run-select", "value"), Input("runs-version", "data"),
                      State("session", "data"), State("ts-channels", "data"), State("compare-sel", "data"))
        def view(tab, run_id, _version, sid, channels, compare_sel):
            s = self.session(sid)
            hide, showit = {"display": "none"}, {}
            styles = [showit if tab == t else hide for t in STATIC_TABS]
            info = (f"{len(s.runs)} of at most {MAX_RUNS_PER_SESSION} runs kept"
                    + (f"; {s.dropped} older dropped" if s.dropped else "")) if s.runs else ""
            if tab in STATIC_TABS:
                return [], *styles, info
            run = self.selected_run(s, run_id)
            return self.render(tab, s, run, channels, compare_sel), *styles, info

        @app.callback(Output("ts-graph", "figure"), Output("ts-channels", "data"),
                      Input("ts-channels-dd", "value"), Input("ts-graph-zoom", "data"),
                      State("session", "data"), State("run-select", "value"), prevent_initial_call=True)
        def ts_update(channels, relayout, sid, run_id):
            s = self.session(sid)
            run = self.selected_run(s, run_id)
            if run is None or run.timeseries is None:
                return no_update, no_update
            rng = F.x_range_from_relayout(relayout)
            if ctx.triggered_id == "ts-graph-zoom" and rng is None and not _autorange(relayout):
                return no_update, no_update
            return F.timeseries([(run.label, run.timeseries)], channels, x_range=rng), channels

        for gid, builder in (("speed-graph", self._speed_fig), ("soc-graph", self._soc_fig)):
            self._zoomable(gid, builder)

        @app.callback(Output("compare-graph", "figure"), Output("compare-table", "children"),
                      Output("compare-sel", "data"),
                      Input("compare-runs", "value"), Input("compare-channels", "value"),
                      Input("compare-graph-zoom", "data"), State("session", "data"), prevent_initial_call=True)
        def compare_update(run_ids, channels, relayout, sid):
            s = self.session(sid)
            runs = [s.runs[i] for i in (run_ids or []) if i in s.runs]
            rng = F.x_range_from_relayout(relayout)
            if ctx.triggered_id == "compare-graph-zoom":
                if rng is None and not _autorange(relayout):
                    return no_update, no_update, no_update
                return self._compare_fig(runs, channels, rng), no_update, no_update
            table = V.differences_table(runs) if len(runs) >= 2 else html.P("pick two or more runs", className="note")
            return self._compare_fig(runs, channels, None), table, {"runs": run_ids, "channels": channels}

        # ---- validation result
        @app.callback(Output("val-result", "children"), Input("validation-version", "data"), State("session", "data"))
        def validation_result(_v, sid):
            s = self.session(sid)
            c = s.validation
            if not c:
                return html.P("no comparison yet", className="note")
            sigs = list(c["comparison"]["signals"])
            first = "speed_mps" if "speed_mps" in sigs else (sigs[0] if sigs else None)
            return html.Div([
                html.H3(f"{c['vehicle']} against the measured log"), V.validation_tables(c["comparison"]),
                _field("signal", dcc.Dropdown(id="val-signal", options=sigs, value=first, clearable=False,
                                              style={"width": "260px"})),
                zoomable("val-graph", F.measured_vs_simulated(c["simulated"], c["measured"], first)
                         if first else F.empty("no signal in common"))])

        @app.callback(Output("val-graph", "figure"), Input("val-signal", "value"), Input("val-graph-zoom", "data"),
                      State("session", "data"), prevent_initial_call=True)
        def validation_graph(signal, relayout, sid):
            c = self.session(sid).validation
            if not c or not signal:
                return no_update
            rng = F.x_range_from_relayout(relayout)
            if ctx.triggered_id == "val-graph-zoom" and rng is None and not _autorange(relayout):
                return no_update
            return F.measured_vs_simulated(c["simulated"], c["measured"], signal, x_range=rng)

        # ---- downloads
        @app.callback(Output("dl-ts", "data"), Output("dl-ts-msg", "children"),
                      Input("dl-csv-btn", "n_clicks"), Input("dl-parquet-btn", "n_clicks"),
                      State("session", "data"), State("run-select", "value"), prevent_initial_call=True)
        def download_ts(_c, _p, sid, run_id):
            s = self.session(sid)
            run = self.selected_run(s, run_id)
            if run is None or run.timeseries is None:
                return no_update, "no run with a time series is selected"
            base = re.sub(r"[^A-Za-z0-9_.-]", "_", f"{run.payload['vehicle'].name}_{run.payload.get('cycle')}_run{run.n}")
            if ctx.triggered_id == "dl-parquet-btn":
                buf = io.BytesIO()
                run.timeseries.to_parquet(buf)
                return dcc.send_bytes(buf.getvalue(), base + ".parquet"), ""
            return dcc.send_string(run.timeseries.to_csv(index=False), base + ".csv"), ""

        @app.callback(Output("dl-vehicle", "data"), Output("dl-vehicle-msg", "children"),
                      Input("dl-vehicle-btn", "n_clicks"), State("session", "data"), prevent_initial_call=True)
        def download_vehicle(_n, sid):
            s = self.session(sid)
            try:
                cfg = self.current_vehicle(s)
            except InputError as e:
                return no_update, _clean_msg(e, s.folder)
            name = re.sub(r"[^A-Za-z0-9_.-]", "_", cfg.name) or "vehicle"
            return dcc.send_string(cfgmod.dump_yaml(cfg), f"{name}.yaml"), ""

    def _finished(self, out, s, job, j, st):
        """The page's outputs for its job ``job`` that has finished with status ``j``."""
        label = job["label"]
        out.update(poll=True, run_disabled=False, cancel_disabled=True, report_disabled=False, val_disabled=False,
                   job=None)
        if j["state"] == jobs.CANCELLED:
            out.update(progress=0, status=f"{label}: cancelled after {j['elapsed_s']:.1f} s")
            if job["purpose"] == "report":
                out["report_msg"] = "the report was cancelled"
            return out
        if j["state"] == jobs.FAILED:
            out["progress"] = 0
            out["status"] = f"{label}: failed"
            msg = _clean_msg(j["error"], s.folder)
            target = self.error_target(msg, job)
            if job["purpose"] == "validate":
                out["val_msg"] = msg
            elif job["purpose"] == "report":
                out["report_msg"] = html.Span(msg, className="err")
            elif target is not None:
                out[f"err:{target[0]}"] = target[1]
            else:
                prefix = "simulation stopped: " if j["error_kind"] == "simulation" else ""
                out["run_error"] = prefix + msg
            return out
        payload = self.pool.take_result(job["id"])
        out["progress"] = 1
        out["status"] = f"{label}: done in {j['elapsed_s']:.2f} s"
        if payload is None:
            out["status"] = f"{label}: the result was already collected"
            return out
        if job["purpose"] == "run":
            r = self.store.add_run(s.id, job["kind"], label, job["public"], payload)
            out["status"] = f"{r.label}: done in {j['elapsed_s']:.2f} s"
            out.update(runs_version=(st["runs_version"] or 0) + 1, run_options=self.run_options(s), run_value=r.id)
            if st["tab"] in STATIC_TABS:
                out["tab"] = "summary"
        elif job["purpose"] == "report":
            name = re.sub(r"[^A-Za-z0-9_.-]", "_", str(payload["vehicle"]))
            out["report"] = dcc.send_bytes(payload["html"], f"phevsim_report_{name}.html")
            out["report_msg"] = (f"report of {payload['vehicle']} ready ({len(payload['html']) / 1e6:.1f} MB, "
                                 f"{payload['figures']} figures): your browser saves it")
        elif job["purpose"] == "validate":
            s.validation = payload
            out["val_version"] = (st["val_version"] or 0) + 1
        return out

    def _validation_upload(self, kind):
        app = self.app

        @app.callback(Output(f"val-{kind}-upload-msg", "children"), Output(f"val-{kind}-upload-msg", "className"),
                      Output(f"val-{kind}-upload", "contents"),
                      Input(f"val-{kind}-upload", "contents"), State(f"val-{kind}-upload", "filename"),
                      State("session", "data"), prevent_initial_call=True)
        def upload(contents, filename, sid):
            if contents is None:
                return no_update, no_update, no_update
            s = self.session(sid)
            try:
                token, path = self.store.save_upload(sid, contents, filename, "validation")
            except UploadError as e:
                return str(e), "err", None
            if kind == "map":
                from ..validation import load_channel_map
                try:
                    load_channel_map(path)
                except InputError as e:
                    return _clean_msg(e, s.folder), "err", None
            s.validation_files[kind] = token
            return f"{filename}: {path.stat().st_size / 1e6:.2f} MB uploaded", "ok", None

    def _zoomable(self, gid, builder):
        @self.app.callback(Output(gid, "figure"), Input(f"{gid}-zoom", "data"), State("session", "data"),
                           State("run-select", "value"), prevent_initial_call=True)
        def zoom(relayout, sid, run_id):
            s = self.session(sid)
            run = self.selected_run(s, run_id)
            rng = F.x_range_from_relayout(relayout)
            if run is None or run.timeseries is None or (rng is None and not _autorange(relayout)):
                return no_update
            return builder(run, rng)

    # --------------------------------------------------------------------------------- jobs
    def job_spec(self, purpose: str, s, st: dict) -> dict:
        """The job the page asks for (kind, params for the worker, label, the params kept with the run);
        raises _FieldError naming the input that is wrong."""
        dt = _number(st["dt"], "dt", "the time step")
        if purpose == "validate":
            return self._validation_spec(s, st, dt)
        try:
            cfg = self.current_vehicle(s)
        except InputError as e:
            raise _FieldError("report" if purpose == "report" else "run", _clean_msg(e, s.folder)) from None
        if purpose == "report":
            folder = s.folder / "report"
            folder.mkdir(parents=True, exist_ok=True)
            name = re.sub(r"[^A-Za-z0-9_.-]", "_", cfg.name) or "vehicle"
            path = folder / f"{name}.yaml"
            path.write_text(cfgmod.dump_yaml(cfg), encoding="utf-8")
            return {"purpose": "report", "kind": "report", "label": f"report of {cfg.name}",
                    "params": {"vehicle_file": str(path), "dt_s": dt, "tmp_dir": str(folder)}, "public": {}}
        event = st["event"]
        p = {"vehicle": cfg, "dt_s": dt}
        public = {"dt_s": dt}
        if event == "cycle":
            soc0 = _number(st["soc0"], "soc0", "the initial SOC")
            out_dt = _number(st["output_dt"], "output-dt", "the output interval", required=False)
            cyc = st["cycle"]
            label_cyc = cyc
            if isinstance(cyc, str) and cyc.startswith("upload:"):
                path = self.store.upload_path(s.id, cyc.split(":", 1)[1])
                if path is None:
                    raise _FieldError("cycle", "the uploaded cycle is no longer kept: upload it again")
                cyc, label_cyc = str(path), path.stem
            fault = (st["cycle_fault"] or "").strip() or None
            self._check_fault(fault, "cycle-fault")
            p.update(cycle=cyc, speed_unit=st["speed_unit"], soc0=soc0, output_dt_s=out_dt, fault=fault)
            public.update(soc0=soc0, output_dt_s=out_dt, fault=fault, cycle=label_cyc)
            label = f"{cfg.name} · {label_cyc} · SOC {soc0:g}" + (f" · fault {fault}" if fault else "")
        elif event == "performance":
            soc0 = _number(st["soc0"], "soc0", "the initial SOC")
            launch = _number(st["perf_launch"], "perf-launch", "the launch target")
            traction = "on" in (st["perf_traction"] or [])
            p.update(mode=st["perf_mode"], traction=traction, soc0=soc0, launch_target_mph=launch)
            public.update(soc0=soc0, mode=st["perf_mode"], traction=traction, launch_target_mph=launch)
            label = f"{cfg.name} · performance, {st['perf_mode']}" + (", traction limit" if traction else "")
        elif event == "eec":
            out_dt = _number(st["output_dt"], "output-dt", "the output interval", required=False)
            fault = (st["eec_fault"] or "").strip() or None
            self._check_fault(fault, "eec-fault")
            trailer = "on" in (st["eec_trailer"] or [])
            p.update(trailer=trailer, fault=fault, uf_curve=st["eec_uf"], factors=st["eec_factors"], output_dt_s=out_dt)
            public.update(trailer=trailer, fault=fault, uf_curve=st["eec_uf"], factors=st["eec_factors"],
                          output_dt_s=out_dt)
            label = f"{cfg.name} · E&EC" + ("" if trailer else " (no trailer)") + (f" · fault {fault}" if fault else "")
        elif event == "four_cycle":
            label = f"{cfg.name} · 4-cycle"
        else:
            raise _FieldError("run", f"unknown event {event!r}")
        return {"purpose": "run", "kind": event, "label": label, "params": p, "public": public}

    def _validation_spec(self, s, st, dt):
        files = s.validation_files
        log = self.store.upload_path(s.id, files.get("log"))
        if log is None:
            raise _FieldError("val", "upload the measured log first")
        cmap = self.store.upload_path(s.id, files.get("map"))
        try:
            cfg = self.current_vehicle(s)
        except InputError as e:
            raise _FieldError("val", _clean_msg(e, s.folder)) from None
        offset = _number(st["val_offset"], "val", "the offset", required=False)
        soc0 = _number(st["val_soc0"], "val", "the initial SOC", required=False)
        filt = (st["val_filter"] or "").strip() or None
        p = {"vehicle": cfg, "data": str(log), "channel_map": str(cmap) if cmap else None, "cycle": st["val_cycle"],
             "segments": st["val_segments"], "filter": filt, "offset_s": offset, "soc0": soc0, "dt_s": dt}
        return {"purpose": "validate", "kind": "validate", "label": f"{cfg.name} against {log.name}", "params": p,
                "public": {}}

    @staticmethod
    def _check_fault(text, field):
        from ..simulate import Fault
        try:
            Fault.parse(text)
        except InputError as e:
            raise _FieldError(field, _strip_option(str(e))) from None

    @staticmethod
    def error_target(msg: str, job) -> tuple[str, str] | None:
        """(input, message) for a library message that starts with an option name (``--soc0 ...``)."""
        for opt, field in OPTION_FIELDS.items():
            if msg.startswith(opt + " ") or msg.startswith(opt + ":"):
                return field, _strip_option(msg)
        if msg.startswith("--fault") or msg.startswith("fault "):
            return ("eec-fault" if job["kind"] == "eec" else "cycle-fault"), _strip_option(msg)
        if msg.startswith("cycle ") or msg.startswith("--mode"):
            return ("cycle", msg) if msg.startswith("cycle ") else None
        return None

    # --------------------------------------------------------------------------------- views
    def _speed_fig(self, run, rng=None):
        return F.speed(run.timeseries, x_range=rng, title=f"{run.label}: speed against target")

    def _soc_fig(self, run, rng=None):
        return F.soc_mode(run.timeseries, x_range=rng, title=f"{run.label}: SOC and mode",
                          segments=run.payload.get("segments"))

    def _compare_fig(self, runs, channels, rng):
        return F.timeseries([(r.label, r.timeseries) for r in runs], channels or ["speed_mph"], x_range=rng)

    def render(self, tab, s, run, channels, compare_sel):
        if run is None:
            return html.P("No runs yet: set up the vehicle and the event on the left and press Run.", className="note")
        cfg = {"displaylogo": False}
        df = run.timeseries
        if tab == "compare":
            return self._render_compare(s, compare_sel)
        if tab == "event":
            figs = run.payload.get("figures")
            if run.kind == "performance":
                return V.performance_view(run, figs)
            if run.kind == "eec":
                return V.eec_view(run, figs)
            if run.kind == "four_cycle":
                return V.four_cycle_view(figs)
            return html.P("A drive-cycle run: its figures are in Summary.", className="note")
        if tab == "summary":
            if df is None:
                return V.summary_view(run)
            return html.Div([html.Div(V.summary_view(run), className="col", style={"flex": "0 0 430px"}),
                             html.Div(zoomable("speed-graph", self._speed_fig(run)),
                                      className="col")], className="cols")
        if df is None:
            return html.P("This run has no time series (the 4-cycle gives its table only: see Event).",
                          className="note")
        if tab == "timeseries":
            cols = [c for c in df.columns if c != "time_s"]
            chosen = [c for c in (channels or DEFAULT_CHANNELS) if c in cols] or cols[:2]
            return html.Div([
                dcc.Dropdown(id="ts-channels-dd", options=cols, value=chosen, multi=True,
                             placeholder="pick channels"),
                html.P(f"{len(df)} samples per channel; the view is reduced to at most {2 * F.VIEW_BUCKETS} points "
                       "a line (min-max per bucket) and refined when you zoom.", className="note"),
                zoomable("ts-graph", F.timeseries([(run.label, df)], chosen))])
        if tab == "maps":
            veh = run.payload["vehicle"]
            dt = run.payload.get("output_dt_s") or 0.1
            return html.Div([dcc.Graph(id="engine-map", figure=F.engine_map(df, veh, dt), config=cfg),
                             dcc.Graph(id="motor-map", figure=F.motor_map(df, veh, dt), config=cfg)],
                            className="maps")
        if tab == "soc":
            return zoomable("soc-graph", self._soc_fig(run))
        if tab == "audit":
            a = run.payload.get("audit")
            return html.Div([dcc.Graph(id="sankey", figure=F.sankey(a, title=f"{run.label}: energy flow [kWh]"),
                                       config=cfg), V.audit_tables(a)])
        return html.P(f"unknown view {tab!r}", className="note")

    def _render_compare(self, s, sel):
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
            zoomable("compare-graph", self._compare_fig(picked, channels, None)),
            html.Div(id="compare-table", children=V.differences_table(picked) if len(picked) >= 2
                     else html.P("pick two or more runs", className="note"))])


class _FieldError(Exception):
    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field, self.message = field, message


def _strip_option(msg: str) -> str:
    """``--soc0 1.5: SOC must be ...`` -> ``1.5: SOC must be ...`` (the option is the input beside it)."""
    m = re.match(r"--[a-z0-9-]+\s*", msg) or re.match(r"(soc0|dt_s|output_dt_s|launch_target_mph|speed_unit|fault)\s+",
                                                        msg)
    return msg[m.end():] if m else msg


def _number(text, field: str, what: str, required: bool = True):
    s = (text or "").strip() if isinstance(text, str) else text
    if s in (None, ""):
        if required:
            raise _FieldError(field, f"{what}: a number is needed")
        return None
    try:
        v = float(s)
    except (TypeError, ValueError):
        raise _FieldError(field, f"{what}: {s!r} is not a number") from None
    if not math.isfinite(v):
        raise _FieldError(field, f"{what}: {s!r} is not a finite number")
    return v


def _autorange(relayout) -> bool:
    return bool(relayout) and any(k.endswith(".autorange") and v for k, v in relayout.items())
