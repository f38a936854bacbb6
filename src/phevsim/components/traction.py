"""Tyre traction limit (docs/spec.md §5, complete model): off by default, as in the reference model.

Each axle's longitudinal force is limited to ``mu * F_z`` with the dynamic axle load from a
centre-of-gravity height and wheelbase (longitudinal weight transfer with the previous step's
acceleration):

    F_z,front = m g cos(alpha) l_r / L - m a h / L,     F_z,rear = m g cos(alpha) l_f / L + m a h / L

With a pitch gradient the body pitches by ``theta = pitch_gradient x (-a / g)`` and the centre of
gravity moves forward by ``h sin(theta)`` (braking), adding to the front's static share. The same axle
loads give the brakes' ideal front/rear split (``brakes.split_from_load``). The geometry (wheelbase,
centre-of-gravity height and position, pitch) is used whenever the traction limit or the load-based
brake split is on.

While an axle's drive force would exceed its limit, the controller's source torque on that axle is
reduced to the limit (traction control); when the demand falls below the limit the full request
returns (recovery). The limit is a positive force, so it never stalls the vehicle. Friction braking
is limited the same way (ABS), with what the rear axle cannot take moved to the front up to its
limit (EBD); regeneration cut to the rear grip is taken over by the friction brakes (blending). The reference's wheel-slip model, which could stall the vehicle on
hills, is not reproduced.

Tyre slip while driving (with the limit on): a driven tyre turns faster than the car by its slip
ratio s, which the brush model gives from the axle's force as a share of its grip,
x = F_x / (mu F_z) in [0, 1):

    s = (3 mu / C) (1 - (1 - x)^(1/3))          C: ``slip_stiffness`` (dF_x/ds / F_z at zero slip)

(s = x mu / C for small forces; at the limit s = 3 mu / C). The kernel keeps the wheels' speed tied
to the car's, so the slip's power F_x v s is taken off the force instead: the car receives
F_x / (1 + s) and the tyres dissipate the rest, booked as the audit's ``tyre_slip`` loss (the share
s / (1 + s) from a table up to x = 0.9, exactly above: :func:`slip_loss_share`). Braking
forces are not reduced (their slip moves dissipation between the brakes and the tyres, not energy).
"""
import math
from typing import NamedTuple

import numpy as np
from pydantic import Field

from ..core import layout
from ..core.jit import kernel_inline
from ..core.layout import Account, AuditRow
from ..core.schema import Section
from ..units import DEG_TO_RAD


class TractionConfig(Section):
    enabled: bool = Field(False, description="limit each axle's force to mu x dynamic axle load")
    friction_coefficient: float = Field(gt=0.05, lt=2.0,
                                        description="tyre-road friction coefficient mu (the grip limit mu x axle load)")
    wheelbase_m: float = Field(gt=1.0, lt=6.0,
                               description="distance between the axles (weight transfer)")
    cg_height_m: float = Field(gt=0.1, lt=2.0,
                               description="height of the centre of gravity above the road (weight transfer)")
    front_weight_fraction: float = Field(gt=0.1, lt=0.9, description="static share on the front axle")
    pitch_gradient_deg_per_g: float = Field(0.0, ge=0.0, le=10.0, description="body pitch per g of "
                                            "deceleration (0: rigid); moves the centre of gravity")
    slip_stiffness: float = Field(gt=2.0, lt=100.0, description="longitudinal slip stiffness per unit "
                                  "load, dF_x/ds / F_z at zero slip (brush model; with the limit on)",
                                  json_schema_extra={"unit": "-"})


class Traction(NamedTuple):
    enabled: bool
    mu: float
    wheelbase_m: float
    cg_height_m: float
    front_fraction: float
    pitch_rad_per_g: float
    slip_stiffness: float
    height_over_base: float   # cg_height_m / wheelbase_m (the weight transfer per unit of acceleration / g)
    slip_at_limit: float      # 3 mu / C: the brush model's slip ratio at the grip limit
    slip_share: np.ndarray    # s / (1 + s) on a uniform grid of x = F / (mu F_z) in [0, SLIP_TABLE_X_MAX]
    slip_per_dx: float        # 1 / that grid's step


SLIP_TABLE_N = 1025        # points of the slip-share table
SLIP_TABLE_X_MAX = 0.9     # the table's end; above it (near the grip limit) the share is computed exactly


def slip_ratio_exact(cfg: TractionConfig, x):
    """The brush model's slip ratio at x = F / (mu F_z) in [0, 1] (vectorised): (3 mu / C)(1 - (1 - x)^(1/3))."""
    x = np.clip(np.asarray(x, float), 0.0, 1.0)
    return 3.0 * cfg.friction_coefficient / cfg.slip_stiffness * (1.0 - np.cbrt(1.0 - x))


