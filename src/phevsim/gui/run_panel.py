"""The left panel's event and run controls: the event and its inputs, Run and Cancel, the progress
bar and the status line; and the life of a job: "start" submits it (a run, the report or the
validation), "poll" shows its progress until it has ended, "finish" shows its result; "cancel" stops
it. They are apart so that a poll's answer never stands in for a click's."""
from __future__ import annotations

import functools
import importlib.resources as res

import yaml
from dash import Input, Output, State, ctx, dcc, html, no_update

from .. import cycles as cycmod
from ..errors import InputError
from . import jobs
from .page import FieldError, clean_msg, field, safe_filename, strip_option, upload
from .results import STATIC_TABS
from .sessions import UploadError
from .specs import job_spec

POLL_FAST_MS, POLL_FAST_S = 100, 3.0  # how often a page asks for its job's progress: every 0.1 s for 3 s,
POLL_MS = 400                         # then every 0.4 s
EVENTS = [("cycle", "Drive cycle"), ("performance", "Performance events"), ("eec", "E&EC event"),
          ("four_cycle", "4-cycle")]
# inputs whose errors are shown beside them, and the option names the library's messages start with
FIELD_ERRORS = ("soc0", "dt", "output-dt", "cycle", "cycle-fault", "perf-launch", "eec-fault", "eec-uf")
OPTION_FIELDS = {"--soc0": "soc0", "--dt": "dt", "--output-dt": "output-dt", "--launch-target-mph": "perf-launch",
                 "--speed-unit": "cycle", "--uf": "eec-uf", "--factors": "eec-uf",
                 # the Python API's messages name its arguments
                 "soc0": "soc0", "dt_s": "dt", "output_dt_s": "output-dt", "launch_target_mph": "perf-launch",
                 "speed_unit": "cycle"}


@functools.lru_cache(maxsize=1)
def _eec_duration_s() -> float:
    return cycmod.load_cycle("eec").duration_s


def left_panel(cycle_opts: list) -> list:
    """The left panel's event part: the event, each event's inputs (only the chosen event's shown), the
    initial SOC, time step and output interval, Run / Cancel, the progress bar and the status."""
    from ..events.metrics import UTILITY_FACTORS
    factors = list(yaml.safe_load(res.files("phevsim").joinpath("data", "energy_factors.yaml").read_text()))
    return [
        html.H2("Event"),
        dcc.RadioItems(id="event", options=[{"label": lab, "value": v} for v, lab in EVENTS], value="cycle",
                       labelStyle={"display": "block"}),
        html.Div(id="panel-cycle", children=[
            field("drive cycle", dcc.Dropdown(id="cycle-name", options=cycle_opts, value="udds", clearable=False),
                  "cycle-error"),
            upload("cycle-upload", "drop or click: a cycle CSV (time_s, speed_mps | speed_mph | speed_kmh)",
                   ".csv,.txt"),
            field("speed unit of a bare 'speed' column", dcc.Dropdown(
                id="speed-unit", options=[{"label": u, "value": u} for u in ("mps", "mph", "kmh")], value=None,
                placeholder="from the column name")),
            field("motor fault (inverter@T, inverter@T1..T2, inverter@T!)",
                  dcc.Input(id="cycle-fault", type="text", value="", debounce=True), "cycle-fault-error"),
        ]),
        html.Div(id="panel-performance", style={"display": "none"}, children=[
            field("mode", dcc.RadioItems(id="perf-mode", value="hybrid", inline=True,
                                          options=[{"label": m, "value": m} for m in ("hybrid", "motor", "engine")])),
            dcc.Checklist(id="perf-traction", options=[{"label": " tyre traction limit", "value": "on"}], value=[]),
            field("launch target [mph]", dcc.Input(id="perf-launch", type="text", value="70", debounce=True),
                  "perf-launch-error"),
        ]),
        html.Div(id="panel-eec", style={"display": "none"}, children=[
            dcc.Checklist(id="eec-trailer", options=[{"label": " emissions trailer", "value": "on"}], value=["on"]),
            field("motor fault (inverter@T, inverter@T1..T2, inverter@T!)",
                  dcc.Input(id="eec-fault", type="text", value="", debounce=True), "eec-fault-error"),
            field("utility factor curve", dcc.Dropdown(id="eec-uf", options=list(UTILITY_FACTORS), value="fleet",
                                                        clearable=False), "eec-uf-error"),
            field("well-to-wheel factors", dcc.Dropdown(id="eec-factors", options=factors,
                                                         value="ecocar_reference", clearable=False)),
            html.Div(f"from 100 % SOC, {_eec_duration_s():,.0f} s at the time step below".replace(",", " "),
                     className="note"),
        ]),
        html.Div(id="panel-four_cycle", style={"display": "none"}, children=[
            html.Div("505, HWFET, US06 city and highway, CD from 90 % SOC and CS", className="note")]),
        field("initial SOC (0-1)", dcc.Input(id="soc0", type="text", value="0.9", debounce=True), "soc0-error",
              id="row-soc0"),
        field("time step [s]", dcc.Input(id="dt", type="text", value="0.01", debounce=True), "dt-error"),
        field("output interval [s] (empty: the multiple of the step nearest 0.1 s)",
              dcc.Input(id="output-dt", type="text", value="", debounce=True), "output-dt-error",
              id="row-output-dt"),
        html.Div([html.Button("Run", id="run", n_clicks=0, className="primary"),
                  html.Button("Cancel", id="cancel", n_clicks=0, disabled=True)], style={"marginTop": "8px"}),
        html.Div(id="run-error", className="err"),
        html.Progress(id="progress", max=1, value=0, style={"marginTop": "6px"}),
        html.Div(id="status", className="note")]


