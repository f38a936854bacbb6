"""The Dash application of ``phevsim gui``: the page put together from its groups, each with its
layout and its callbacks (:mod:`.vehicle_panel`, :mod:`.run_panel`, :mod:`.results`, :mod:`.compare`,
:mod:`.validation_panel`, :mod:`.downloads`; shared pieces in :mod:`.page`).

:class:`Gui` holds the three parts of a server: the Dash app, the pool of worker processes that run
the simulations (:mod:`.jobs`) and the sessions with their runs and uploads (:mod:`.sessions`). The
groups' callbacks reach them, and the session's vehicle and runs, through the :class:`Gui` they are
registered with.
"""
from __future__ import annotations

from dash import Dash, dcc, html

from ..vehicle import config as cfgmod
from .. import cycles as cycmod
from ..errors import InputError
from ..core.simulate import load_vehicle
from . import compare, downloads, jobs, page, results, run_panel, validation_panel, vehicle_panel
from . import editor as ed
from .sessions import MAX_RUNS_PER_SESSION, MAX_UPLOAD_BYTES, SessionStore

GROUPS = (page, vehicle_panel, run_panel, results, compare, validation_panel, downloads)


class Gui:
    """A phevsim GUI server's parts: ``app`` (Dash), ``pool`` (worker processes), ``store`` (sessions)."""

    def __init__(self, workers: int = 2, store: SessionStore | None = None):
        self.pool = jobs.WorkerPool(workers)
        self.store = store or SessionStore(on_drop=self.pool.cancel_session)
        if self.store.on_drop is None:
            self.store.on_drop = self.pool.cancel_session
        self.app = Dash(__name__, title="phevsim", suppress_callback_exceptions=True, update_title=None,
                        assets_ignore=".*")
        self.app.index_string = page.INDEX
        # a callback request carries at most one upload (100 MB, base64: 4/3) and its other arguments
        self.app.server.config["MAX_CONTENT_LENGTH"] = int(MAX_UPLOAD_BYTES * 4 / 3) + 8 * 2**20
        self.app.layout = self.layout
        self._closed = False
        for group in GROUPS:
            group.register(self)

    def close(self):
        if self._closed:
            return
        self._closed = True
        self.pool.shutdown()
        self.store.cleanup()

    # --------------------------------------------------------------------------------- layout
    def layout(self):
        """A new page: a new session, the left panel (vehicle, event, run) and the right one (the run
        picker, the tabs and their views)."""
        sid = self.store.new_id()
        self.store.get(sid)
        cfg = load_vehicle(cfgmod.DEFAULT_VEHICLE)
        cycle_opts = [{"label": n, "value": n} for n in cycmod.names() if n != "performance"]
        left = html.Div(vehicle_panel.left_panel() + run_panel.left_panel(cycle_opts), className="left")
        right = html.Div(results.header() + [
            html.Div(id="editor-container", children=vehicle_panel.editor_panel(cfg)),
            validation_panel.panel(cycle_opts), downloads.panel(),
            html.Div(id="view"),
        ], className="right")
        return html.Div([
            dcc.Store(id="session", data=sid), dcc.Store(id="job", data=None), dcc.Store(id="finished", data=None),
            dcc.Store(id="runs-version", data=0), dcc.Store(id="validation-version", data=0),
            dcc.Store(id="ts-channels", data=results.DEFAULT_CHANNELS),
            dcc.Store(id="compare-sel", data=None), dcc.Store(id="upload-js", data=0),
            dcc.Interval(id="poll", interval=run_panel.POLL_MS, disabled=True),
            html.Header([html.H1("phevsim"), html.Span("plug-in hybrid vehicle simulator", className="info"),
                         html.Span(f"this page's session keeps its last {MAX_RUNS_PER_SESSION} runs "
                                   "(the oldest is dropped first)", className="info")]),
            html.Div([left, right], className="main")])

    # --------------------------------------------------------------------------------- the session's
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
