"""The shipped preset files as written (each file's own values, without its ``base:`` chain), for the
advancement table: the values with an advancement are its tier's preset's own (see
:mod:`phevsim.vehicle.advancements`)."""
from __future__ import annotations

import copy
from functools import cache
from importlib import resources

import yaml

PRESET_DIR = "presets"

_MISSING = object()


@cache
def own_values(name: str) -> dict:
    """The mapping a preset file writes (its ``base:`` left in, nothing of the base merged)."""
    text = resources.files("phevsim").joinpath(PRESET_DIR, name + ".yaml").read_text()
    return yaml.safe_load(text) or {}


def own_value(name: str, path: str, default=_MISSING):
    """The value preset ``name`` writes itself at the dotted ``path``; ``default`` (or KeyError) when the
    file does not write it."""
    node = own_values(name)
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            if default is _MISSING:
                raise KeyError(f"preset {name} does not write {path}")
            return default
        node = node[part]
    return copy.deepcopy(node)
