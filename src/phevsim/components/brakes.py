"""Friction brakes (docs/spec.md §5).

The brake pedal (0-1) scales the maximum total brake force. The first ``pedal_free_travel`` of the
pedal produces no force (free travel up to the brake-light switch, where the booster starts to
build pressure); the brake-light switch is what cancels creep torque in the controller.

The friction force the controller asks for is split front/rear and turned into a wheel torque
(``x r_wheel``). ``force_to_torque = False`` reproduces the original model's bug: the force is passed
where a torque is expected, so the wheel sees force / r_wheel — about three times too much.

With ``split_from_load`` (docs/spec.md: the complete model; off in thesis and original) the front share follows the dynamic axle
loads (traction.axle_loads: mass, centre-of-gravity height and position, pitch), the ideal brake-force
distribution, in place of the fixed ``front_share``.
"""
from typing import NamedTuple

from pydantic import Field

from ..core import layout
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, Channel
from ..core.schema import Section


class BrakesConfig(Section):
    max_force_n: float = Field(gt=0, description="total friction brake force at full pedal")
    front_share: float = Field(ge=0, le=1, description="share of friction force on the front axle")
    force_to_torque: bool = Field(False, description="convert force to wheel torque (thesis fix)")
    pedal_free_travel: float = Field(0.0, ge=0, lt=0.9, description="pedal travel before force builds",
                                     json_schema_extra={"unit": "-"})
    split_from_load: bool = Field(False, description="front/rear split from the dynamic axle loads "
                                                     "instead of front_share")


class Brakes(NamedTuple):
    max_force_n: float
    front_share: float
    force_to_torque: bool
    pedal_free_travel: float
    split_from_load: bool


def pack(cfg: BrakesConfig) -> Brakes:
    return Brakes(cfg.max_force_n, cfg.front_share, cfg.force_to_torque, cfg.pedal_free_travel, cfg.split_from_load)


@kernel
def demand_force(br, pedal):
    """Total braking force asked for by the pedal (to be shared by regeneration and friction)."""
    x = (pedal - br.pedal_free_travel) / (1.0 - br.pedal_free_travel)
    if x <= 0.0:
        return 0.0
    if x > 1.0:
        x = 1.0
    return x * br.max_force_n


@kernel
def switch_on(br, pedal):
    """Brake-light switch: closed once the pedal has passed its free travel."""
    return pedal > br.pedal_free_travel


@kernel
def front_share(br, fz_front_n, fz_rear_n):
    """Share of the friction force on the front axle: ``front_share``, or with ``split_from_load`` the
    front's share of the dynamic axle loads [N] (the ideal distribution)."""
    if not br.split_from_load:
        return br.front_share
    total = fz_front_n + fz_rear_n
    if total <= 0.0:
        return br.front_share
    return fz_front_n / total


@kernel
def wheel_forces(br, friction_force_n, r_front, r_rear, share_front):
    """Front and rear friction forces at the tyres for a friction force request, ``share_front`` of it
    on the front axle (see :func:`front_share`)."""
    t_front = friction_force_n * share_front
    t_rear = friction_force_n * (1.0 - share_front)
    if br.force_to_torque:
        t_front *= r_front
        t_rear *= r_rear
    return t_front / r_front, t_rear / r_rear


# the friction brakes' books (layout.book_layout)
ACCOUNTS = (
    Account("brake_front", "J", "sink", "the front friction brakes' work", label="brakes"),
    Account("brake_rear", "J", "sink", "the rear friction brakes' work", label="brakes"),
)
CHANNELS = (
    Channel("friction_brake_force_n", "N", "float", "zero", "the friction brakes' force at the tyres"),
)


# where the brakes book their accounts and write their channel, within their own declarations
FRONT, REAR = layout.offset(ACCOUNTS, "brake_front"), layout.offset(ACCOUNTS, "brake_rear")
FORCE = layout.offset(CHANNELS, "friction_brake_force_n")


@kernel_inline
def book(acc, a0, out, row, c0, share, f_front_n, f_rear_n, v_avg, dt):
    """Books the friction brakes' work at the step's mean speed ``v_avg`` for the ``share`` of the step they
    acted (the car may stop within it) into their accounts, from ``acc[a0]``, and writes their force in an
    output row (``row >= 0``), from ``out[row, c0]``."""
    acc[a0 + FRONT] += share * f_front_n * v_avg * dt
    acc[a0 + REAR] += share * f_rear_n * v_avg * dt
    if row >= 0:
        out[row, c0 + FORCE] = share * (f_front_n + f_rear_n)
