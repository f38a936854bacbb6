"""Layouts generated from what the components declare.

A component module that keeps state between steps declares it as ``STATE``: a tuple of
``(name, numpy type, initial value, description)``. The loop's state is one numpy structured record
whose fields are the declared ones, each named ``<component>_<name>`` (``chassis_speed_mps``,
``transmission_gear``), so the compiled loop reads and writes it by name (``ks.transmission_gear``)
and nothing is numbered by hand. The record is what the loop keeps between chunks of a run.
"""
from __future__ import annotations

import numpy as np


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


def initial_state(groups, dtype: np.dtype | None = None, **values) -> np.recarray:
    """A one-record array of the declared state at its declared initial values; ``values`` override
    fields by their full name (``chassis_speed_mps=3.0``)."""
    dtype = dtype or state_dtype(groups)
    rec = np.zeros(1, dtype).view(np.recarray)
    for comp, decl in groups:
        for name, _typ, init, _doc in decl:
            rec[0][f"{comp}_{name}"] = init
    for k, v in values.items():
        if k not in dtype.names:
            raise KeyError(f"no state field {k!r}")
        rec[0][k] = v
    return rec

