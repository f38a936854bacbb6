"""The compiled peak figures (plausibility.peaks) are numpy's (plausibility.peaks_numpy) to the last bit."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import phevsim
from phevsim.vehicle import plausibility

THESIS = phevsim.load_vehicle("thesis")
PTTR = phevsim.load_vehicle("pttr")


def _same(a: dict, b: dict):
    assert a.keys() == b.keys()
    for k in a:
        if b[k] is None or a[k] is None:
            assert a[k] is None and b[k] is None, k
        else:
            # exactly: the same operations in the same order (a NaN input: numpy's own, NaN, on both)
            assert a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])), (k, a[k], b[k])


finite = st.floats(-1e5, 1e5, allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_compiled_peaks_equal_numpys_on_drawn_series(data):
    n = data.draw(st.integers(0, 40), label="rows")
    steps = data.draw(st.lists(st.sampled_from([0.0, 1e-13, 0.01, 0.1, 1.0]), min_size=n, max_size=n), label="dt")
    df = {"time_s": np.cumsum(steps),
          "speed_mps": np.array(data.draw(st.lists(st.floats(0.0, 60.0), min_size=n, max_size=n), label="v")),
          "front_force_n": np.array(data.draw(st.lists(finite, min_size=n, max_size=n), label="front")),
          "rear_force_n": np.array(data.draw(st.lists(finite, min_size=n, max_size=n), label="rear"))}
    if data.draw(st.booleans(), label="grade"):
        df["grade"] = np.array(data.draw(st.lists(st.floats(-0.3, 0.3), min_size=n, max_size=n)))
    if data.draw(st.booleans(), label="engine"):
        df["engine_speed_rpm"] = np.array(data.draw(st.lists(st.floats(0.0, 7000.0), min_size=n, max_size=n)))
    if n and data.draw(st.booleans(), label="a NaN"):
        key = data.draw(st.sampled_from(sorted(df)))
        df[key] = df[key].copy()
        df[key][data.draw(st.integers(0, n - 1))] = math.nan
    cfg = data.draw(st.sampled_from([THESIS, PTTR]))
    _same(plausibility.peaks(df, cfg), plausibility.peaks_numpy(df, cfg))


def test_compiled_peaks_equal_numpys_on_runs():
    for veh, cycle in ((PTTR, "us06"), (THESIS, "udds")):
        res = phevsim.simulate(veh, cycle, dt_s=0.1)
        ts = res.timeseries
        _same(plausibility.peaks(ts, veh), plausibility.peaks_numpy(ts, veh))
        # (the compiled pass gave them: all inputs finite)
        cols = [np.asarray(ts[c], float) for c in ("time_s", "speed_mps", "front_force_n", "rear_force_n",
                                                    "grade", "engine_speed_rpm")]
        assert plausibility._peaks_pass(*cols, veh.chassis.mass_kg, veh.chassis.gravity_mps2,
                                        veh.traction.friction_coefficient, veh.traction.front_weight_fraction,
                                        veh.traction.cg_height_m, veh.traction.wheelbase_m,
                                        veh.engine.inertia_kgm2)[0]
    # a frame without the axle forces, and one of one row: numpy's own answer
    df = res.timeseries[["time_s", "speed_mps"]]
    _same(plausibility.peaks(df, THESIS), plausibility.peaks_numpy(df, THESIS))
    _same(plausibility.peaks(res.timeseries.iloc[:1], THESIS), plausibility.peaks_numpy(res.timeseries.iloc[:1], THESIS))
