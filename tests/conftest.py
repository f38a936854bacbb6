import functools

import pytest

import phevsim


@functools.lru_cache(maxsize=None)
def _run(vehicle, cycle, dt_s=0.01, soc0=None):
    return phevsim.simulate(vehicle, cycle, dt_s=dt_s, soc0=soc0)


@pytest.fixture(scope="session")
def sim():
    """Cached simulations shared by the tests of one worker: sim(vehicle, cycle, dt_s, soc0)."""
    return _run