def pack(cfg: TractionConfig) -> Traction:
    x = np.linspace(0.0, SLIP_TABLE_X_MAX, SLIP_TABLE_N)
    s = slip_ratio_exact(cfg, x)
    return Traction(cfg.enabled, cfg.friction_coefficient, cfg.wheelbase_m, cfg.cg_height_m,
                    cfg.front_weight_fraction, cfg.pitch_gradient_deg_per_g * DEG_TO_RAD, cfg.slip_stiffness,
                    cfg.cg_height_m / cfg.wheelbase_m, 3.0 * cfg.friction_coefficient / cfg.slip_stiffness,
                    np.ascontiguousarray(s / (1.0 + s)), (SLIP_TABLE_N - 1) / SLIP_TABLE_X_MAX)


@kernel_inline
def axle_loads(tc, mass_kg, g, grade, accel_mps2):
    """(front, rear) dynamic axle loads [N]: static split, longitudinal weight transfer and, with a
    pitch gradient, the centre of gravity's shift as the body pitches (forward when braking)."""
    w = mass_kg * g
    if grade != 0.0:
        w /= math.sqrt(1.0 + grade * grade)     # m g cos(atan(grade))
    front = tc.front_fraction
    if tc.pitch_rad_per_g != 0.0 and accel_mps2 != 0.0:
        theta = -tc.pitch_rad_per_g * accel_mps2 / g          # nose down (> 0) when braking
        front += tc.height_over_base * math.sin(theta)
    transfer = mass_kg * accel_mps2 * tc.height_over_base
    fz_f = max(w * front - transfer, 0.0)
    fz_r = max(w * (1.0 - front) + transfer, 0.0)
    return fz_f, fz_r


@kernel_inline
def grip_limits(tc, fz_front_n, fz_rear_n):
    """(front, rear) maximum longitudinal force [N] at these axle loads (:func:`axle_loads`): mu F_z."""
    return tc.mu * fz_front_n, tc.mu * fz_rear_n


@kernel_inline
def brake_limits(f_front_n, f_rear_n, cap_front_n, cap_rear_n):
    """Friction brake forces within each axle's remaining grip (ABS); what the rear cannot take goes
    to the front up to its grip (electronic brake-force distribution)."""
    f_r = min(f_rear_n, cap_rear_n)
    f_f = min(f_front_n + (f_rear_n - f_r), cap_front_n)
    return f_f, f_r


@kernel_inline
def slip_ratio(tc, force_n, limit_n):
    """The driving slip ratio (>= 0) of an axle giving ``force_n`` (> 0) within its grip ``limit_n``
    (mu F_z): the brush model's s = (3 mu / C)(1 - (1 - F/limit)^(1/3)); 0 when not driving."""
    if force_n <= 0.0 or limit_n <= 0.0:
        return 0.0
    x = min(force_n / limit_n, 1.0)
    return tc.slip_at_limit * (1.0 - np.cbrt(1.0 - x))


@kernel_inline
def slip_loss_share(tc, force_n, limit_n):
    """The share s / (1 + s) of an axle's driving force ``force_n`` (> 0) within its grip ``limit_n`` that
    the tyres' slip dissipates (:func:`slip_ratio`); 0 when not driving. Read from the packed table
    ``slip_share`` (linear interpolation, off the exact share by less than 2e-7 of the force) up to
    x = SLIP_TABLE_X_MAX, computed exactly above it."""
    if force_n <= 0.0 or limit_n <= 0.0:
        return 0.0
    x = min(force_n / limit_n, 1.0)
    if x > SLIP_TABLE_X_MAX:
        s = slip_ratio(tc, force_n, limit_n)
        return s / (1.0 + s)
    f = x * tc.slip_per_dx
    i = min(int(f), SLIP_TABLE_N - 2)
    w = f - i
    return tc.slip_share[i] * (1.0 - w) + tc.slip_share[i + 1] * w


@kernel_inline
def scale(force_n, limit_n):
    """Factor (0-1] that brings |force| within the limit."""
    if abs(force_n) <= limit_n or force_n == 0.0:
        return 1.0
    return limit_n / abs(force_n)


# the tyres' books (layout.book_layout): the driven tyres' slip
ACCOUNTS = (
    Account("tyre_slip", "J", "flow", "the driven tyres' slip power (with the traction limit on)"),
)
AUDIT_ROWS = (
    # in: the driveline's positive work at the wheels; out: what reaches the car
    AuditRow("tyres", {"tractive_pos": 1.0}, {}, {"tractive_pos": 1.0, "tyre_slip": -1.0}, {}),
)


# where the tyres book their account, within their own declarations
TYRE_SLIP = layout.offset(ACCOUNTS, "tyre_slip")


@kernel_inline
def book(acc, a0, f_slip_n, v_avg, dt):
    """Books the driven tyres' slip loss (``f_slip_n`` [N] at the car's mean speed ``v_avg``) into their
    account, from ``acc[a0]``."""
    acc[a0 + TYRE_SLIP] += f_slip_n * v_avg * dt
