"""The summary-only path with a shared RunCache gives exactly the summary of phevsim.simulate."""
import numpy as np
import pytest

import phevsim
from phevsim.core.simulate import RunCache
from phevsim.vehicle.pack import PackCache, Vehicle, build


@pytest.mark.parametrize("vehicle,cycle,soc0", [("thesis", "udds", None), ("stock", "hwfet", None),
                                                 ("thesis", "us06", 0.2), ("original", "505", None)])
def test_summary_only_equals_the_full_run(vehicle, cycle, soc0):
    veh = phevsim.load_vehicle(vehicle)
    cyc = phevsim.load_cycle(cycle)
    full = phevsim.simulate(veh, cyc, dt_s=0.1, soc0=soc0)
    cache = RunCache()
    for _ in range(2):   # the second run takes everything from the cache
        fast = phevsim.simulate(veh, cyc, dt_s=0.1, soc0=soc0, summary_only=True, cache=cache)
        assert fast.timeseries is None
        assert fast.summary == full.summary
        assert fast.audit.as_dict() == full.audit.as_dict()
    n_sections = len(Vehicle._fields)   # each packed once, then taken from the cache
    assert cache.packs.hits >= n_sections and cache.packs.misses == n_sections


def test_a_cache_shared_by_samples_that_differ_gives_each_its_own_summary():
    cyc = phevsim.load_cycle("udds")
    cache = RunCache()
    for mass, cap in [(2100.0, 19.0), (2400.0, 19.0), (2100.0, 22.0), (2100.0, 19.0)]:
        veh = phevsim.load_vehicle("thesis", {"chassis.mass_kg": mass, "battery.cell_capacity_ah": cap})
        ref = phevsim.simulate(veh, cyc, dt_s=0.1).summary
        assert phevsim.simulate(veh, cyc, dt_s=0.1, summary_only=True, cache=cache).summary == ref
    # the engine, motor and every section that did not change were packed once
    assert cache.packs.misses < 18 + 6


def test_a_cycle_the_cache_has_run_is_validated_once_and_a_new_one_every_time(monkeypatch):
    from phevsim.cycles import Cycle
    calls = []
    real = Cycle.validate
    monkeypatch.setattr(Cycle, "validate", lambda self: (calls.append(self.name), real(self))[1])
    cyc = phevsim.load_cycle("udds")
    cache = RunCache()
    veh = phevsim.load_vehicle("thesis")
    first = phevsim.simulate(veh, cyc, dt_s=0.1, summary_only=True, cache=cache).summary
    n = len(calls)
    assert n >= 1
    assert phevsim.simulate(veh, cyc, dt_s=0.1, summary_only=True, cache=cache).summary == first
    assert len(calls) == n   # known to the cache: not validated again
    bad = phevsim.load_cycle("udds")
    bad.speed_mps = bad.speed_mps.copy()
    bad.speed_mps[5] = float("nan")
    with pytest.raises(phevsim.InputError, match="speed"):   # a cycle object it has not run: checked
        phevsim.simulate(veh, bad, dt_s=0.1, summary_only=True, cache=cache)


def test_pack_cache_reuses_equal_sections_and_is_bounded():
    cfg = phevsim.load_vehicle("thesis")
    c = PackCache(max_entries=20)
    a = build(cfg, c)
    b = build(phevsim.load_vehicle("thesis", {"motor.efficiency_scale": 0.9}), c)
    assert a.engine is b.engine and a.motor is not b.motor
    assert _same(a, build(cfg))          # what the cache gives is what a fresh build packs
    assert not _same(b.motor, a.motor)
    assert len(c._packs) <= 20


def _same(x, y) -> bool:
    if isinstance(x, tuple):
        return len(x) == len(y) and all(_same(a, b) for a, b in zip(x, y))
    if isinstance(x, np.ndarray):
        return x.shape == y.shape and bool(np.array_equal(x, y, equal_nan=True))
    return x == y or (x != x and y != y)


@pytest.mark.parametrize("vehicle", ["thesis", "stock", "original"])
def test_a_samples_vehicle_is_the_one_load_vehicle_resolves_and_fails_the_same(vehicle, tmp_path):
    from phevsim.errors import InputError
    from phevsim.studies.events import Context
    from phevsim.studies.spec import load_study
    s = load_study({"name": "v", "vehicle": vehicle, "events": [{"type": "cycle", "cycle": "udds"}],
                    "outputs": ["udds.fuel_kg"], "inputs": {"chassis.mass_kg": {"low": 1, "high": 2}}})
    ctx = Context(s.worker_payload())
    cases = [{}, {"chassis.mass_kg": 2300.0, "motor.efficiency_scale": 0.8},
             {"thermal.motor.shutdown_c": 170.0}, {"transmission.ratios": [4.0, 2.9, 1.9, 1.4, 1.0, 0.75]},
             {"advancements.brake_split": False, "chassis.mass_kg": 2000.0},
             {"inverter.efficiency": 1.2}, {"chassis.mass_kg": float("nan")}, {"controller.mode": "warp"},
             {"transmission.full_pedal_upshift_rpm": 9000.0}, {"accessories.supply": "alternator"}]
    refused = 0
    for ov in cases:
        try:
            want = phevsim.load_vehicle(vehicle, ov)
        except InputError as e:
            refused += 1
            with pytest.raises(InputError) as got:
                ctx.vehicle(ov)
            assert str(got.value) == str(e), ov
            continue
        assert ctx.vehicle(ov) == want, ov
    assert refused >= 4
