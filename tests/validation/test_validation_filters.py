"""Named filters: moving average, rolling mean by time, median, low-pass; registry and errors."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from phevsim import InputError
from phevsim import validation as v
from phevsim.validation import filters


def test_registry_lists_the_filters():
    av = filters.available()
    assert {"moving_average", "rolling_mean", "median", "lowpass"} <= set(av)
    assert "21" in av["moving_average"] and "200s" in av["rolling_mean"]


def test_moving_average_21_samples_centred_with_shrinking_ends():
    x = np.arange(100, dtype=float) ** 1.5
    y = filters.get("moving_average:21")(x)
    assert y[50] == pytest.approx(x[40:61].mean())
    assert y[0] == pytest.approx(x[:11].mean())             # 11 samples exist at the start
    assert y[-1] == pytest.approx(x[-11:].mean())
    yt = filters.get("moving_average:21,align=trailing")(x)
    assert yt[50] == pytest.approx(x[30:51].mean()) and yt[0] == x[0]
    c = np.full(50, 3.0)
    assert np.allclose(filters.get("moving_average:21")(c), 3.0)


def test_rolling_mean_by_time_on_a_non_uniform_clock():
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.05, 2.0, 2000))
    x = np.sin(t / 50.0) + rng.normal(0, 0.1, t.size)
    y = filters.get("rolling_mean:200s")(x, t)
    for i in (0, 500, 1000, 1999):
        sel = (t >= t[i] - 100.0) & (t <= t[i] + 100.0)
        assert y[i] == pytest.approx(x[sel].mean())
    yt = filters.get("rolling_mean:200s,align=trailing")(x, t)
    sel = (t > t[1000] - 200.0) & (t <= t[1000])
    assert yt[1000] == pytest.approx(x[sel].mean())
    assert np.allclose(filters.get("rolling_mean:3.5min")(x, t), filters.get("rolling_mean:210")(x, t))


def test_nan_samples_are_ignored():
    x = np.array([1.0, np.nan, 3.0, 5.0, np.nan])
    y = filters.get("moving_average:3")(x)
    assert y[1] == pytest.approx(2.0) and y[4] == pytest.approx(5.0)
    y = filters.get("rolling_mean:2s")(x, np.arange(5.0))
    assert y[1] == pytest.approx(2.0)


def test_median_removes_spikes_and_lowpass_removes_high_frequency():
    x = np.ones(50)
    x[20] = 100.0
    assert np.allclose(filters.get("median:5")(x), 1.0)
    t = np.arange(0, 60, 0.01)
    slow = np.sin(2 * np.pi * 0.1 * t)
    fast = 0.5 * np.sin(2 * np.pi * 10 * t)
    y = filters.get("lowpass:1hz")(slow + fast, t)
    assert np.abs(y - slow)[500:-500].max() < 0.02


def test_chains_and_frames():
    t = np.arange(0, 100, 0.1)
    df = pd.DataFrame({"time_s": t, "speed_mps": np.sin(t), "gear": np.repeat([1.0, 2.0], 500)})
    out = v.apply_filter(df, "median:3|moving_average:21")
    assert np.array_equal(out["time_s"], df["time_s"]) and np.array_equal(out["gear"], df["gear"])
    assert out.attrs["filters"] == ["median:3|moving_average:21"]
    step = filters.get("median:3")(df["speed_mps"].to_numpy())
    assert np.allclose(out["speed_mps"], filters.get("moving_average:21")(step))
    s = v.apply_filter(df["speed_mps"], "rolling_mean:2s", time=df["time_s"])
    assert isinstance(s, pd.Series) and s.name == "speed_mps"
    out2 = v.apply_filter(df, "moving_average:5", columns=["gear"])
    assert np.array_equal(out2["speed_mps"], df["speed_mps"]) and out2["gear"].iloc[499] == pytest.approx(1.4)


def test_custom_filter_registration():
    @filters.register("double_test", "x2 (test only)")
    def _double(vals, t, arg, **kw):
        return vals * 2
    assert np.allclose(filters.get("double_test")(np.ones(3)), 2.0)


@pytest.mark.parametrize("spec,msg", [
    ("smooth:21", "unknown filter 'smooth'"),
    ("moving_average:abc", "whole number of samples"),
    ("moving_average:0", "at least 1 sample"),
    ("rolling_mean:fast", "not a duration"),
    ("rolling_mean:200s,align=left", "align must be center or trailing"),
    ("moving_average:21,width=3", "unknown option 'width'"),
    ("lowpass:80hz", "below half the sample rate"),
    ("", "non-empty string"),
])
def test_bad_specs(spec, msg):
    t = np.arange(0, 10, 0.01)
    with pytest.raises(InputError, match=msg):
        filters.get(spec)(np.ones(t.size), t)


def test_time_filters_need_the_time():
    with pytest.raises(InputError, match="needs the time"):
        filters.get("rolling_mean:200s")(np.ones(5))
    with pytest.raises(InputError, match="uniform time base"):
        filters.get("lowpass:0.1hz")(np.ones(5), np.array([0, 1, 3, 4, 9.0]))
