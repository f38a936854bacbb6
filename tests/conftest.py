import functools
import sys
from pathlib import Path

import pytest
from hypothesis import settings

import phevsim

# helpers that tests of other folders share, importable from any test run (also a single file's): the
# validation tests' synthetic logs (tests/validation/test_validation_synth.py, used by the GUI's and the trust
# tests), the studies' common fixtures (tests/studies/studies_common.py), the whole-vehicle property checks
# (tests/vehicle/test_vehicle_properties.py, used by the fuzz campaign) and the scoreboard's measured log
# (tests/calibration/test_scoreboard.py, used by the report's tests)
for _shared in ("validation", "studies", "vehicle", "calibration"):
    _d = str(Path(__file__).resolve().parent / _shared)
    if _d not in sys.path:
        sys.path.insert(0, _d)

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
