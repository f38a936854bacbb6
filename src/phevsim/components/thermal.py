"""Motor and inverter thermal model (docs/spec.md §9): deliberately simple lumps, for testing control code.

Three lumped masses: motor, inverter and coolant. All motor and inverter losses heat their own lump;
heat leaves a lump only by conduction to the coolant while its pump runs,
``Q = G_full * duty * (T - T_coolant)`` with duty the pump's PWM (``min_duty`` - 100 %). The coolant
rejects heat to ambient through the radiator, ``Q = UA[fan_state] (T_coolant - T_ambient)``, fan states
0 off, 1 both low, 2 one high, 3 both high, chosen from the coolant temperature. No lump cools below
its lower bound (``ambient + min_above_ambient_k``): a warm-up thermostat holds it.

Pumps: the motor oil *feed* pump cools the motor, its duty commanded from motor temperature; the
*scavenge* pump only returns oil at a fixed duty. ``motor_cooled_by: scavenge`` reproduces the original
model's error (the motor cooled at the scavenge pump's duty). The inverter has its own coolant pump.

Over-temperature: between ``derate_start_c`` and ``shutdown_c`` the available motor torque falls
linearly to zero (derate); at ``shutdown_c`` the motor shuts down until it has cooled below
``derate_start_c``. With the key off, losses are zero, pumps and fans stop and the lumps cool toward
ambient through ``soak_conductance_w_per_k``.
"""
from typing import Annotated, NamedTuple

import numpy as np
from pydantic import Field

from ..core import layout
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, Channel
from ..core.schema import Section


class LumpConfig(Section):
    heat_capacity_j_per_k: float = Field(gt=0,
                                         description="heat capacity of the lump")
    conductance_w_per_k: float = Field(ge=0, description="to coolant at 100 % pump duty")
    min_above_ambient_k: float = Field(ge=0,
                                       description="the lump never cools below ambient plus this")
    derate_start_c: float = Field(description="the motor's torque derates above this temperature of the lump", gt=-273.15)
    shutdown_c: float = Field(description="no motor torque at or above this temperature of the lump (until it is below derate_start_c)", gt=-273.15)
    soak_conductance_w_per_k: float = Field(ge=0, description="to ambient with everything off")


class ThermalConfig(Section):
    enabled: bool = Field(False,
                          description="model the motor's and inverter's temperatures and their torque derating")
    ambient_c: float = Field(gt=-40, lt=60,
                             description="ambient air temperature")
    initial_c: float | None = Field(None, gt=-40, lt=200, description="start temperature of all lumps (default ambient)")
    motor: LumpConfig
    inverter: LumpConfig
    coolant_heat_capacity_j_per_k: float = Field(gt=0,
                                                 description="heat capacity of the coolant loop")
    radiator_ua_w_per_k: list[Annotated[float, Field(ge=0)]] = Field(min_length=4, max_length=4,
                                             description="radiator conductance to ambient with the fan off and in states 1, 2, 3")
    fan_on_c: list[Annotated[float, Field(gt=-273.15)]] = Field(min_length=3, max_length=3,
                                  description="coolant temperature of fan states 1, 2, 3")
    pump_min_duty: float = Field(ge=0, le=1,
                                 description="lowest duty of the feed and inverter pumps (their ramps start there)")
    feed_pump_full_at_c: list[Annotated[float, Field(gt=-273.15)]] = Field(min_length=2, max_length=2,
                                             description="feed-pump duty ramps min -> 100 % over this motor temperature")
    inverter_pump_full_at_c: list[Annotated[float, Field(gt=-273.15)]] = Field(min_length=2, max_length=2,
                                                 description="inverter-pump duty ramps min -> 100 % over this inverter temperature")
    scavenge_pump_duty: float = Field(ge=0, le=1, description="the scavenge pump runs at its minimum duty")
    motor_cooled_by: str = Field(pattern="^(feed|scavenge)$",
                                 description="the oil pump whose flow cools the motor: feed or scavenge")


# state layout
S_MOTOR = 0
S_INVERTER = 1
S_COOLANT = 2
S_FEED_DUTY = 3
S_SCAV_DUTY = 4
S_INV_DUTY = 5
S_FAN = 6
S_SHUTDOWN = 7
S_DERATED_TIME = 8
S_MAX_MOTOR = 9
S_MAX_INVERTER = 10
S_SHUTDOWN_COUNT = 11
N_STATE = 12


