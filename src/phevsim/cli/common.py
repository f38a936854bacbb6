"""The command line's shared pieces: the typer app every command registers on, the consoles, the
options several commands take, the guard that turns bad input into one line and exit code 2, and the
JSON and table helpers. Every command group's module of ``phevsim.cli`` imports them from here, so that
none of them needs another's commands."""
from __future__ import annotations

import functools
import json
import re
import sys
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from ..vehicle import config as cfgmod
from ..errors import InputError, SimulationError
from ..reporting.jsonsafe import clean

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, rich_markup_mode=None,
                  help="phevsim: forward-looking PHEV simulator (PTTR reference vehicle).")
vehicle_app = typer.Typer(add_completion=False, no_args_is_help=True, help="Vehicle presets and files.")
app.add_typer(vehicle_app, name="vehicle")
# piped output (files, CI logs) gets 120 columns so that tables are not cut to rich's default 80
out = Console() if sys.stdout.isatty() else Console(width=120)
err = Console(stderr=True)


def emit_json(obj):
    sys.stdout.write(json.dumps(clean(obj), indent=2) + "\n")


# the Python API's argument names and the flags the commands give them by (errors name the flag)
API_FLAGS = {"dt_s": "--dt", "output_dt_s": "--output-dt", "soc0": "--soc0", "fault": "--fault",
             "channels": "--channels", "launch_target_mph": "--launch-target-mph", "ignore_columns": "--ignore-columns"}
_API_ARG = re.compile(r"(^|\(|, |; |\bthe time step \(|\blonger )(" + "|".join(sorted(API_FLAGS, key=len, reverse=True))
                      + r")\b")


def cli_message(msg: str) -> str:
    """An API error in the command line's words: the argument names (``dt_s``) become flags (``--dt``)."""
    return _API_ARG.sub(lambda m: m.group(1) + API_FLAGS[m.group(2)], msg)


def guarded(fn):
    """Bad input: one line on stderr and exit 2. A broken simulation: one line and exit 1."""
    @functools.wraps(fn)
    def wrapper(*a, **kw):
        try:
            return fn(*a, **kw)
        except InputError as e:
            sys.stderr.write(f"phevsim: error: {cli_message(' '.join(str(e).split()))}\n")
            raise typer.Exit(2)
        except SimulationError as e:
            sys.stderr.write(f"phevsim: simulation stopped: {' '.join(str(e).split())}\n")
            raise typer.Exit(1)
        except OSError as e:  # a file the user named cannot be read or written
            where = e.filename if e.filename is not None else ""
            sys.stderr.write(f"phevsim: error: {where}: {e.strerror or e}\n")
            raise typer.Exit(2)
    return wrapper


def check_new_file(path: Optional[Path], force: bool, what: str):
    if path is None:
        return
    if path.exists() and not force:
        raise InputError(f"{what} {path}: the file exists; pass --force to overwrite it")
    suffix = path.suffix.lower()
    if what == "--out" and suffix not in (".csv", ".parquet"):
        raise InputError(f"--out {path}: write .csv or .parquet")
    if what == "--plot" and suffix not in (".png", ".pdf", ".svg"):
        raise InputError(f"--plot {path}: write .png, .pdf or .svg")


VehicleOpt = typer.Option(cfgmod.DEFAULT_VEHICLE, "--vehicle", "-v",
                          help=f"preset name ({', '.join(cfgmod.preset_names())}) or YAML file")
SetOpt = typer.Option(None, "--set", "-s", help="override a parameter: section.field=value (repeatable)")
JsonOpt = typer.Option(False, "--json", help="print the result as one JSON object")
FaultOpt = typer.Option(None, "--fault", help="inverter@T (until the next key cycle), inverter@T1..T2, inverter@T!")


def fmt(x, nd=3):
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{nd}f}"
    return str(x)


def print_warnings(ws):
    """The plausibility warnings under a table, one line each (phevsim.vehicle.plausibility)."""
    from ..vehicle.plausibility import format_warning
    for w in ws or ():
        out.print(format_warning(w), style="yellow", markup=False, highlight=False)
