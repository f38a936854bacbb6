"""Driver model (docs/spec.md §10): a PI controller on the speed error that presses one pedal at a time.

    u [% pedal] = kp e + kp_lookahead e_ahead + k_speed v + I,    dI/dt = ki e,  |I| <= integral_limit

with e = v_target(t) - v, e_ahead = v_target(t + lookahead) - v. u > 0 is accelerator, u < 0 brake.
With ``anti_windup`` (both presets) dI/dt = 0 while |u| >= 100 % and u has the sign of e
(conditional integration; docs/model.md "Driver" gives the reasons for this reading of docs/spec.md §10).
One signed pedal position moves at most full travel per ``pedal_full_travel_s``, so going from
accelerator to brake passes through zero: the two pedals are never pressed together.

The seven fixes of the thesis are parameters (see :mod:`phevsim.vehicle.advancements`):

1. ``reset_integral_when_stopped``: reset I when the vehicle is stopped (original: when the target is 0);
2. ``hold_at_stop``: with the target zero now and ``lookahead_s`` ahead, and the brake at 100 % (the
   the specification's condition) or the vehicle below ``hold_speed_mps`` (phevsim's addition: near rest the PI's
   brake command is proportional to speed and need not reach 100 %), bypass the PI and hold full
   brake until the target moves again;
3. gains ``kp``/``ki``; 4. ``pedal_full_travel_s``; 5. ``kp_lookahead``; 6. ``dead_zone_pct``;
7. ``speed_feedforward`` with ``integral_limit_pct``.

Not a thesis fix but a property of *who* drives: ``speed_bias_pct``, the driver aims at
(1 + bias/100) x the schedule (now and ahead). A dyno driver follows the schedule (0, the default
on every cycle); the human who drove the on-road E&EC drove 1 % less distance than its schedule,
so the E&EC event (``phevsim.events.eec.eec_vehicle``: ``phevsim eec``, ``validate``, ``report``,
``advancements``, the calibrations) applies its tuned on-road value
(:data:`phevsim.events.eec.EEC_DRIVER_SPEED_BIAS_PCT`) when the vehicle leaves it unset; ``phevsim run
--cycle eec`` drives the bare schedule (no trailer, no bias). Trace-following metrics are always against the schedule itself.
"""
from typing import NamedTuple

import numpy as np
from pydantic import Field

from ..core.jit import kernel
from ..core.layout import Account, Channel
from ..core.schema import Section


class DriverConfig(Section):
    kp_pct_per_mps: float = Field(ge=0, description="proportional gain on the present error")
    ki_pct_per_m: float = Field(ge=0, description="integral gain")
    integral_limit_pct: float = Field(ge=0,
                                      description="the integral term is held within plus or minus this")
    kp_lookahead_pct_per_mps: float = Field(0.0, ge=0, description="gain on the error lookahead_s ahead")
    lookahead_s: float = Field(ge=0, lt=5,
                               description="how far ahead the driver reads the target speed")
    speed_feedforward_pct_per_mps: float = Field(0.0, ge=0,
                                                 description="pedal command per unit of vehicle speed (a feed-forward of the road load)")
    dead_zone_pct: float = Field(0.0, ge=0, lt=20,
                                 description="pedal commands within plus or minus this are zero")
    pedal_full_travel_s: float = Field(gt=0, lt=5,
                                       description="time of the pedal's full travel (its rate limit)")
    reset_integral_when_stopped: bool = Field(False,
                                              description="reset the integral when the vehicle is stopped (off: when the target is zero)")
    hold_at_stop: bool = Field(False,
                               description="hold full brake at a stop while the target is zero lookahead_s ahead")
    anti_windup: bool = Field(
        False, description="conditional integration: I is held while the command is saturated (|u| >= 100 %) "
                          "and the error has the sign of u")
    stopped_speed_mps: float = Field(gt=0, lt=2, description="below this the vehicle counts as stopped")
    hold_speed_mps: float = Field(ge=0, lt=5, description="the hold also engages below this speed")
    speed_bias_pct: float | None = Field(
        None, gt=-20, lt=20,
        description="the driver aims at (1 + bias/100) x the schedule; unset: 0, or the event's own "
                    "on-road value on the E&EC")


class Driver(NamedTuple):
    kp: float
    ki: float
    i_lim: float
    kla: float
    lookahead_s: float
    kff: float
    dead_zone: float
    rate: float          # pedal fraction per second
    reset_when_stopped: bool
    hold_at_stop: bool
    anti_windup: bool
    v_stop: float
    v_hold: float
    target_scale: float  # 1 + speed bias


