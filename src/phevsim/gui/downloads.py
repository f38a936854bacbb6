"""The Downloads tab: the selected run's time series (CSV or Parquet), the vehicle as edited (a YAML
file the command line accepts) and the HTML validation report (built by a job: :mod:`.run_panel`)."""
from __future__ import annotations

import io

from dash import Input, Output, State, ctx, dcc, html, no_update

from ..vehicle import config as cfgmod
from ..errors import InputError
from .page import clean_msg, safe_filename


def panel() -> html.Div:
    """The tab (hidden until chosen)."""
    return html.Div(id="downloads-container", style={"display": "none"}, children=[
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


def register(gui):
    """The time series' and the vehicle's downloads."""
    app = gui.app

    @app.callback(Output("dl-ts", "data"), Output("dl-ts-msg", "children"),
                  Input("dl-csv-btn", "n_clicks"), Input("dl-parquet-btn", "n_clicks"),
                  State("session", "data"), State("run-select", "value"), prevent_initial_call=True)
    def download_ts(_c, _p, sid, run_id):
        run = gui.selected_run(gui.session(sid), run_id)
        if run is None or run.timeseries is None:
            return no_update, "no run with a time series is selected"
        base = safe_filename(f"{run.payload['vehicle'].name}_{run.payload.get('cycle')}_run{run.n}")
        if ctx.triggered_id == "dl-parquet-btn":
            buf = io.BytesIO()
            run.timeseries.to_parquet(buf)
            return dcc.send_bytes(buf.getvalue(), base + ".parquet"), ""
        return dcc.send_string(run.timeseries.to_csv(index=False), base + ".csv"), ""

    @app.callback(Output("dl-vehicle", "data"), Output("dl-vehicle-msg", "children"),
                  Input("dl-vehicle-btn", "n_clicks"), State("session", "data"), prevent_initial_call=True)
    def download_vehicle(_n, sid):
        s = gui.session(sid)
        try:
            cfg = gui.current_vehicle(s)
        except InputError as e:
            return no_update, clean_msg(e, s.folder)
        return dcc.send_string(cfgmod.dump_yaml(cfg), f"{safe_filename(cfg.name, 'vehicle')}.yaml"), ""
