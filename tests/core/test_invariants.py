"""Invariants of whole simulations: energy audit closure, non-negative losses, convergence in the time
step, physical bounds, and compiled == interpreted (NUMBA_DISABLE_JIT) results."""
import functools
import json
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import phevsim
from phevsim.units import KWH_PER_LGE

# A short user cycle with a hill (km/h and %, as a user would write it): up 4 % then down 4 %.
HILL_ROWS = [(0, 0, 0), (5, 0, 0), (25, 50, 0), (40, 50, 4), (100, 50, 4), (110, 50, 0), (120, 50, -4),
             (180, 50, -4), (190, 50, 0), (215, 0, 0), (220, 0, 0)]


@pytest.fixture(scope="module")
def hill(tmp_path_factory):
    p = tmp_path_factory.mktemp("cycles") / "hill.csv"
    t = np.arange(0, 221)
    v = np.interp(t, [r[0] for r in HILL_ROWS], [r[1] for r in HILL_ROWS])
    g = np.interp(t, [r[0] for r in HILL_ROWS], [r[2] for r in HILL_ROWS])
    p.write_text("time_s,speed_kmh,grade_pct\n" + "".join(f"{a},{b:.4f},{c:.4f}\n" for a, b, c in zip(t, v, g)))
    return str(p)


@functools.lru_cache(maxsize=None)
def _sim(vehicle, cycle, dt_s=0.01, soc0=None, overrides=()):
    veh = phevsim.load_vehicle(vehicle, dict(overrides))
    return phevsim.simulate(veh, phevsim.load_cycle(cycle), dt_s=dt_s, soc0=soc0)


CS = (("controller.mode", "cs"),)
CASES = [  # (vehicle, cycle, overrides): CD from 90 % SOC, and charge sustaining (engine + motor)
    ("thesis", "505", ()), ("original", "505", ()), ("thesis", "hill", ()), ("original", "hill", ()),
    ("thesis", "505", CS), ("original", "505", CS), ("thesis", "hill", CS), ("original", "hill", CS),
    ("stock", "505", ()), ("stock", "hill", ()),    # conventional: engine only, loads on the alternator
]
IDS = [f"{v}-{c}-{'cs' if (o or v == 'stock') else 'cd'}" for v, c, o in CASES]


def run_case(case, hill_path, **kw):
    vehicle, cycle, ov = case
    return _sim(vehicle, hill_path if cycle == "hill" else cycle, overrides=ov, **kw)


# ---------------------------------------------------------------------------------------------- audit
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_audit_closes(case, hill):
    r = run_case(case, hill)
    assert abs(r.summary["audit_residual_pct"]) < 0.1
    assert r.summary["audit_residual_pct"] == pytest.approx(r.audit.residual_pct)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_audit_closes_to_round_off(case, hill):
    """README: the audit closes to round-off when every component books at the chassis' speeds."""
    r = run_case(case, hill)
    assert abs(r.audit.residual_kwh) < 1e-6 * max(1.0, r.audit.road["required_pos_kwh"])


def test_hill_cycle_exercises_the_grade(hill):
    r = _sim("thesis", hill)
    road = r.audit.road
    assert road["grade_pos_kwh"] > 0.05 and road["grade_neg_kwh"] < -0.05
    # up and down the same height: the potential energy nearly cancels
    assert road["grade_pos_kwh"] + road["grade_neg_kwh"] == pytest.approx(0.0, abs=0.02 * road["grade_pos_kwh"])
    assert r.timeseries.grade.max() == pytest.approx(0.04, abs=1e-3)
    assert r.timeseries.grade.min() == pytest.approx(-0.04, abs=1e-3)


@pytest.mark.parametrize("case", [c for c in CASES if c[0] == "thesis"], ids=[i for i in IDS if "thesis" in i])
def test_thesis_losses_never_negative(case, hill):
    r = run_case(case, hill)
    a = r.audit.as_dict()
    for row in a["components"]:
        assert row["loss_kwh"] >= -1e-9, row
        for k in ("efficiency_driving", "efficiency_backdriven"):
            if row[k] is not None:
                assert 0.0 <= row[k] <= 1.0 + 1e-9, row
    assert a["battery_internal_loss_kwh"] >= 0.0
    for k in ("aero_kwh", "rolling_kwh", "brake_front_kwh", "brake_rear_kwh", "accessories_kwh"):
        assert a["road"][k] >= 0.0, k


