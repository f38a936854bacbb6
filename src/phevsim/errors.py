"""User-facing errors: one line that names the file, field or row and what is wrong."""


class InputError(ValueError):
    """Bad input from the user (vehicle file, cycle file, override, option). The CLI exits 2."""


class SimulationError(RuntimeError):
    """The simulation went non-finite or broke an invariant; names the time and the component."""
