"""The fuzz campaign: random vehicles, cycles, steps and switches through the whole simulation, with the
property tests' strategies (tests/vehicle/test_vehicle_properties.py), and the plausibility warnings checked
against the physics they guard.

Every drawn case must:

* finish, or be refused with an InputError for a documented reason (any other exception fails);
* stay finite and close its energy audit (test_vehicle_properties' checks);
* keep every other invariant of test_vehicle_properties (losses >= 0, SOC, pedals, engine, motor and
  battery limits, no fuel in CD, no energy from nowhere, the red line);
* carry the warnings its figures call for, and only those: a peak deceleration (acceleration) above
  mu x (1 + margin) has ``decel_beyond_grip`` (``accel_beyond_grip``), a step beyond the converged range
  ``time_step``, a trace miss above the limit ``trace_miss``; every warning is a dict of the documented
  form with finite numbers;
* with the brakes broken on purpose (a friction force far beyond the grip, the traction limit off) on a
  cycle with a hard stop, fire ``decel_beyond_grip``;
* on the performance events, carry the grip warnings exactly when the launch's peak acceleration or the
  stop's peak deceleration passes the grip.

In ``make test`` the campaign is bounded (the deterministic CI profile, a few dozen cases) and any
failure stops it. ``make fuzz`` runs it long: PHEVSIM_FUZZ_EXAMPLES cases per shard (10 000 in all over
the two shards, within the 20-minute budget stated in the Makefile), with fresh random draws; a crash,
a non-finite value, an audit that does not close or a wrong warning stops it at once (and hypothesis
shrinks the case), while a case that breaks one of the other invariants is recorded with its draw and
the campaign goes on: at the end the shard fails with every kind of violation found, its count and a
reproducer.
"""
from __future__ import annotations

import math
import os
import warnings

import numpy as np
from hypothesis import HealthCheck, assume, given, note, seed, settings
from hypothesis import strategies as st

from phevsim.vehicle import plausibility as plaus
from phevsim.errors import InputError
from test_vehicle_properties import (CHECKS, check_all, check_audit, check_finite, dts, load, make_cycle,
                                     random_segments, run, soc0s, vehicles)

_N = int(os.environ.get("PHEVSIM_FUZZ_EXAMPLES", "0") or 0)
# the long campaign draws afresh (a seed per shard, printed by hypothesis on a failure); the bounded one
# is the CI profile's deterministic draw
_LONG = dict(derandomize=False, database=None) if _N else {}


def _settings(default_examples):
    return settings(max_examples=_N or default_examples, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                           HealthCheck.data_too_large], **_LONG)


FUZZ_CYCLES = st.one_of(st.sampled_from(["steps", "ramps", "hill8", "stop_and_go"]), random_segments)
FUZZ_DTS = st.one_of(dts, st.sampled_from([0.02, 0.1]))
WARNING_KEYS = {"code", "figure", "value", "limit", "message"}
# what must hold in every case, whatever the vehicle: the run finishes, stays finite, closes its audit and
# states its warnings right; a failure stops the campaign (and hypothesis shrinks it)
HARD = (check_finite, check_audit)
# the model's other invariants (component limits, losses, bounds): in the long campaign a case that breaks
# one is recorded with its draw and the campaign goes on, so that one run lists every kind found
SOFT = [c for c in CHECKS if c not in HARD]


def check_warnings(r):
    """The warnings are of the documented form, and each fires exactly when its figure crosses its limit."""
    s, cfg = r.summary, r.vehicle
    ws = s["warnings"]
    codes = {w["code"] for w in ws}
    for w in ws:
        assert set(w) == WARNING_KEYS, w
        assert isinstance(w["message"], str) and w["message"]
        for k in ("value", "limit"):
            assert w[k] is None or math.isfinite(w[k]), w
    lim = plaus.grip_limit_g(cfg) * (1 + plaus.GRIP_MARGIN)
    pk = s["peaks"]
    assert (pk["peak_decel_g"] is not None and pk["peak_decel_g"] > lim) == ("decel_beyond_grip" in codes)
    assert (pk["peak_accel_g"] is not None and pk["peak_accel_g"] > lim) == ("accel_beyond_grip" in codes)
    assert (r.dt_s > plaus.CONVERGED_DT_S + 1e-12) == ("time_step" in codes)
    assert (s["trace_miss_pct"] > plaus.TRACE_MISS_LIMIT_PCT) == ("trace_miss" in codes)
    if s["distance_km"] * 1000.0 >= plaus.MIN_DISTANCE_PER_KM_M:
        assert s["electric_wh_per_km"] is not None and "per_km_null" not in codes
    else:
        assert s["electric_wh_per_km"] is None and "per_km_null" in codes
    nec = s["net_energy_pct_of_fuel"]
    assert (nec is not None and abs(nec) > plaus.NEC_LIMIT_PCT) == ("charge_not_balanced" in codes)


