"""User-facing errors: one line that names the file, field or row and what is wrong."""


class InputError(ValueError):
    """Bad input from the user (vehicle file, cycle file, override, option). The CLI exits 2."""


class SimulationError(RuntimeError):
    """The simulation went non-finite or broke an invariant; names the time and the component."""


def read_user_text(path, label: str) -> str:
    """A user's text file (UTF-8, with or without a byte-order mark), or a one-line InputError naming it."""
    from pathlib import Path
    try:
        raw = Path(path).read_bytes()
    except IsADirectoryError:
        raise InputError(f"{label}: is a folder, not a file") from None
    except OSError as e:
        raise InputError(f"{label}: cannot read ({e.strerror})") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        raise InputError(f"{label}: line {line}: byte 0x{raw[e.start]:02x} is not UTF-8 text "
                         "(save the file as UTF-8)") from None
