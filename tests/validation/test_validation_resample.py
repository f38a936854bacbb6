"""Resampling onto a common rate: grids, interpolation methods, gaps, state columns."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from phevsim import InputError
from phevsim import validation as v
from phevsim.validation.resample import assemble, grid, interpolate, nice_rate, sample_rate


def test_grid_is_whole_multiples_of_the_step():
    g = grid(0.03, 1.0, 10.0)
    assert g[0] == pytest.approx(0.1) and g[-1] == pytest.approx(1.0) and len(g) == 10
    assert np.allclose(grid(0.0, 0.5, 4.0), [0, 0.25, 0.5])
    assert nice_rate(10.0003) == 10.0 and nice_rate(99.97) == 100.0 and nice_rate(0.99999) == 1.0
    rng = np.random.default_rng(0)
    assert sample_rate(np.cumsum(0.01 + rng.normal(0, 1e-5, 1000))) == 100.0


def test_methods():
    t = np.array([0.0, 1.0, 2.0, 4.0])
    x = np.array([0.0, 10.0, 20.0, 40.0])
    q = np.array([-0.5, 0.0, 0.5, 1.0, 1.4, 3.0, 4.0, 4.5])
    lin = interpolate(t, x, q, "linear")
    assert np.isnan(lin[0]) and np.isnan(lin[-1]) and np.allclose(lin[1:-1], [0, 5, 10, 14, 30, 40])
    prev = interpolate(t, x, q, "previous")
    assert np.allclose(prev[1:-1], [0, 0, 10, 10, 20, 40])
    near = interpolate(t, x, q, "nearest")
    assert np.allclose(near[1:-1], [0, 0, 10, 10, 20, 40]) or np.allclose(near[1:-1], [0, 10, 10, 10, 40, 40])
    gap = interpolate(t, x, q, "linear", max_gap_s=1.5)
    assert np.isnan(gap[5]) and gap[4] == pytest.approx(14)   # inside the 2 s gap: NaN
    # bin mean for down-sampling
    tt = np.arange(0, 10, 0.01)
    xx = np.where(np.arange(tt.size) % 2 == 0, 1.0, 3.0)
    m = interpolate(tt, xx, grid(0, 9.99, 1.0), "mean", rate_hz=1.0)
    assert np.allclose(m[1:], 2.0, atol=0.021)      # 100 samples a bin (±1 from float steps)


def test_resample_frame_keeps_attrs_and_holds_state_columns():
    t = np.arange(0, 10.0, 0.01)
    df = pd.DataFrame({"time_s": t, "speed_mps": t * 2.0, "gear": np.floor(t)})
    df.attrs["source"] = {"file": "x", "sample_rate_hz": None, "n_samples": len(t)}
    r = v.resample(df, 4.0)
    assert np.allclose(np.diff(r["time_s"]), 0.25)
    assert np.allclose(r["speed_mps"], r["time_s"] * 2.0)
    assert np.array_equal(r["gear"], np.floor(r["time_s"] + 1e-9))
    assert r.attrs["source"]["sample_rate_hz"] == 4.0 and df.attrs["source"]["sample_rate_hz"] is None
    r2 = v.resample(df, 4.0, method={"gear": "linear", "*": "previous"}, start_s=2.0, end_s=3.0)
    assert r2["time_s"].iloc[0] == 2.0 and r2["time_s"].iloc[-1] == 3.0 and len(r2) == 5
    r3 = v.resample(df, 1.0, method="mean", columns=["speed_mps"])
    assert list(r3.columns) == ["time_s", "speed_mps"]
    with pytest.raises(InputError, match="rate_hz must be a positive number"):
        v.resample(df, 0.0)
    with pytest.raises(InputError, match="interpolation 'cubic'"):
        v.resample(df, 1.0, method="cubic")


def test_assemble_keeps_a_shared_time_base_and_grids_different_ones():
    t = np.arange(0, 5.0, 0.1)
    df, rate = assemble({"a_v": (t, t), "b_v": (t, 2 * t)})
    assert rate is None and np.array_equal(df["time_s"], t)
    df, rate = assemble({"a_v": (t, t), "b_v": (t[::5] + 0.05, 2 * t[::5] + 0.1)})
    assert rate == 10.0 and np.allclose(df["b_v"].dropna(), 2 * df["time_s"][df["b_v"].notna()])
    df, rate = assemble({"a_v": (t, t)}, rate_hz=2.0)
    assert rate == 2.0 and len(df) == 10