class Thermal(NamedTuple):
    enabled: bool
    ambient: float
    c_m: float
    g_m: float
    min_m: float
    derate_m: float
    shut_m: float
    soak_m: float
    c_i: float
    g_i: float
    min_i: float
    derate_i: float
    shut_i: float
    soak_i: float
    c_c: float
    ua: np.ndarray
    fan_on: np.ndarray
    duty_min: float
    feed_lo: float
    feed_hi: float
    inv_lo: float
    inv_hi: float
    scav_duty: float
    cooled_by_feed: bool


def pack(cfg: ThermalConfig) -> Thermal:
    m, i = cfg.motor, cfg.inverter
    amb = cfg.ambient_c
    return Thermal(cfg.enabled, amb, m.heat_capacity_j_per_k, m.conductance_w_per_k, amb + m.min_above_ambient_k,
                   m.derate_start_c, m.shutdown_c, m.soak_conductance_w_per_k,
                   i.heat_capacity_j_per_k, i.conductance_w_per_k, amb + i.min_above_ambient_k,
                   i.derate_start_c, i.shutdown_c, i.soak_conductance_w_per_k,
                   cfg.coolant_heat_capacity_j_per_k, np.asarray(cfg.radiator_ua_w_per_k, float),
                   np.asarray(cfg.fan_on_c, float), cfg.pump_min_duty, cfg.feed_pump_full_at_c[0],
                   cfg.feed_pump_full_at_c[1], cfg.inverter_pump_full_at_c[0], cfg.inverter_pump_full_at_c[1],
                   cfg.scavenge_pump_duty, cfg.motor_cooled_by == "feed")


def initial_state(th: Thermal, start_c):
    s = np.zeros(N_STATE)
    t0 = th.ambient if start_c is None else start_c
    s[S_MOTOR] = max(t0, th.min_m)
    s[S_INVERTER] = max(t0, th.min_i)
    s[S_COOLANT] = t0
    s[S_MAX_MOTOR] = s[S_MOTOR]
    s[S_MAX_INVERTER] = s[S_INVERTER]
    return s


@kernel
def _ramp(x, lo, hi, y0):
    if x <= lo:
        return y0
    if x >= hi:
        return 1.0
    return y0 + (1.0 - y0) * (x - lo) / (hi - lo)


@kernel
def derate(th, s):
    """Fraction (0-1) of the motor's torque curve available at the present temperatures."""
    if not th.enabled:
        return 1.0
    if s[S_SHUTDOWN] > 0.0:
        return 0.0
    f = 1.0
    tm = s[S_MOTOR]
    if tm > th.derate_m:
        f = min(f, max(0.0, (th.shut_m - tm) / (th.shut_m - th.derate_m)))
    ti = s[S_INVERTER]
    if ti > th.derate_i:
        f = min(f, max(0.0, (th.shut_i - ti) / (th.shut_i - th.derate_i)))
    return f


