"""Charge sustaining that sustains, whatever the switches (docs/model.md, "Supervisory controller").

Hypothesis draws a preset (pttr, stock, thesis and the series hybrid; not original: it reproduces a
model with known faults), the switches of the complete model and the shift logic, and a cycle (UDDS, HWFET, US06, or
the on-road event's charge-sustaining part: periods 3-7, the soak and the drive back, with the
emissions trailer). Every run must keep two properties:

* the SOC never falls below ``controller.cs_soc_floor``, from the CS switch of the whole event (CD
  from 100 %, then CS from 20 %) and in any CS run;
* a CS run started at the CS target ends charge-balanced within SAE J1711's tolerance: the net energy
  change NEC = (SOC start - SOC end) x capacity x nominal voltage, within 1 % of the fuel energy.

Examples: the deterministic CI profile of conftest.py with the counts below; to search,
``HYPOTHESIS_PROFILE=explore PHEVSIM_PROP_EXAMPLES=200 pytest tests/core/test_cs_properties.py``.
"""
from __future__ import annotations

import functools
import os

from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st

import phevsim
from phevsim.events.eec import eec_vehicle
from phevsim.events.metrics import net_energy_change_kwh

_N = int(os.environ.get("PHEVSIM_PROP_EXAMPLES", "0") or 0)
PRESETS = ["pttr", "stock", "thesis", "series"]
NEC_LIMIT_PCT = 1.0
DT_S = 0.02   # converged for energy (docs/model.md, time step); keeps the campaign short


def _settings(default_examples):
    return settings(max_examples=_N or default_examples, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


SWITCHES = {
    "advancements.torque_converter": st.booleans(),
    "advancements.shift_torque_fill": st.booleans(),
    "advancements.upshift_sync": st.booleans(),
    "advancements.engine_braking": st.booleans(),
    "advancements.traction_limit": st.booleans(),
    "advancements.brake_split_from_load": st.booleans(),
    "advancements.motor_loss_model": st.booleans(),
    "advancements.motor_rating": st.booleans(),
    "advancements.battery_rating": st.booleans(),
    "advancements.sport_mode_map": st.booleans(),
    "advancements.lfp_ocv": st.booleans(),
    "advancements.hv_wiring": st.booleans(),
    "transmission.shift_map": st.sampled_from(["normal", "eco", "sport"]),
    "transmission.anti_hunting": st.booleans(),
    "transmission.downshift_sync": st.booleans(),
}


@st.composite
def vehicles(draw):
    preset = draw(st.sampled_from(PRESETS))
    return preset, draw(st.fixed_dictionaries({}, optional=SWITCHES))


@functools.lru_cache(maxsize=None)
def _eec_cs_part():
    """The event's charge-sustaining part: from the first period after the CD driving (periods 3-7, the
    soak, the drive back)."""
    c = phevsim.load_cycle("eec")
    start = next(a for n, a, b in c.segments if n == "city_highway_3")
    part = c.slice(start, c.time_s[-1], "eec_cs_part")
    part.segments = [(n, a - start, b - start) for n, a, b in c.segments if a >= start]
    return part


def _cycle(name):
    return _eec_cs_part() if name == "eec_cs_part" else phevsim.load_cycle(name)


def _vehicle(preset, ov, cycle):
    v = phevsim.load_vehicle(preset, {**ov, "controller.mode": "cs"})
    return eec_vehicle(v) if cycle == "eec_cs_part" else v


@_settings(30)
@given(veh=vehicles(), cycle=st.sampled_from(["udds", "hwfet", "us06", "eec_cs_part"]))
def test_a_cs_run_from_the_target_keeps_the_floor_and_ends_charge_balanced(veh, cycle):
    preset, ov = veh
    v = _vehicle(preset, ov, cycle)
    target, floor = v.controller.cs_target_soc, v.controller.cs_soc_floor
    r = phevsim.simulate(v, _cycle(cycle), soc0=target, dt_s=DT_S, output_dt_s=DT_S)
    s = r.summary
    soc_min = float(r.timeseries.soc.min())
    nec = net_energy_change_kwh(v, s["soc_start"], s["soc_end"])
    pct = 100.0 * nec / s["fuel_energy_kwh"] if s["fuel_energy_kwh"] > 0 else 0.0
    note(f"{preset} {ov} on {cycle}: SOC {target} -> {s['soc_end']:.4f} (min {soc_min:.4f}), NEC {nec:.4f} kWh = "
         f"{pct:.2f} % of {s['fuel_energy_kwh']:.3f} kWh of fuel")
    assert soc_min >= floor - 1e-6
    assert abs(pct) <= NEC_LIMIT_PCT
    assert abs(s["audit_residual_pct"]) < 1e-6


@_settings(12)
@given(veh=vehicles())
def test_the_whole_event_never_takes_the_pack_below_its_floor(veh):
    """CD from 100 % with the trailer, then CS from the switch: the floor holds to the end, and the event
    ends within 3 points of the CS target (a car held in CS from the start, the stock one, never leaves
    its full pack's SOC)."""
    preset, ov = veh
    v = eec_vehicle(phevsim.load_vehicle(preset, ov))
    r = phevsim.simulate(v, "eec", soc0=1.0, dt_s=DT_S, output_dt_s=0.1)
    ts = r.timeseries
    cs = ts[ts["mode"] == 1]
    note(f"{preset} {ov}: CS SOC min {cs.soc.min():.4f}, end {ts.soc.iloc[-1]:.4f}")
    assert float(cs.soc.min()) >= v.controller.cs_soc_floor - 1e-6
    if r.summary["cd_cs_switch_time_s"] is not None:
        assert abs(float(ts.soc.iloc[-1]) - v.controller.cs_target_soc) <= 0.03
