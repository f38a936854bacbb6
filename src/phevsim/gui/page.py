"""The page's shared pieces: its stylesheet and HTML frame, the labelled fields, the upload boxes with
their size check in the browser, the plots the server refines on zoom, and the checks of the numbers
typed into the left panel. Every group of the page (:mod:`.vehicle_panel`, :mod:`.run_panel`,
:mod:`.results`, :mod:`.compare`, :mod:`.validation_panel`, :mod:`.downloads`) builds on them."""
from __future__ import annotations

import math
import re
from pathlib import Path

from dash import Input, Output, dcc, html

from .sessions import MAX_UPLOAD_BYTES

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


def clean_msg(msg: str, folder: Path) -> str:
    """A message without the server's temporary folder in the file names it gives."""
    msg = " ".join(str(msg).split())
    return re.sub(re.escape(str(folder)) + r"/[a-z]+/", "", msg)


def field(label, component, err_id=None, style=None, id=None):
    """A labelled input, with its error line ``err_id`` under it."""
    kids = [html.Label(label), component]
    if err_id:
        kids.append(html.Div(id=err_id, className="err"))
    kw = {"id": id} if id else {}
    return html.Div(kids, className="field", style=style, **kw)


def upload(id_, text, accept=None):
    """An upload box and its message line ``{id_}-msg`` (where the browser's size check writes too)."""
    msg = f"{id_}-msg"
    return html.Div([dcc.Upload(id=id_, children=html.Div(text), className="upload", max_size=MAX_UPLOAD_BYTES,
                                accept=accept),
                     html.Div(id=msg, className="note")], **{"data-upload-msg": msg})


def safe_filename(name: str, default: str = "") -> str:
    """``name`` for a downloaded file: anything but letters, digits and ``_.-`` becomes ``_``."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", str(name)) or default


def register(gui):
    """The page's scripts in the browser: the upload size check and the zoom filters."""
    app = gui.app
    app.clientside_callback(UPLOAD_LIMIT_JS, Output("upload-js", "data"), Input("session", "data"))
    for gid in ZOOMABLE:
        app.clientside_callback(ZOOM_FILTER_JS, Output(f"{gid}-zoom", "data"), Input(gid, "relayoutData"),
                                prevent_initial_call=True)


class FieldError(Exception):
    """A wrong input of the page: ``field`` names where its message goes (an input with an error line
    beside it, or "run", "report", "val" for the lines under those buttons)."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field, self.message = field, message


def strip_option(msg: str) -> str:
    """``--soc0 1.5: SOC must be ...`` -> ``1.5: SOC must be ...`` (the option is the input beside it)."""
    m = re.match(r"--[a-z0-9-]+\s*", msg) or re.match(r"(soc0|dt_s|output_dt_s|launch_target_mph|speed_unit|fault)\s+",
                                                        msg)
    return msg[m.end():] if m else msg


def number(text, where: str, what: str, required: bool = True):
    """The number typed in an input, or FieldError for ``where`` (empty, not a number, not finite)."""
    s = (text or "").strip() if isinstance(text, str) else text
    if s in (None, ""):
        if required:
            raise FieldError(where, f"{what}: a number is needed")
        return None
    try:
        v = float(s)
    except (TypeError, ValueError):
        raise FieldError(where, f"{what}: {s!r} is not a number") from None
    if not math.isfinite(v):
        raise FieldError(where, f"{what}: {s!r} is not a finite number")
    return v


def autorange(relayout) -> bool:
    """True when a relayout event asks for the whole range again (a double click on the plot)."""
    return bool(relayout) and any(k.endswith(".autorange") and v for k, v in relayout.items())