def register(gui):
    """The event panel's callbacks and a job's: start, cancel, poll, finish."""
    app = gui.app

    @app.callback(Output("panel-cycle", "style"), Output("panel-performance", "style"), Output("panel-eec", "style"),
                  Output("panel-four_cycle", "style"), Output("row-soc0", "style"), Output("row-output-dt", "style"),
                  Input("event", "value"))
    def panels(event):
        show = lambda on: {} if on else {"display": "none"}  # noqa: E731
        return (show(event == "cycle"), show(event == "performance"), show(event == "eec"),
                show(event == "four_cycle"), show(event in ("cycle", "performance")),
                show(event in ("cycle", "eec")))

    @app.callback(Output("cycle-upload-msg", "children"), Output("cycle-upload-msg", "className"),
                  Output("cycle-name", "options"), Output("cycle-name", "value"), Output("cycle-upload", "contents"),
                  Input("cycle-upload", "contents"), State("cycle-upload", "filename"), State("speed-unit", "value"),
                  State("session", "data"), State("cycle-name", "options"), prevent_initial_call=True)
    def cycle_upload(contents, filename, unit, sid, options):
        if contents is None:
            return no_update, no_update, no_update, no_update, no_update
        s = gui.session(sid)
        try:
            token, path = gui.store.save_upload(sid, contents, filename, "cycles")
            c = cycmod.load_cycle(str(path), unit)
        except UploadError as e:
            return str(e), "err", no_update, no_update, None
        except InputError as e:
            return clean_msg(e, s.folder), "err", no_update, no_update, None
        value = f"upload:{token}"
        opts = [o for o in options if o.get("label") != f"file: {filename}"]
        opts.append({"label": f"file: {filename}", "value": value})
        return (f"{filename}: {c.duration_s:g} s, {c.distance_m / 1000:.2f} km", "ok", opts, value, None)

    _register_start(gui)
    _register_progress(gui)


def O(id_, prop, dup=True):   # noqa: E743  (an output that other callbacks may set too)
    return Output(id_, prop, allow_duplicate=dup)


