import functools

import pytest
from hypothesis import settings

import phevsim

# property tests draw the same examples on every run (CI must not turn red by chance); set
# HYPOTHESIS_PROFILE=explore locally to search afresh
settings.register_profile("deterministic", derandomize=True, deadline=None)
settings.register_profile("explore", deadline=None)
settings.load_profile(__import__("os").environ.get("HYPOTHESIS_PROFILE", "deterministic"))


@functools.lru_cache(maxsize=None)
def _run(vehicle, cycle, dt_s=0.01, soc0=None):
    return phevsim.simulate(vehicle, cycle, dt_s=dt_s, soc0=soc0)


@pytest.fixture(scope="session")
def sim():
    """Cached simulations shared by the tests of one worker: sim(vehicle, cycle, dt_s, soc0)."""
    return _run