# state layout
S_INTEGRAL = 0
S_PEDAL = 1
S_HOLD = 2
N_STATE = 3


def pack(cfg: DriverConfig) -> Driver:
    return Driver(cfg.kp_pct_per_mps, cfg.ki_pct_per_m, cfg.integral_limit_pct, cfg.kp_lookahead_pct_per_mps,
                  cfg.lookahead_s, cfg.speed_feedforward_pct_per_mps, cfg.dead_zone_pct,
                  1.0 / cfg.pedal_full_travel_s, cfg.reset_integral_when_stopped, cfg.hold_at_stop,
                  cfg.anti_windup,
                  cfg.stopped_speed_mps, cfg.hold_speed_mps, 1.0 + (cfg.speed_bias_pct or 0.0) / 100.0)


def initial_state():
    return np.zeros(N_STATE)


@kernel
def step(dr, s, v_target, v_target_ahead, v, dt, schedule_hold=False):
    """Advance the driver one step; returns (accelerator, brake), each 0-1.

    ``schedule_hold``: the cycle's brake-hold column (the event's driver holds the brake before
    moving off): with the target zero ahead, full brake whatever the PI says."""
    v_target = v_target * dr.target_scale
    v_target_ahead = v_target_ahead * dr.target_scale
    stopped = v < dr.v_stop
    if dr.reset_when_stopped:
        if stopped:
            s[S_INTEGRAL] = 0.0
    elif v_target <= 0.0:
        s[S_INTEGRAL] = 0.0
    e = v_target - v
    u_p = dr.kp * e + dr.kla * (v_target_ahead - v) + dr.kff * v
    i = s[S_INTEGRAL]
    u = u_p + i
    # anti-windup: hold I while the command is saturated and the error would push it further
    if not (dr.anti_windup and (u >= 100.0 or u <= -100.0) and u * e > 0.0):
        i += dr.ki * e * dt
        if i > dr.i_lim:
            i = dr.i_lim
        elif i < -dr.i_lim:
            i = -dr.i_lim
        s[S_INTEGRAL] = i
        u = u_p + i
    if abs(u) < dr.dead_zone:
        u = 0.0
    if dr.hold_at_stop:
        if v_target_ahead > 0.0:
            s[S_HOLD] = 0.0
        elif v_target <= 0.0 and (s[S_PEDAL] <= -1.0 or v < dr.v_hold):
            s[S_HOLD] = 1.0
        if s[S_HOLD] > 0.0:
            u = -100.0
    cmd = u / 100.0
    if cmd > 1.0:
        cmd = 1.0
    elif cmd < -1.0:
        cmd = -1.0
    step_max = dr.rate * dt
    d = cmd - s[S_PEDAL]
    if d > step_max:
        d = step_max
    elif d < -step_max:
        d = -step_max
    p = s[S_PEDAL] + d
    if p > 1.0:
        p = 1.0
    elif p < -1.0:
        p = -1.0
    s[S_PEDAL] = p
    if schedule_hold and v_target_ahead <= 0.0:
        return 0.0, 1.0
    if p >= 0.0:
        return p, 0.0
    return 0.0, -p


# the driver's books (layout.book_layout): how it followed the trace, and its pedals
ACCOUNTS = (
    Account("miss_time_s", "s", "statistic", "time outside the trace's tolerance band"),
    Account("abs_err_cd", "m", "statistic", "speed error integrated over time in charge depleting (|v - v_target| dt)"),
    Account("time_cd", "s", "statistic", "time in charge depleting"),
    Account("abs_err_cs", "m", "statistic", "speed error integrated over time in charge sustaining"),
    Account("time_cs", "s", "statistic", "time in charge sustaining"),
    Account("stop_creep_mps", "m/s", "statistic", "the largest speed at a scheduled stop's start"),
    Account("stop_drift_mps", "m/s", "statistic", "the largest speed while the schedule stands still"),
    Account("n_stops", "-", "statistic", "the schedule's stops"),
    Account("pedal_overlap_steps", "-", "statistic", "steps with both pedals pressed (always 0)"),
)
CHANNELS = (
    Channel("accel_pedal", "-", "float", "zero", "accelerator pedal, 0-1"),
    Channel("brake_pedal", "-", "float", "zero", "brake pedal, 0-1"),
)
