"""The loop's books, laid out from what the components declare (``ACCOUNTS``, ``AUDIT_ROWS`` and ``CHANNELS``
in their modules; :func:`phevsim.core.layout.book_layout`): the energy accounts and run statistics the compiled
loop accumulates (J unless named), the energy audit's rows, and the time-series record's channels. Each
name gets an index (``A[name]``, ``C[name]``) and an integer constant the loop books by (``A_FUEL``,
``C_SOC``); nothing here is numbered by hand. The order of the groups is the order of the record's
columns and of the audit's rows."""
from . import layout
from ..components import (alternator, battery, brakes, chassis, controller, dcdc, driver, engine, gearing, generator,
                          inverter, motor, thermal, torque_converter, traction, transmission)
from .layout import Channel


class _Loop:
    """What the loop itself records: the time and the schedule's target and grade."""
    CHANNELS = (
        Channel("time_s", "s", "float", "time", "time since the start"),
        Channel("target_speed_mps", "m/s", "float", "target_speed", "the schedule's speed"),
        Channel("grade", "-", "float", "held", "road grade, rise / run"),
    )


# the engine and its transmission, the pack to the motor, the fixed gear stages to the wheels, then what
# only consumes or records (the order of the record's columns and of the audit's rows)
BOOK_GROUPS = (("loop", _Loop), ("chassis", chassis), ("driver", driver), ("controller", controller),
               ("engine", engine), ("transmission", transmission), ("torque_converter", torque_converter),
               ("battery", battery), ("inverter", inverter), ("motor", motor), ("gearing", gearing), ("dcdc", dcdc),
               ("alternator", alternator), ("generator", generator), ("brakes", brakes), ("thermal", thermal),
               ("traction", traction))

_accounts, _rows, _channels = layout.book_layout(BOOK_GROUPS)
ACCOUNT_DECL = {a.name: a for _, a in _accounts}            # name -> layout.Account
ACCOUNT_OWNER = {a.name: owner for owner, a in _accounts}
AUDIT_ROWS = tuple(r for _, r in _rows)                     # layout.AuditRow, in order
CHANNEL_DECL = {c.name: c for _, c in _channels}            # name -> layout.Channel
CHANNEL_OWNER = {c.name: owner for owner, c in _channels}

ACCOUNTS = [a.name for _, a in _accounts]
A = {name: i for i, name in enumerate(ACCOUNTS)}
N_ACCOUNTS = len(ACCOUNTS)

CHANNELS = [c.name for _, c in _channels]
C = {name: i for i, name in enumerate(CHANNELS)}
N_CHANNELS = len(CHANNELS)
INT_CHANNELS = tuple(c.name for _, c in _channels if c.kind == "int")

# the compiled loop's constants: A_<NAME> and C_<NAME>, plain module-level integers (numba freezes them)
for _i, _n in enumerate(ACCOUNTS):
    globals()[f"A_{_n.upper()}"] = _i
for _i, _n in enumerate(CHANNELS):
    globals()[f"C_{_n.upper()}"] = _i
# a group's first account and channel, A0_<GROUP> and C0_<GROUP>: a component that books its own accounts
# and writes its own channels is given these and adds its own offsets (layout.offset); a group's
# declarations are laid out together, in their order (checked here: a group's offsets are contiguous). A
# group that declares none gets the end of the layout, which no offset can be added to (layout.offset
# refuses a name its group does not declare)
for _g, _ in BOOK_GROUPS:
    _own = [i for i, (o, _a) in enumerate(_accounts) if o == _g]
    assert _own == list(range(_own[0], _own[0] + len(_own))) if _own else True, f"{_g}'s accounts are not contiguous"
    globals()[f"A0_{_g.upper()}"] = _own[0] if _own else N_ACCOUNTS
    _own = [i for i, (o, _c) in enumerate(_channels) if o == _g]
    assert _own == list(range(_own[0], _own[0] + len(_own))) if _own else True, f"{_g}'s channels are not contiguous"
    globals()[f"C0_{_g.upper()}"] = _own[0] if _own else N_CHANNELS
del _i, _n, _g, _own


def account_table_markdown() -> str:
    """The accounts as a Markdown table (owner, name, unit, role, what it holds)."""
    out = ["| account | owner | unit | role | what it holds |", "|---|---|---|---|---|"]
    for owner, a in _accounts:
        out.append(f"| `{a.name}` | {owner} | {a.unit} | {a.role} | {a.doc} |")
    return "\n".join(out) + "\n"


def channel_table_markdown() -> str:
    """The time-series channels as a Markdown table (owner, name, unit, type, row 0, what it holds)."""
    out = ["| channel | owner | unit | type | at t = 0 | what it holds |", "|---|---|---|---|---|---|"]
    for owner, c in _channels:
        out.append(f"| `{c.name}` | {owner} | {c.unit} | {c.kind} | {c.initial} | {c.doc} |")
    return "\n".join(out) + "\n"