def _run_or_reject(veh, cycle, soc0, dt):
    try:
        return run(veh, cycle, soc0, dt)
    except InputError as e:      # a step too long for a rating budget: the documented refusal
        assert "peak_duration_s" in str(e) and "time step" in str(e), str(e)
        assume(False)


def _campaign(veh, cycle, soc0, dt, found, ran):
    note(f"cycle {cycle!r}, soc0 {soc0!r}, dt {dt}")
    r = _run_or_reject(load(*veh), make_cycle(cycle), soc0, dt)
    ran.append(1)
    for c in HARD:
        c(r)
    check_warnings(r)
    for c in SOFT:
        if found is None:
            c(r)
            continue
        try:
            c(r)
        except AssertionError as e:
            found.append({"check": c.__name__, "error": str(e).splitlines()[0],
                          "case": f"vehicle={veh!r}, cycle={cycle!r}, soc0={soc0!r}, dt={dt!r}"})


def _shard(seed_value):
    """The campaign of one shard. Bounded (make test): every check stops it at once. Long (make fuzz):
    the hard checks stop it, the other invariants are collected and listed at the end (and fail it)."""
    found = [] if _N else None
    ran = []

    @seed(seed_value)
    @_settings(12)
    @given(veh=vehicles(), cycle=FUZZ_CYCLES, soc0=soc0s, dt=FUZZ_DTS)
    def campaign(veh, cycle, soc0, dt):
        _campaign(veh, cycle, soc0, dt, found, ran)
    campaign()
    summary = (f"fuzz shard {seed_value}: {len(ran)} cases simulated, none crashed, went non-finite, left its "
               f"audit open or stated a wrong warning; {len(found or [])} broke another invariant")
    if _N:
        warnings.warn(summary)
    if found:
        kinds = {}
        for f in found:
            kinds.setdefault(f["check"], []).append(f)
        lines = [summary + ":"]
        for k, fs in kinds.items():
            lines.append(f"  {k}: {len(fs)} cases, e.g.")
            lines += [f"    {f['error']} -- {f['case']}" for f in fs[:3]]
        raise AssertionError("\n".join(lines))


def test_fuzz_shard_a():
    _shard(19)


def test_fuzz_shard_b():
    _shard(20)


@_settings(6)
@given(preset=st.sampled_from(["thesis", "original", "stock", "pttr"]),
       force=st.floats(45000.0, 90000.0, allow_nan=False), mu=st.floats(0.5, 1.0, allow_nan=False),
       dt=st.sampled_from([0.005, 0.01, 0.02]))
def test_fuzz_broken_brakes_fire_the_grip_warning(preset, force, mu, dt):
    """Brakes far beyond the grip, no traction limit, a hard stop from 26 m/s: the stop is beyond the
    tyres and must carry decel_beyond_grip."""
    ov = {"brakes.max_force_n": force, "traction.friction_coefficient": mu, "traction.enabled": False}
    if preset == "stock":
        ov["controller.mode"] = "cs"
    r = run(load(preset, ov), make_cycle("steps"), 0.9, dt)
    check_all(r)
    codes = {w["code"] for w in r.summary["warnings"]}
    assert "decel_beyond_grip" in codes, (r.summary["peaks"], codes)
    assert np.isfinite(r.summary["peaks"]["peak_decel_g"])


@_settings(6)
@given(veh=vehicles(modes=("auto",)), mode=st.sampled_from(["hybrid", "engine"]), dt=st.sampled_from([0.005, 0.01, 0.02]))
def test_fuzz_performance_events_state_their_grip(veh, mode, dt):
    """The performance events of random vehicles: the braking and launch figures carry the grip warning
    exactly when they pass mu x (1 + margin), with the traction limit on or off."""
    from phevsim.events.performance import run_performance
    preset, ov = veh
    if preset == "stock" and mode == "hybrid":
        mode = "engine"
    if preset == "series" and mode == "engine":   # (its engine never drives the wheels: refused)
        mode = "hybrid"
    try:
        figs, res = run_performance(load(preset, ov), mode, dt_s=dt)
    except InputError as e:
        assert "peak_duration_s" in str(e) and "time step" in str(e), str(e)
        assume(False)
    check_finite(res)
    check_audit(res)
    lim = plaus.grip_limit_g(res.vehicle) * (1 + plaus.GRIP_MARGIN)
    codes = {w["code"] for w in figs["warnings"]}
    dec, acc = figs.get("braking_peak_decel_g"), figs.get("launch_peak_accel_g")
    assert (dec is not None and dec > lim) == ("decel_beyond_grip" in codes), (dec, lim, codes)
    assert (acc is not None and acc > lim) == ("accel_beyond_grip" in codes), (acc, lim, codes)
