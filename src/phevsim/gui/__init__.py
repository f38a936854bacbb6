"""phevsim's browser GUI (``phevsim gui``): a local Dash application.

    from phevsim.gui import Gui, serve
    serve(host="127.0.0.1", port=8050)      # blocks; prints the address

Parts: :mod:`.app` (the server's parts and the page put together), one module per group of the
page with its layout and callbacks (:mod:`.vehicle_panel`: the vehicle and the parameter editor;
:mod:`.run_panel`: the event, Run / Cancel and the life of a job; :mod:`.results`: the run picker,
the tabs and the result views; :mod:`.compare`; :mod:`.validation_panel`; :mod:`.downloads`),
:mod:`.page` (their shared pieces), :mod:`.specs` (the jobs built from the page's inputs),
:mod:`.jobs` (the worker processes that run the simulations), :mod:`.sessions` (each page's runs and
uploads, kept on the server), :mod:`.editor` (the parameter editor's checks), :mod:`.figures`
(plotly figures with decimation for long runs), :mod:`.views` (tables). docs/gui.md describes every
view.
"""
from __future__ import annotations

import ipaddress
import signal
import socket
import sys
import threading

from .sessions import MAX_KEPT_BYTES, MAX_RUNS_PER_SESSION, MAX_SESSIONS, MAX_UPLOAD_BYTES

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8050
DEFAULT_WORKERS = 2
SERVER_THREADS = 8

__all__ = ["Gui", "serve", "is_loopback", "MAX_RUNS_PER_SESSION", "MAX_SESSIONS", "MAX_UPLOAD_BYTES",
           "MAX_KEPT_BYTES", "DEFAULT_HOST", "DEFAULT_PORT", "DEFAULT_WORKERS"]


def __getattr__(name):
    if name == "Gui":
        from .app import Gui
        return Gui
    raise AttributeError(name)


def is_loopback(host: str) -> bool:
    """True for an address only this machine can reach (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        try:
            return all(ipaddress.ip_address(info[4][0]).is_loopback
                       for info in socket.getaddrinfo(host, None))
        except (OSError, ValueError):
            return False


def serve(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, workers: int = DEFAULT_WORKERS,
          out=sys.stdout, err=sys.stderr):
    """Start the GUI's server and block until interrupted. ``port`` 0 picks a free port. Prints the
    address on ``out`` (and, for a host other than loopback, a warning on ``err`` that the app has no
    authentication)."""
    from waitress import create_server

    from .app import Gui
    gui = Gui(workers=workers)
    try:
        server = create_server(gui.app.server, host=host, port=port, threads=SERVER_THREADS,
                               channel_timeout=600, ident="phevsim")
    except OSError as e:
        gui.close()
        from ..errors import InputError
        raise InputError(f"--host {host} --port {port}: cannot listen there ({e.strerror or e})") from None
    shown = f"[{host}]" if ":" in host else host
    url = f"http://{shown}:{server.effective_port}/"
    if not is_loopback(host):
        err.write(f"phevsim gui: warning: --host {host} is not a loopback address: anyone who can reach this "
                  f"machine on port {server.effective_port} can use the app; it has no authentication\n")
        err.flush()
    out.write(f"phevsim gui: {url} (Ctrl+C to stop; {workers} worker process(es); each page keeps its last "
              f"{MAX_RUNS_PER_SESSION} runs)\n")
    out.flush()
    def stop(signum, frame):   # a terminate signal stops the server as Ctrl+C does, with the same clean-up
        raise KeyboardInterrupt
    previous = signal.signal(signal.SIGTERM, stop) if threading.current_thread() is threading.main_thread() else None
    try:
        server.run()
    except KeyboardInterrupt:
        pass
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        server.close()
        gui.close()