def _job_outputs(dup: bool) -> dict:
    """The outputs a job's start and its finish both set: {name: Output}."""
    c = {"job": O("job", "data", dup), "poll": O("poll", "disabled", dup),
         "interval": O("poll", "interval", dup), "progress": O("progress", "value", dup),
         "status": O("status", "children", dup), "run_disabled": O("run", "disabled", dup),
         "cancel_disabled": O("cancel", "disabled", dup), "report_disabled": O("report-build", "disabled", dup),
         "val_disabled": O("val-run", "disabled", dup), "report_msg": O("report-msg", "children", dup),
         "val_msg": O("val-msg", "children", dup), "run_error": O("run-error", "children", dup)}
    for f in FIELD_ERRORS:
        c[f"err:{f}"] = O(f"{f}-error", "children", dup)
    return c


def _finish_outputs() -> dict:
    """A finished job's outputs: those of its start, the run list, the report's download, the validation
    and the tab."""
    return {**_job_outputs(True), "runs_version": O("runs-version", "data", False),
            "run_options": O("run-select", "options", False), "run_value": O("run-select", "value", False),
            "report": O("dl-report", "data", False), "val_version": O("validation-version", "data", False),
            "tab": O("tabs", "value", False)}


def _start_states() -> dict:
    """Every input a job's spec reads: {name: State}."""
    return {"sid": State("session", "data"), "event": State("event", "value"), "cycle": State("cycle-name", "value"),
            "speed_unit": State("speed-unit", "value"), "soc0": State("soc0", "value"), "dt": State("dt", "value"),
            "output_dt": State("output-dt", "value"), "cycle_fault": State("cycle-fault", "value"),
            "perf_mode": State("perf-mode", "value"), "perf_traction": State("perf-traction", "value"),
            "perf_launch": State("perf-launch", "value"), "eec_trailer": State("eec-trailer", "value"),
            "eec_fault": State("eec-fault", "value"), "eec_uf": State("eec-uf", "value"),
            "eec_factors": State("eec-factors", "value"), "val_cycle": State("val-cycle", "value"),
            "val_segments": State("val-segments", "value"), "val_filter": State("val-filter", "value"),
            "val_offset": State("val-offset", "value"), "val_soc0": State("val-soc0", "value")}


def _register_start(gui):
    """start (Run, the report's button, Compare of the validation) and cancel."""
    app = gui.app
    start_outs = _job_outputs(False)

    @app.callback(output=start_outs, inputs={"run": Input("run", "n_clicks"), "report": Input("report-build", "n_clicks"),
                                             "validate": Input("val-run", "n_clicks")},
                  state=_start_states(), prevent_initial_call=True)
    def start(run, report, validate, **st):
        out = {k: no_update for k in start_outs}
        s = gui.session(st["sid"])
        trig = ctx.triggered_id
        if s.job is not None:
            now = gui.pool.status(s.job["id"])
            if now is not None and now["state"] not in jobs.FINISHED:
                out["run_error"] = "a job of this page is running: wait for it or cancel it"
                out.update(job=s.job["id"], poll=False)   # (in case the page missed that it started)
                return out
        for f in FIELD_ERRORS:
            out[f"err:{f}"] = ""
        out["run_error"] = ""
        purpose = {"run": "run", "report-build": "report", "val-run": "validate"}[trig]
        try:
            spec = job_spec(gui, purpose, s, st)
        except FieldError as e:
            _show_field_error(out, e.field, e.message)
            return out
        job_id = gui.pool.submit(s.id, spec["kind"], spec["params"], spec["label"])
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
        s = gui.session(sid)
        if s.job and gui.pool.cancel(s.job["id"]):
            return "cancelling..."
        return no_update


