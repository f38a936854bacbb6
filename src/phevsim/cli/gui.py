"""The gui command: starts the browser GUI."""
from __future__ import annotations


import typer

from .common import app, guarded
from ..errors import InputError


@app.command()
@guarded
def gui(host: str = typer.Option("127.0.0.1", "--host", help="address to listen on (default: this machine only)"),
        port: int = typer.Option(8050, "--port", help="port to listen on (0: any free port)"),
        workers: int = typer.Option(2, "--workers", help="simulation worker processes")):
    """Start the browser GUI: a local web application (prints its address; Ctrl+C stops it)."""
    from ..gui import serve
    if not 0 <= port <= 65535:
        raise InputError(f"--port {port}: must be between 0 and 65535")
    if workers < 1:
        raise InputError(f"--workers {workers}: at least 1")
    serve(host=host, port=port, workers=workers)
