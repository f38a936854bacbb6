"""The design of a study: one row per sample, the value of every input.

Every method except the grid first draws points in the unit cube [0, 1)^d and then maps each
coordinate through its input's inverse distribution function (``scipy.stats``), so that a Latin
hypercube or a Sobol' sequence keeps its stratification whatever the distribution:

* ``random``: independent uniform draws (``numpy.random.default_rng(seed)``): plain Monte Carlo;
* ``lhs``: a Latin hypercube (``scipy.stats.qmc.LatinHypercube``);
* ``sobol``: a scrambled Sobol' sequence (``scipy.stats.qmc.Sobol``; best with a power of 2 samples);
* ``saltelli``: SALib's sample for Sobol' indices (``SALib.sample.sobol``; N base samples give
  N (d + 2) rows, first and total order);
* ``morris``: SALib's Morris trajectories (``SALib.sample.morris``; N trajectories give N (d + 1) rows);
* ``grid``: the full factorial of every input's levels (``values``, or ``levels`` points from ``low``
  to ``high``), in the order of the inputs, the last one varying fastest.

The design depends only on the study file and the sample count: the same seed gives the same rows,
so a resumed study finds the same samples.
"""
from __future__ import annotations

import itertools
import warnings

import numpy as np
import pandas as pd
from scipy import stats
from scipy.stats import qmc

from .spec import InputSpec, Study, StudyError

DEFAULT_SAMPLES = {"random": 64, "lhs": 64, "sobol": 64, "saltelli": 64, "morris": 10}
_EPS = 1e-12   # unit-cube coordinates are kept inside (0, 1): an unbounded distribution's ppf(0) is -inf


def ppf(inp: InputSpec, u: np.ndarray):
    """The input's values at the unit-cube coordinates ``u`` (its inverse distribution function)."""
    u = np.clip(np.asarray(u, float), _EPS, 1.0 - _EPS)
    d = inp.dist
    if d == "uniform":
        x = inp.low + u * (inp.high - inp.low)
    elif d == "normal":
        x = stats.norm(loc=inp.mean, scale=inp.sd).ppf(u)
    elif d == "lognormal":
        x = stats.lognorm(s=inp.sigma, scale=inp.median).ppf(u)
    elif d == "triangular":
        x = stats.triang(c=(inp.mode - inp.low) / (inp.high - inp.low), loc=inp.low, scale=inp.high - inp.low).ppf(u)
    elif d == "discrete":
        w = np.ones(len(inp.values)) if inp.weights is None else np.asarray(inp.weights, float)
        cum = np.cumsum(w) / w.sum()
        idx = np.minimum(np.searchsorted(cum, u, side="right"), len(inp.values) - 1)
        return [inp.values[i] for i in idx]
    else:   # checked with the study file
        raise StudyError(f"unknown distribution {d!r}")
    x = np.asarray(x, float)
    return np.rint(x) if inp.integer else x


def grid_levels(inp: InputSpec) -> list:
    if inp.values is not None:
        return list(inp.values)
    lv = np.linspace(inp.low, inp.high, inp.levels)
    return list(np.rint(lv) if inp.integer else lv)


def unit_problem(d: int, names) -> dict:
    """SALib's problem on the unit cube (the inputs' distributions are applied after)."""
    return {"num_vars": d, "names": list(names), "bounds": [[0.0, 1.0]] * d}


def sample_count(study: Study, samples: int | None) -> int:
    return samples or study.spec.sampling.samples or DEFAULT_SAMPLES.get(study.method, 64)


def unit_design(study: Study, samples: int | None = None) -> np.ndarray:
    """Points in the unit cube, (rows, d), for every method but the grid."""
    m = study.method
    n = sample_count(study, samples)
    d = len(study.input_paths)
    seed = study.spec.sampling.seed
    if m == "random":
        return np.random.default_rng(seed).random((n, d))
    if m == "lhs":
        return qmc.LatinHypercube(d, rng=np.random.default_rng(seed)).random(n)
    if m == "sobol":
        with warnings.catch_warnings():   # fewer than 2^k points lose some balance; the user chose n
            warnings.simplefilter("ignore", UserWarning)
            return qmc.Sobol(d, scramble=True, rng=np.random.default_rng(seed)).random(n)
    if m == "saltelli":
        from SALib.sample import sobol as salib_sobol
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return salib_sobol.sample(unit_problem(d, study.input_paths), n, calc_second_order=False, seed=seed)
    if m == "morris":
        from SALib.sample import morris as salib_morris
        return salib_morris.sample(unit_problem(d, study.input_paths), n, num_levels=study.spec.sampling.levels,
                                   seed=seed)
    raise StudyError(f"{study.label}: sampling.method: {m!r} has no unit-cube design")


def design(study: Study, samples: int | None = None) -> tuple[pd.DataFrame, np.ndarray | None]:
    """(design, unit points): a DataFrame with ``sample`` (0, 1, ...) and one column per input, and the
    unit-cube points it came from (None for a grid), which SALib's Morris analysis needs."""
    paths = study.input_paths
    if study.method == "grid":
        levels = [grid_levels(study.spec.inputs[p]) for p in paths]
        rows = list(itertools.product(*levels))
        df = pd.DataFrame(rows, columns=paths)
        unit = None
    else:
        unit = unit_design(study, samples)
        df = pd.DataFrame({p: ppf(study.spec.inputs[p], unit[:, j]) for j, p in enumerate(paths)})
    df.insert(0, "sample", np.arange(len(df), dtype=np.int64))
    for p in paths:   # one type per column: numbers as float64, except whole-number inputs
        col = df[p]
        if col.map(lambda v: isinstance(v, bool)).all():
            df[p] = col.astype(bool)
        elif col.map(lambda v: isinstance(v, str)).all():
            df[p] = col.astype(object)
        else:
            df[p] = col.astype(np.float64)
    return df, unit


def value_of(x):
    """A design cell as the plain Python value a vehicle field takes (whole floats of an integer input
    stay floats: pydantic takes 3.0 for an int field)."""
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    return x
