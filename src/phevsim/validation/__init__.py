"""Measured-data layer: import logs, align them with a simulation, filter, compare, rebuild SOC.

    from phevsim import validation as v
    meas = v.load_measured("drive.blf", "map.yaml")          # DataFrame: time_s, speed_mps, ...
    al = v.align(result.timeseries, meas)                    # global offset by cross-correlation
    segs = v.align_segments(result.timeseries, meas, cycle)  # per-segment offsets
    m = segs.apply(meas)                                     # measured data on the simulated clock
    m = v.apply_filter(m, "moving_average:21")
    c = v.compare_signal(result.timeseries, m, "speed_mps", window=(380, 1670))
    soc = v.reconstruct_soc(meas, capacity_ah=60.0, soc0=1.0)

See docs/validation.md for the formats, the channel-map YAML, the alignment method and every
metric's formula.
"""
from . import filters
from .align import Alignment, SegmentAlignment, SegmentOffset, align, align_segments, shift_time
from .channel_map import ChannelMap, ChannelSpec, load_channel_map
from .compare import (SignalComparison, as_records, compare_scalars, compare_signal, compare_signals, pct_error,
                      r_squared, trace_miss)
from .filters import apply_filter
from .io import MeasuredSource, detect_format, load_measured, source_of
from .resample import resample
from .soc import estimate_capacity_ah, reconstruct_soc

__all__ = ["load_measured", "load_channel_map", "ChannelMap", "ChannelSpec", "MeasuredSource", "source_of",
           "detect_format", "resample", "align", "align_segments", "shift_time", "Alignment", "SegmentAlignment",
           "SegmentOffset", "filters", "apply_filter", "compare_signal", "compare_signals", "compare_scalars", "SignalComparison",
           "pct_error", "r_squared", "trace_miss", "as_records", "reconstruct_soc", "estimate_capacity_ah"]
