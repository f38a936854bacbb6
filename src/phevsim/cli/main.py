"""phevsim command line: a thin layer over the Python API (see README for every command). Each command
group lives in its own module of this package and registers on the one typer ``app`` (``cli.common``);
this module imports them in the order ``phevsim --help`` lists them and holds the entry point."""
from __future__ import annotations

import sys

import typer

from .common import app, err


def _version(value: bool):
    if value:
        from .. import __version__
        sys.stdout.write(f"phevsim {__version__}\n")
        raise typer.Exit(0)


@app.callback()
def _main_options(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                               help="print the version and exit")):
    """phevsim: forward-looking PHEV simulator (PTTR reference vehicle)."""


def main():
    try:
        rc = app(standalone_mode=False)
    except typer.TyperException as e:   # the parser's errors (bad option or value): one line, exit 2
        msg = e.format_message() if hasattr(e, "format_message") else str(e)
        if type(e).__name__ == "NoArgsIsHelpError":   # `phevsim` alone: the help, as before
            print(msg, file=sys.stderr)
        else:
            print(f"phevsim: error: {' '.join(msg.split())}", file=sys.stderr)
        sys.exit(getattr(e, "exit_code", 2))
    except (KeyboardInterrupt, typer.Abort):
        err.print("phevsim: interrupted")
        sys.exit(130)
    sys.exit(rc if isinstance(rc, int) else 0)


if __name__ == "__main__":
    main()


# the command groups register on `app` as they are imported (the order of `phevsim --help`)
from . import run as _run  # noqa: E402,F401
from . import vehicle as _vehicle  # noqa: E402,F401
from . import events as _events  # noqa: E402,F401
from . import calibrate as _calibrate  # noqa: E402,F401
from . import study as _study  # noqa: E402,F401
from . import gui as _gui  # noqa: E402,F401
from . import validation as _validation  # noqa: E402,F401
from . import report as _report  # noqa: E402,F401
from . import compare as _compare  # noqa: E402,F401