def test_thesis_losses_are_real_on_both_axles(hill):
    """In CS with grade every component in both drivelines carries power and loses some."""
    rows = {x.component: x for x in _sim("thesis", hill, overrides=CS).audit.rows}
    for name in ("engine", "transmission", "front_differential", "inverter", "motor", "reducer",
                 "rear_differential", "dcdc", "battery"):
        assert rows[name].loss_kwh > 1e-5, name


def test_original_reverse_flow_reproduced_exactly(hill):
    """The original's bugs give back-driven efficiencies of exactly 1/eff (docs/spec.md, 6 and 7)."""
    r = _sim("original", hill)
    rows = {x.component: x for x in r.audit.rows}
    cfg = r.vehicle
    assert rows["inverter"].efficiency_backdriven == pytest.approx(1 / cfg.inverter.efficiency, rel=1e-6)
    assert rows["rear_differential"].efficiency_backdriven == pytest.approx(
        1 / cfg.rear_differential.efficiency, rel=1e-6)
    assert rows["inverter"].loss_kwh < rows["inverter"].in_pos_kwh * (1 / cfg.inverter.efficiency - 1)


@pytest.mark.parametrize("soc0, overrides", [(0.0, ()), (0.03, (("controller.mode", "cd"),))],
                         ids=["start-empty-auto", "forced-cd-depleted"])
def test_audit_closes_when_the_pack_hits_its_limits(soc0, overrides):
    """An empty pack cannot deliver the current asked for; energy must still be conserved."""
    r = _sim("thesis", "505", soc0=soc0, overrides=overrides)
    ts = r.timeseries
    assert ts.soc.min() >= 0.0
    assert abs(r.summary["audit_residual_pct"]) < 0.1, (
        f"residual {r.summary['audit_residual_pct']:.3f} % with {r.summary['battery_limit_clipped_s']:.1f} s "
        f"of clipped battery current")


@pytest.mark.parametrize("soc0, overrides", [(0.0, ()), (0.03, (("controller.mode", "cd"),))],
                         ids=["start-empty-auto", "forced-cd-depleted"])
def test_empty_pack_gives_no_free_energy(soc0, overrides):
    """The only sources are fuel and the pack's stored energy: what the bus draws beyond what the pack
    can deliver must not reach the motor or the accessories (no energy from nowhere)."""
    r = _sim("thesis", "505", soc0=soc0, overrides=overrides)
    other = {k: v for k, v in r.audit.sources_kwh.items() if k not in ("fuel", "battery_stored_released")}
    assert all(abs(v) < 1e-9 for v in other.values()), f"non-physical sources: {other}"


# ----------------------------------------------------------------------------------------- bounds
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_bounds_and_pedals(case, hill):
    r = run_case(case, hill)
    ts, s = r.timeseries, r.summary
    assert ts.soc.between(0.0, 1.0).all()
    assert (ts.speed_mps >= 0.0).all()
    assert (np.diff(ts.distance_m) >= -1e-12).all()
    assert ts.accel_pedal.between(0, 1).all() and ts.brake_pedal.between(0, 1).all()
    assert not ((ts.accel_pedal > 0) & (ts.brake_pedal > 0)).any()
    assert s["pedal_overlap_steps"] == 0
    assert ts.engine_efficiency.between(0, 1).all() or r.vehicle.name == "original"
    assert (ts.fuel_rate_gps >= 0).all()
    assert ((ts.gear == 0) | (ts.engine_on == 1)).all(), "in gear only with the engine on"


@pytest.mark.parametrize("soc0, cycle", [(1.0, "down"), (0.995, "down"), (0.02, "505")])
def test_soc_stays_within_0_1_at_the_edges(soc0, cycle):
    if cycle == "down":  # a long descent: regeneration into a full pack
        t = np.arange(0.0, 301.0)
        v = np.clip(np.minimum(t / 20.0, (300.0 - t) / 20.0), 0.0, 1.0) * 20.0
        c = phevsim.Cycle("down", t, v, np.full_like(t, -0.06))
    else:
        c = phevsim.load_cycle(cycle)
    veh = phevsim.load_vehicle("thesis", {"controller.mode": "cd"})
    r = phevsim.simulate(veh, c, soc0=soc0)
    assert r.timeseries.soc.between(0.0, 1.0).all()
    assert 0.0 <= r.summary["soc_end"] <= 1.0
    assert r.summary["pedal_overlap_steps"] == 0


