"""Layouts generated from what the components declare.

A component module that keeps state between steps declares it as ``STATE``: a tuple of
``(name, numpy type, initial value, description)``. The loop's state is one numpy structured record
whose fields are the declared ones, each named ``<component>_<name>`` (``chassis_speed_mps``,
``transmission_gear``), so the compiled loop reads and writes it by name (``ks.transmission_gear``)
and nothing is numbered by hand. The record is what the loop keeps between chunks of a run.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .jit import kernel


def state_dtype(groups) -> np.dtype:
    """The structured dtype of the declared state: ``groups`` is ``[(component name, STATE), ...]``."""
    fields = []
    for comp, decl in groups:
        for name, typ, _init, _doc in decl:
            fields.append((f"{comp}_{name}", typ))
    names = [f for f, _ in fields]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ValueError(f"state declared twice: {sorted(dup)}")
    return np.dtype(fields, align=True)   # (aligned fields: the compiled loop reads them at full speed)


_INITIAL: dict = {}   # (groups, dtype) -> the record at the declared initial values


def initial_state(groups, dtype: np.dtype | None = None, **values) -> np.recarray:
    """A one-record array of the declared state at its declared initial values; ``values`` override
    fields by their full name (``chassis_speed_mps=3.0``)."""
    dtype = dtype or state_dtype(groups)
    template = _INITIAL.get((groups, dtype))
    if template is None:   # (built once per layout; each call copies it)
        template = np.zeros(1, dtype).view(np.recarray)
        for comp, decl in groups:
            for name, _typ, init, _doc in decl:
                template[0][f"{comp}_{name}"] = init
        _INITIAL[(groups, dtype)] = template
    rec = template.copy()
    for k, v in values.items():
        if k not in dtype.names:
            raise KeyError(f"no state field {k!r}")
        rec[0][k] = v
    return rec



# ---- the books: accounts and record channels -------------------------------------------------------
# A component module that books energy or statistics declares ``ACCOUNTS`` (a tuple of :class:`Account`),
# the rows it gives the energy audit as ``AUDIT_ROWS`` (a tuple of :class:`AuditRow`), and the time-series
# channels it records as ``CHANNELS`` (a tuple of :class:`Channel`). ``phevsim.core.accounts`` lays them out
# (an index per name, the integer constants the compiled loop books by) and ``phevsim.core.audit`` closes the
# books from the declared roles.

ROLES = ("source", "flow", "loss", "sink", "stored", "statistic")
ROLE_DOC = {
    "source": "energy that enters the car (the audit's sources)",
    "flow": "energy passing between two components (the audit's rows; their in - out is the loss)",
    "loss": "energy lost outside any row (the audit's losses)",
    "sink": "energy the car gives its surroundings as work (the audit's sinks)",
    "stored": "a change of energy stored in the car (the audit's stored change)",
    "statistic": "a run statistic or a view of energy counted elsewhere: not in the closure",
}


class Account(NamedTuple):
    """One accumulated quantity. ``role``: one of :data:`ROLES`; for the closure's roles (source, loss,
    sink, stored) ``label`` is the audit entry it adds into (its own name if None) and ``sign`` the sign it
    adds with (the battery's stored-energy change counts, negated, as the energy it released)."""
    name: str
    unit: str
    role: str
    doc: str
    label: str | None = None
    sign: float = 1.0


class AuditRow(NamedTuple):
    """A component's row of the energy audit: energy in and out, positive (driving) and negative
    (back-driven), each a signed sum of accounts ``{account: sign}``; its loss is in - out."""
    component: str
    in_pos: dict
    in_neg: dict
    out_pos: dict
    out_neg: dict


class Channel(NamedTuple):
    """One column of the time-series record. ``kind``: "float" or "int" (a state, flag or count, written
    as a float by the loop and cast on output). ``initial``: what row 0 (the state before the first step)
    holds: "held" (the first record's value: slow states), "zero" (a flow, nothing yet) or the name of a
    start value of the run ("time", "target_speed", "speed", "soc")."""
    name: str
    unit: str
    kind: str
    initial: str
    doc: str


START_VALUES = ("time", "target_speed", "speed", "soc")


def offset(declared, name: str) -> int:
    """The position of the account or channel ``name`` in a component's own declarations (its ``ACCOUNTS``
    or ``CHANNELS``): a component that books its own accounts adds it to the first index of its group, which
    the loop passes in (``accounts.A0_<GROUP>``, ``accounts.C0_<GROUP>``). A name not declared there is refused."""
    for i, d in enumerate(declared):
        if d.name == name:
            return i
    raise ValueError(f"{name!r} is not among the declared {[d.name for d in declared]}")


def book_layout(groups):
    """(accounts, audit rows, channels) in declaration order, from ``groups``: ``[(owner, module), ...]``,
    each module declaring any of ``ACCOUNTS``, ``AUDIT_ROWS``, ``CHANNELS``. Checked: names declared once,
    roles, kinds and initial values known, every audit row over declared accounts, every energy account
    (a role other than statistic) in the closure or in a row."""
    accounts, rows, channels, owner_of = [], [], [], {}
    for owner, mod in groups:
        for a in getattr(mod, "ACCOUNTS", ()):
            if a.role not in ROLES:
                raise ValueError(f"account {a.name!r} ({owner}): role {a.role!r} is not one of {ROLES}")
            if a.name in owner_of:
                raise ValueError(f"account {a.name!r} declared by {owner_of[a.name]} and {owner}")
            owner_of[a.name] = owner
            accounts.append((owner, a))
        rows += [(owner, r) for r in getattr(mod, "AUDIT_ROWS", ())]
        channels += [(owner, c) for c in getattr(mod, "CHANNELS", ())]
    names = {a.name for _, a in accounts}
    in_rows = set()
    for owner, r in rows:
        for side in (r.in_pos, r.in_neg, r.out_pos, r.out_neg):
            bad = set(side) - names
            if bad:
                raise ValueError(f"audit row {r.component!r} ({owner}): no account {sorted(bad)}")
            in_rows |= set(side)
    for owner, a in accounts:
        if a.role == "flow" and a.name not in in_rows:
            raise ValueError(f"account {a.name!r} ({owner}) is a flow but in no audit row")
    seen = {}
    for owner, c in channels:
        if c.name in seen:
            raise ValueError(f"channel {c.name!r} declared by {seen[c.name]} and {owner}")
        seen[c.name] = owner
        if c.kind not in ("float", "int"):
            raise ValueError(f"channel {c.name!r} ({owner}): kind {c.kind!r}")
        if c.initial not in ("held", "zero") + START_VALUES:
            raise ValueError(f"channel {c.name!r} ({owner}): initial {c.initial!r}")
    return accounts, rows, channels


@kernel
def book_signed(acc, i_pos, i_neg, p, dt):
    """Books the power ``p`` [W] over ``dt`` into the account ``i_pos`` when it is >= 0, else into ``i_neg``
    (a flow that runs both ways has a positive and a negative account)."""
    if p >= 0.0:
        acc[i_pos] += p * dt
    else:
        acc[i_neg] += p * dt