@kernel
def step(th, s, q_motor_w, q_inverter_w, key_on, dt):
    """Advance the temperatures one step; pumps and fans are commanded from the temperatures.
    Returns the heat rejected to ambient [W] (for the audit)."""
    if not th.enabled:
        return 0.0
    tm = s[S_MOTOR]
    ti = s[S_INVERTER]
    tc = s[S_COOLANT]
    if key_on:
        feed = _ramp(tm, th.feed_lo, th.feed_hi, th.duty_min)
        inv = _ramp(ti, th.inv_lo, th.inv_hi, th.duty_min)
        scav = th.scav_duty
        fan = 0
        for k in range(3):
            if tc >= th.fan_on[k]:
                fan = k + 1
        motor_duty = feed if th.cooled_by_feed else scav
        q_m = th.g_m * motor_duty * (tm - tc)
        q_i = th.g_i * inv * (ti - tc)
        q_rad = th.ua[fan] * (tc - th.ambient)
        q_m_amb = 0.0
        q_i_amb = 0.0
    else:
        feed = 0.0
        inv = 0.0
        scav = 0.0
        fan = 0
        q_m = 0.0
        q_i = 0.0
        q_rad = th.ua[0] * (tc - th.ambient)
        q_m_amb = th.soak_m * (tm - th.ambient)
        q_i_amb = th.soak_i * (ti - th.ambient)
    s[S_MOTOR] = max(tm + (q_motor_w - q_m - q_m_amb) * dt / th.c_m, th.min_m)
    s[S_INVERTER] = max(ti + (q_inverter_w - q_i - q_i_amb) * dt / th.c_i, th.min_i)
    s[S_COOLANT] = tc + (q_m + q_i - q_rad) * dt / th.c_c
    s[S_FEED_DUTY] = feed
    s[S_SCAV_DUTY] = scav
    s[S_INV_DUTY] = inv
    s[S_FAN] = fan
    if s[S_MOTOR] >= th.shut_m or s[S_INVERTER] >= th.shut_i:
        if s[S_SHUTDOWN] == 0.0:
            s[S_SHUTDOWN_COUNT] += 1.0
        s[S_SHUTDOWN] = 1.0
    elif s[S_SHUTDOWN] > 0.0 and s[S_MOTOR] < th.derate_m and s[S_INVERTER] < th.derate_i:
        s[S_SHUTDOWN] = 0.0
    if s[S_MOTOR] > th.derate_m or s[S_INVERTER] > th.derate_i:
        s[S_DERATED_TIME] += dt
    s[S_MAX_MOTOR] = max(s[S_MAX_MOTOR], s[S_MOTOR])
    s[S_MAX_INVERTER] = max(s[S_MAX_INVERTER], s[S_INVERTER])
    return q_rad + q_m_amb + q_i_amb


# the thermal system's books (layout.book_layout)
ACCOUNTS = (
    Account("heat_rejected", "J", "statistic", "heat the cooling loop rejected (the motor's and inverter's losses, "
            "counted in their rows)"),
)
CHANNELS = (
    Channel("motor_temp_c", "degC", "float", "held", "motor temperature"),
    Channel("inverter_temp_c", "degC", "float", "held", "inverter temperature"),
    Channel("coolant_temp_c", "degC", "float", "held", "coolant temperature"),
    Channel("feed_pump_duty", "-", "float", "held", "the feed pump's duty, 0-1"),
    Channel("scavenge_pump_duty", "-", "float", "held", "the scavenge pump's duty, 0-1"),
    Channel("inverter_pump_duty", "-", "float", "held", "the inverter pump's duty, 0-1"),
    Channel("fan_state", "-", "int", "held", "0 off, 1 both low, 2 one high, 3 both high"),
)


# where the cooling loop books its account and writes its channels, within its own declarations (book)
HEAT_REJECTED = layout.offset(ACCOUNTS, "heat_rejected")
MOTOR_TEMP, INVERTER_TEMP = layout.offset(CHANNELS, "motor_temp_c"), layout.offset(CHANNELS, "inverter_temp_c")
COOLANT_TEMP, FEED_DUTY = layout.offset(CHANNELS, "coolant_temp_c"), layout.offset(CHANNELS, "feed_pump_duty")
SCAVENGE_DUTY, INVERTER_DUTY = layout.offset(CHANNELS, "scavenge_pump_duty"), layout.offset(CHANNELS, "inverter_pump_duty")
FAN = layout.offset(CHANNELS, "fan_state")


@kernel_inline
def book(th, acc, a0, out, row, c0, s, q_rejected_w, dt):
    """Books the heat the loop rejected this step, ``q_rejected_w`` [W] (:func:`step`), into its account at
    ``acc[a0]`` and writes its channels, the temperatures and duties of the state ``s``, in an output row
    (``row >= 0``), from ``out[row, c0]``."""
    acc[a0 + HEAT_REJECTED] += q_rejected_w * dt
    if row >= 0:
        out[row, c0 + MOTOR_TEMP] = s[S_MOTOR]
        out[row, c0 + INVERTER_TEMP] = s[S_INVERTER]
        out[row, c0 + COOLANT_TEMP] = s[S_COOLANT]
        out[row, c0 + FEED_DUTY] = s[S_FEED_DUTY]
        out[row, c0 + SCAVENGE_DUTY] = s[S_SCAV_DUTY]
        out[row, c0 + INVERTER_DUTY] = s[S_INV_DUTY]
        out[row, c0 + FAN] = s[S_FAN]
