"""The vehicle: the preset or uploaded file on the left, and the Vehicle tab's parameter editor (every
field of the schema, by section or found by a filter, each with its unit, range, meaning and error).
The checks behind it are :mod:`.editor`'s."""
from __future__ import annotations

from dash import ALL, Input, Output, State, ctx, dcc, html, no_update

from ..vehicle import config as cfgmod
from ..errors import InputError
from ..core.simulate import load_vehicle
from . import editor as ed
from .page import clean_msg, field, upload
from .sessions import UploadError


def left_panel() -> list:
    """The left panel's vehicle part: the preset (or uploaded file), the upload box, the vehicle's
    status line and Reset edits."""
    presets = cfgmod.preset_names()
    return [
        html.H2("Vehicle"),
        field("preset or uploaded file", dcc.Dropdown(id="vehicle-preset", clearable=False,
                                                      options=[{"label": p, "value": p} for p in presets],
                                                      value=cfgmod.DEFAULT_VEHICLE)),
        upload("vehicle-upload", "drop or click: a vehicle YAML", ".yaml,.yml,.txt"),
        html.Div(id="vehicle-status", className="note"),
        html.Button("Reset edits", id="reset-edits", n_clicks=0, style={"marginTop": "4px"})]


def _param_input(row: dict, text: str):
    pid = {"type": "param", "path": row["path"]}
    opts = ed.choices(row)
    if opts:
        return dcc.Dropdown(id=pid, options=[{"label": o, "value": o} for o in opts], value=text, clearable=False,
                            style={"width": "180px", "fontSize": "13px"})
    return dcc.Input(id=pid, type="text", value=text, debounce=True, spellCheck=False,
                     placeholder="null" if "None" in row["type"] else None)


MAX_FILTERED_ROWS = 80   # a filter shows at most this many fields at once


def _row_class(path: str, errors: dict, edits: dict) -> str:
    """A field's row is marked bad (in error), edited, or neither."""
    return "param-row bad" if path in errors else "param-row edited" if path in edits else "param-row"


def editor_rows(rows: list[dict], shown: dict, edits: dict, errors: dict) -> list:
    """The editor's rows for catalogue ``rows``: the text shown (the user's own where edited), unit,
    range, description and the error beside it."""
    out = []
    for r in rows:
        p = r["path"]
        text = edits.get(p, shown.get(p, ed.show(r.get("value"), r)))
        out.append(html.Div([
            html.Code(p, title=f"type {r['type']}; default {ed.show(r.get('default'), r) or 'null'}"),
            _param_input(r, text), html.Span(r["unit"] if r["unit"] != "-" else ""),
            html.Span(ed.range_text(r), className="note"), html.Span(r["description"], className="desc"),
            html.Div(errors.get(p, ""), id={"type": "param-error", "path": p}, className="err")],
            className=_row_class(p, errors, edits), id={"type": "param-row", "path": p}))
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
    """The Vehicle tab: the section picker (with each section's number of fields), the filter and the
    rows of ``section`` of vehicle ``cfg``."""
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


def register(gui):
    """The vehicle's callbacks: an uploaded vehicle file, the edits of the fields shown, the section or
    filter of the editor."""
    app = gui.app

    @app.callback(Output("vehicle-upload-msg", "children"), Output("vehicle-upload-msg", "className"),
                  Output("vehicle-preset", "options"), Output("vehicle-preset", "value"),
                  Output("vehicle-upload", "contents"),
                  Input("vehicle-upload", "contents"), State("vehicle-upload", "filename"),
                  State("session", "data"), State("vehicle-preset", "options"), prevent_initial_call=True)
    def vehicle_upload(contents, filename, sid, options):
        if contents is None:
            return no_update, no_update, no_update, no_update, no_update
        s = gui.session(sid)
        try:
            token, path = gui.store.save_upload(sid, contents, filename, "vehicles")
            load_vehicle(str(path))
        except UploadError as e:
            return str(e), "err", no_update, no_update, None
        except InputError as e:
            return clean_msg(e, s.folder), "err", no_update, no_update, None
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
        s = gui.session(sid)
        paths = [i["path"] for i in ids]
        _record_edits(s, preset, ctx.triggered_id, paths, texts)
        source, label = gui.vehicle_source(s)
        edits = s.vehicle["edits"]
        try:
            out = ed.resolve(source, edits)
        except InputError as e:   # the source itself went bad (it was checked when chosen)
            msg = clean_msg(e, s.folder)
            return [no_update] * len(ids), [""] * len(ids), ["param-row"] * len(ids), html.Span(msg, className="err")
        shown = ed.values(_shown_config(source, out))
        s.vehicle["shown"], s.vehicle["errors"] = shown, dict(out["errors"])
        new_vals = [no_update if p in edits else shown.get(p, t) for p, t in zip(paths, texts)]
        errs = [out["errors"].get(p, "") for p in paths]
        cls = [_row_class(p, out["errors"], edits) for p in paths]
        status = _vehicle_status(out, label, edits, source)
        return new_vals, errs, cls, status

    @app.callback(Output("editor-rows", "children"), Output("editor-note", "children"),
                  Input("editor-section", "value"), Input("editor-filter", "value"), State("session", "data"),
                  prevent_initial_call=True)
    def editor_section(section, query, sid):
        """The fields of one section, or those a filter finds, with the page's edits and errors."""
        s = gui.session(sid)
        source, _ = gui.vehicle_source(s)
        v = s.vehicle or {}
        try:
            cfg = load_vehicle(source)
        except InputError as e:
            return html.Span(clean_msg(e, s.folder), className="err"), ""
        rows, note = select_rows(ed.catalogue(cfg), section, query)
        return editor_rows(rows, v.get("shown", {}), v.get("edits", {}), v.get("errors", {})), note


def _record_edits(s, preset, trig, paths, texts):
    """A new preset, Reset edits or a first look start the session's vehicle afresh; else a field
    whose text differs from what the page was given is an edit."""
    fresh = not s.vehicle or trig in ("vehicle-preset", "reset-edits") or s.vehicle.get("source") != preset
    if fresh:
        s.vehicle = {"source": preset, "edits": {}, "shown": {}, "errors": {}}
        return
    edits, shown = s.vehicle["edits"], s.vehicle["shown"]
    for p, t in zip(paths, texts):
        if t != edits.get(p, shown.get(p, t)):
            edits[p] = t


def _shown_config(source, out):
    """The vehicle whose values the fields not edited show: the edited vehicle, else the source with
    the edits that are right, else the source."""
    if out["vehicle"] is not None:
        return out["vehicle"]
    try:
        return load_vehicle(source, {p: v for p, v in out["overrides"].items() if p not in out["errors"]})
    except InputError:
        return out["base"]


def _vehicle_status(out, label, edits, source):
    """The vehicle's line on the left: its name and edits, or the fields in error."""
    bad = sorted(out["errors"])
    if out["general"]:
        return html.Span(out["general"], className="err")
    if bad:
        return html.Span(f"{label}: {len(bad)} field(s) in error: {', '.join(bad[:4])}"
                         f"{', ...' if len(bad) > 4 else ''}", className="err")
    return f"{label}" + (f", {len(edits)} field(s) edited" if edits else ", as shipped" if
                         not source.endswith((".yaml", ".yml", ".txt")) else "")
