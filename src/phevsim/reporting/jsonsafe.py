"""JSON-safe values for every JSON phevsim writes (the command line's ``--json``, a study's summary and
analyses): numpy scalars become Python numbers, floats that are not finite become null, keys strings."""
from __future__ import annotations

import math


def clean(obj):
    """``obj`` with every float that is not finite replaced by None and every numpy scalar by its
    Python value, through dicts (keys as strings), lists and tuples."""
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        try:
            return clean(obj.item())
        except (ValueError, AttributeError):
            pass
    return obj