@pytest.mark.parametrize("vehicle", ["thesis", "original"])
def test_modes_engine_and_fuel(vehicle, hill):
    target = phevsim.load_vehicle(vehicle).controller.cs_target_soc
    cd = _sim(vehicle, hill, soc0=target + 0.05).summary
    cs = _sim(vehicle, hill, soc0=target, overrides=CS).summary
    assert cd["fuel_kg"] == 0.0 and cd["engine_on_s"] == 0.0
    assert cs["fuel_kg"] > 0.0
    assert cs["engine_on_s"] == pytest.approx(cs["duration_s"], rel=0.01)
    # charge sustaining (from its target) takes less from the pack than charge depleting on the same trace
    assert cs["battery_net_kwh"] < cd["battery_net_kwh"]


@pytest.mark.parametrize("which, max_dist_err_pct", [("505", 0.5), ("hill", 1.0)])
def test_thesis_follows_the_trace(which, max_dist_err_pct, hill):
    s = _sim("thesis", hill if which == "hill" else which).summary
    assert s["trace_miss_pct"] <= 0.5
    assert abs(s["distance_error_pct"]) <= max_dist_err_pct
    assert s["mean_abs_speed_error_mph"] < 0.5
    assert s["stop_creep_mph"] < 0.1


@pytest.mark.parametrize("case", CASES[:4] + CASES[6:7], ids=IDS[:4] + IDS[6:7])
def test_summary_is_consistent_with_accounts_and_timeseries(case, hill):
    r = run_case(case, hill)
    s, ts, a = r.summary, r.timeseries, r.audit
    assert s["distance_km"] == pytest.approx(ts.distance_m.iloc[-1] / 1000.0, rel=1e-9)
    assert s["soc_end"] == pytest.approx(ts.soc.iloc[-1], abs=1e-12)
    assert s["fuel_lge"] == pytest.approx(s["fuel_energy_kwh"] / KWH_PER_LGE, rel=1e-9, abs=1e-15)
    assert KWH_PER_LGE == pytest.approx(8.90, abs=0.01)
    assert s["fuel_l"] == pytest.approx(s["fuel_kg"] / r.vehicle.engine.fuel.density_kg_per_l, abs=1e-15)
    assert s["battery_net_kwh"] == pytest.approx(s["battery_energy_out_kwh"] - s["battery_energy_in_kwh"])
    assert s["electric_wh_per_km"] == pytest.approx(1000.0 * s["battery_net_kwh"] / s["distance_km"], rel=1e-9)
    # the pack energy the audit says was released matches the SOC it used (capacity x OCV)
    from phevsim.components import battery as bmod
    from phevsim.vehicle.pack import build
    ba = build(r.vehicle).battery
    socs = np.linspace(s["soc_end"], s["soc_start"], 201)
    chem = np.trapezoid([bmod.ocv(ba, x) for x in socs], socs) * ba.capacity_c / 3.6e6
    assert a.sources_kwh["battery_stored_released"] == pytest.approx(chem, rel=0.01, abs=2e-3)
    # and it is the terminal energy plus the internal loss
    assert a.sources_kwh["battery_stored_released"] == pytest.approx(
        s["battery_net_kwh"] + a.battery_loss_kwh, rel=1e-6, abs=1e-9)


def test_cd_effective_mass_matches_neutral_composition():
    """The kernel's effective mass in electric driving is the neutral-gear composition of the components."""
    from phevsim.components import chassis, gearing, transmission
    from phevsim.vehicle.pack import build
    r = _sim("thesis", "505")
    veh = build(r.vehicle)
    wh = veh.wheels
    j_f = wh.axle_inertia_kgm2 + gearing.stage_inertia(veh.front_differential,
                                                       transmission.output_inertia(veh.transmission, 0, 0.0))
    j_r = wh.axle_inertia_kgm2 + gearing.stage_inertia(veh.rear_differential,
                                                       gearing.stage_inertia(veh.reducer, veh.motor.inertia_kgm2))
    m = chassis.effective_mass(veh.chassis, j_f, wh.front_radius_m, j_r, wh.rear_radius_m)
    assert r.timeseries.effective_mass_kg.iloc[1:].to_numpy() == pytest.approx(m, rel=1e-12)