def _register_progress(gui):
    """poll (the running job's progress) and finish (its result, once it has ended)."""
    app = gui.app
    finish_outs = _finish_outputs()

    @app.callback(O("progress", "value"), O("status", "children"), Output("finished", "data"),
                  O("poll", "interval"), Input("poll", "n_intervals"), State("job", "data"),
                  State("session", "data"), prevent_initial_call=True)
    def poll(_n, jid, sid):
        """The running job's progress; its id in ``finished`` once it has ended."""
        s = gui.session(sid)
        j = gui.pool.status(jid) if jid else None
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
        s = gui.session(st["sid"])
        if not jid:
            return out
        if s.final is not None and s.final[0] == jid:
            return dict(s.final[1])
        j = gui.pool.status(jid)
        if s.job is None or s.job["id"] != jid or j is None or j["state"] not in jobs.FINISHED:
            return out
        job, s.job = s.job, None
        out = _finished(gui, out, s, job, j, st)
        s.final = (jid, dict(out))
        return out


def _show_field_error(out: dict, where: str, message: str):
    """A wrong input's message: beside the input it names, or under the button of the job it stopped."""
    if where == "val":
        out["val_msg"] = message
    elif where == "report":
        out["report_msg"] = html.Span(message, className="err")
    elif where in FIELD_ERRORS:
        out[f"err:{where}"] = message
    else:
        out["run_error"] = message


def _finished(gui, out, s, job, j, st):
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
        out.update(progress=0, status=f"{label}: failed")
        msg = clean_msg(j["error"], s.folder)
        target = error_target(msg, job)
        if job["purpose"] == "validate":
            out["val_msg"] = msg
        elif job["purpose"] == "report":
            out["report_msg"] = html.Span(msg, className="err")
        elif target is not None:
            out[f"err:{target[0]}"] = target[1]
        else:
            out["run_error"] = ("simulation stopped: " if j["error_kind"] == "simulation" else "") + msg
        return out
    payload = gui.pool.take_result(job["id"])
    out["progress"] = 1
    if payload is None:
        out["status"] = f"{label}: the result was already collected"
        return out
    out["status"] = f"{label}: done in {j['elapsed_s']:.2f} s"
    _show_result(gui, out, s, job, payload, j["elapsed_s"], st)
    return out


def _show_result(gui, out, s, job, payload, elapsed_s, st):
    """A finished job's result: a run joins the page's runs (and is shown), the report is downloaded,
    the validation's comparison is kept for its tab."""
    if job["purpose"] == "run":
        r = gui.store.add_run(s.id, job["kind"], job["label"], job["public"], payload)
        out["status"] = f"{r.label}: done in {elapsed_s:.2f} s"
        out.update(runs_version=(st["runs_version"] or 0) + 1, run_options=gui.run_options(s), run_value=r.id)
        if st["tab"] in STATIC_TABS:
            out["tab"] = "summary"
    elif job["purpose"] == "report":
        name = safe_filename(payload["vehicle"])
        out["report"] = dcc.send_bytes(payload["html"], f"phevsim_report_{name}.html")
        out["report_msg"] = (f"report of {payload['vehicle']} ready ({len(payload['html']) / 1e6:.1f} MB, "
                             f"{payload['figures']} figures): your browser saves it")
    elif job["purpose"] == "validate":
        s.validation = payload
        out["val_version"] = (st["val_version"] or 0) + 1


def error_target(msg: str, job) -> tuple[str, str] | None:
    """(input, message) for a library message that starts with an option name (``--soc0 ...``) or
    speaks of the fault or the cycle; None for any other (shown under Run)."""
    for opt, where in OPTION_FIELDS.items():
        if msg.startswith(opt + " ") or msg.startswith(opt + ":"):
            return where, strip_option(msg)
    if msg.startswith("--fault") or msg.startswith("fault "):
        return ("eec-fault" if job["kind"] == "eec" else "cycle-fault"), strip_option(msg)
    if msg.startswith("cycle "):
        return "cycle", msg
    return None
