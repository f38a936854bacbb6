"""The design: each method's stratification, the distributions' inverse functions, determinism."""
import numpy as np
import pytest
from scipy import stats

from phevsim.studies import load_study
from phevsim.studies.samplers import design, ppf
from phevsim.studies.spec import InputSpec


def study(method, samples=None, inputs=None, analysis=None, seed=3):
    d = {"name": "s", "vehicle": "thesis", "events": [{"type": "cycle", "cycle": "udds"}],
         "outputs": ["udds.fuel_kg"], "inputs": inputs or {"chassis.mass_kg": {"low": 2000, "high": 2400},
                                                           "motor.efficiency_scale": {"low": 0.7, "high": 0.9}},
         "sampling": {"method": method, "seed": seed, **({"samples": samples} if samples else {})}}
    if analysis:
        d["analysis"] = analysis
        del d["sampling"]["method"]
    return load_study(d)


def test_latin_hypercube_has_one_point_in_every_stratum_of_every_input():
    df, _ = design(study("lhs", 50))
    for col, lo, hi in (("chassis.mass_kg", 2000, 2400), ("motor.efficiency_scale", 0.7, 0.9)):
        strata = np.floor((df[col] - lo) / (hi - lo) * 50).astype(int)
        assert sorted(strata) == list(range(50))
    assert list(df["sample"]) == list(range(50))


def test_the_same_seed_gives_the_same_design_and_another_seed_another():
    for m in ("random", "lhs", "sobol"):
        a, _ = design(study(m, 16))
        b, _ = design(study(m, 16))
        c, _ = design(study(m, 16, seed=4))
        assert a.equals(b) and not a.equals(c)


def test_saltelli_and_morris_sizes():
    s = study(None, 8, analysis=["sobol"])
    df, unit = design(s)
    assert s.method == "saltelli" and len(df) == 8 * (2 + 2) and unit.shape == (32, 2)
    m = study(None, 5, analysis=["morris"])
    df, unit = design(m)
    assert m.method == "morris" and len(df) == 5 * (2 + 1)


def test_grid_is_the_full_factorial_last_input_fastest():
    s = study("grid", inputs={"battery.cell_capacity_ah": {"values": [18, 20.55, 23]},
                              "motor.peak_torque_nm": {"low": 300, "high": 400, "levels": 2}})
    df, unit = design(s)
    assert unit is None
    assert df[["battery.cell_capacity_ah", "motor.peak_torque_nm"]].values.tolist() == [
        [18, 300], [18, 400], [20.55, 300], [20.55, 400], [23, 300], [23, 400]]


@pytest.mark.parametrize("spec,dist", [
    ({"dist": "normal", "mean": 10.0, "sd": 2.0}, stats.norm(10, 2)),
    ({"dist": "lognormal", "median": 3.0, "sigma": 0.5}, stats.lognorm(s=0.5, scale=3.0)),
    ({"dist": "triangular", "low": 1.0, "mode": 2.0, "high": 5.0}, stats.triang(c=0.25, loc=1, scale=4)),
    ({"dist": "uniform", "low": -1.0, "high": 3.0}, stats.uniform(-1, 4)),
])
def test_a_large_random_sample_follows_its_distribution(spec, dist):
    u = np.random.default_rng(0).random(4000)
    x = ppf(InputSpec(**spec), u)
    assert stats.kstest(x, dist.cdf).pvalue > 0.01
    assert np.all(np.isfinite(ppf(InputSpec(**spec), np.array([0.0, 1.0]))))   # the cube's edges stay finite


def test_discrete_follows_its_weights_and_integer_rounds():
    u = np.random.default_rng(1).random(20000)
    x = ppf(InputSpec(dist="discrete", values=["eco", "normal", "sport"], weights=[1, 2, 1]), u)
    share = {v: x.count(v) / len(x) for v in ("eco", "normal", "sport")}
    assert abs(share["normal"] - 0.5) < 0.02 and abs(share["eco"] - 0.25) < 0.02
    y = ppf(InputSpec(low=1, high=6, integer=True), u)
    assert set(np.unique(y)) == {1.0, 2.0, 3.0, 4.0, 5.0, 6.0}