# ---------------------------------------------------------------------------------------- time step
def _rel_steps(vehicle, cycle, overrides, key, scale_keys=None):
    vals, scales = [], []
    for dt in (0.02, 0.01, 0.005):
        s = _sim(vehicle, cycle, dt_s=dt, overrides=overrides).summary
        vals.append(s[key])
        scales.append(sum(abs(s[k]) for k in (scale_keys or [key])))
    scale = max(scales[-1], 1e-12)
    return abs(vals[0] - vals[1]) / scale, abs(vals[1] - vals[2]) / scale


CONV = [("thesis", "udds", (), "distance_km", None),
        ("thesis", "udds", (), "battery_energy_out_kwh", None),
        ("thesis", "udds", (), "battery_net_kwh", ["battery_energy_out_kwh", "battery_energy_in_kwh"]),
        ("thesis", "505", CS, "distance_km", None),
        ("thesis", "505", CS, "fuel_kg", None),
        ("thesis", "505", CS, "battery_net_kwh", ["battery_energy_out_kwh", "battery_energy_in_kwh"]),
        ("original", "505", (), "battery_energy_out_kwh", None)]


@pytest.mark.parametrize("vehicle, cycle, ov, key, scale", CONV,
                         ids=[f"{v}-{c}-{'cs' if o else 'cd'}-{k}" for v, c, o, k, _ in CONV])
def test_results_converge_as_the_step_shrinks(vehicle, cycle, ov, key, scale):
    d1, d2 = _rel_steps(vehicle, cycle, ov, key, scale)
    assert d1 < 2e-3, f"0.02 vs 0.01 s differ by {d1:.2e}"
    assert d2 < 1e-3, f"0.01 vs 0.005 s differ by {d2:.2e}"
    assert d2 <= d1 + 1e-4, f"the difference grows as dt shrinks: {d1:.2e} -> {d2:.2e}"


def test_stock_converges_within_its_shift_events():
    """The conventional car shifts more often near its schedule's lines (docs/model.md, stock preset), so a
    step change moves a shift instant now and then: fuel and distance agree to 0.5 % between 100 and
    200 Hz (measured: 0.14 % and 0.003 % on the 505), not to the 0.1 % of the electric runs."""
    a, b = _sim("stock", "505", dt_s=0.01).summary, _sim("stock", "505", dt_s=0.005).summary
    for k in ("fuel_kg", "distance_km"):
        assert a[k] == pytest.approx(b[k], rel=5e-3), k


# ------------------------------------------------------------------------------------ interpreted
NOJIT_SCRIPT = textwrap.dedent("""
    import json, sys
    import phevsim
    cyc = phevsim.load_cycle("udds").slice(0, 60, "udds60")
    out = {}
    for mode in ("auto", "cs", "stock"):
        veh = (phevsim.load_vehicle("stock") if mode == "stock"
               else phevsim.load_vehicle("thesis", {"controller.mode": mode}))
        r = phevsim.simulate(veh, cyc)
        ts = r.timeseries
        out[mode] = dict(r.summary, _speed_sum=float(ts.speed_mps.sum()), _soc_last=float(ts.soc.iloc[-1]),
                         _gear_sum=float(ts.gear.sum()), _jit=phevsim.core.kernel.run.__class__.__name__)
    sys.stdout.write(json.dumps(out))
""")


def test_interpreted_kernel_gives_the_compiled_result():
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    p = subprocess.run([sys.executable, "-c", NOJIT_SCRIPT], capture_output=True, text=True, env=env,
                       timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    interp = json.loads(p.stdout)
    cyc = phevsim.load_cycle("udds").slice(0, 60, "udds60")
    for mode in ("auto", "cs", "stock"):   # stock: the alternator path
        got = interp[mode]
        assert got.pop("_jit") == "function", "the subprocess did not run the plain Python kernel"
        veh = (phevsim.load_vehicle("stock") if mode == "stock"
               else phevsim.load_vehicle("thesis", {"controller.mode": mode}))
        r = phevsim.simulate(veh, cyc)
        ts = r.timeseries
        ref = dict(r.summary, _speed_sum=float(ts.speed_mps.sum()), _soc_last=float(ts.soc.iloc[-1]),
                   _gear_sum=float(ts.gear.sum()))
        assert ref["distance_km"] > 0.1
        assert set(got) == set(ref)
        for k, v in ref.items():
            if isinstance(v, float) and math.isfinite(v):
                assert got[k] == pytest.approx(v, rel=1e-9, abs=1e-12), (mode, k)
            else:
                assert got[k] == v, (mode, k)
    assert interp["cs"]["fuel_kg"] > 0 and interp["auto"]["fuel_kg"] == 0
