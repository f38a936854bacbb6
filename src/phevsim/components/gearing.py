"""Gear stages: the front differential, the rear reducer and rear differential (and each gear of the
transmission) share one rule (docs/spec.md §6):

* driving (power flows source -> wheels, input torque >= 0): ``T_out = ratio * eff * T_in``
* back-driven (wheels -> source, input torque < 0): ``T_out = ratio * T_in / eff``, so the source
  side receives ``eff`` times the wheel power and the loss is always >= 0.

``reverse_flow_loss = False`` reproduces the original model's bug (``ratio * eff * T_in`` both ways,
i.e. back-driven efficiency 1/eff > 100 %).
"""
from typing import NamedTuple

from pydantic import Field

from ..core import layout
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, AuditRow
from ..core.schema import Section


class GearStageConfig(Section):
    ratio: float = Field(gt=0, description="speed ratio input/output")
    efficiency: float = Field(gt=0, le=1, description="mechanical efficiency (0-1]")
    reverse_flow_loss: bool = Field(False, description="losses also when back-driven (thesis fix)")
    inertia_in_kgm2: float = Field(ge=0, description="inertia of the input-side gear")
    inertia_out_kgm2: float = Field(ge=0, description="inertia of the output-side gear")


class GearStage(NamedTuple):
    ratio: float
    efficiency: float
    reverse_flow_loss: bool
    inertia_in_kgm2: float
    inertia_out_kgm2: float


def pack(cfg: GearStageConfig) -> GearStage:
    return GearStage(float(cfg.ratio), float(cfg.efficiency), bool(cfg.reverse_flow_loss),
                     float(cfg.inertia_in_kgm2), float(cfg.inertia_out_kgm2))


@kernel
def reflected_inertia(ratio, j_in, j_out, j_upstream):
    """Inertia seen at the output shaft: J_out + ratio^2 (J_in + J_upstream) (docs/spec.md §4)."""
    return j_out + ratio * ratio * (j_in + j_upstream)


@kernel
def output_torque(ratio, eff, reverse_flow_loss, t_in):
    """Torque at the output (wheel side) for an input (source side) torque."""
    if t_in >= 0.0 or not reverse_flow_loss:
        return ratio * eff * t_in
    return ratio * t_in / eff


@kernel
def input_torque(ratio, eff, reverse_flow_loss, t_out):
    """Input torque that gives ``t_out`` at the output (inverse of :func:`output_torque`)."""
    if t_out >= 0.0 or not reverse_flow_loss:
        return t_out / (ratio * eff)
    return t_out * eff / ratio


@kernel
def stage_out(st, t_in):
    return output_torque(st.ratio, st.efficiency, st.reverse_flow_loss, t_in)


@kernel
def stage_in(st, t_out):
    return input_torque(st.ratio, st.efficiency, st.reverse_flow_loss, t_out)


@kernel
def stage_inertia(st, j_upstream):
    return reflected_inertia(st.ratio, st.inertia_in_kgm2, st.inertia_out_kgm2, j_upstream)


# the fixed gear stages' books (layout.book_layout): the front differential, the rear reducer and the rear
# differential
ACCOUNTS = (
    Account("front_diff_out_pos", "J", "flow", "the front differential's output at the wheels, driving"),
    Account("front_diff_out_neg", "J", "flow", "the front differential's output, back-driven (negative)"),
    Account("reducer_out_pos", "J", "flow", "the rear reducer's output, driving"),
    Account("reducer_out_neg", "J", "flow", "the rear reducer's output, back-driven (negative)"),
    Account("rear_diff_out_pos", "J", "flow", "the rear differential's output at the wheels, driving"),
    Account("rear_diff_out_neg", "J", "flow", "the rear differential's output, back-driven (negative)"),
)
AUDIT_ROWS = (
    AuditRow("front_differential", {"transmission_out_pos": 1.0}, {"transmission_out_neg": 1.0},
             {"front_diff_out_pos": 1.0}, {"front_diff_out_neg": 1.0}),
    AuditRow("reducer", {"motor_mech_pos": 1.0}, {"motor_mech_neg": 1.0}, {"reducer_out_pos": 1.0},
             {"reducer_out_neg": 1.0}),
    AuditRow("rear_differential", {"reducer_out_pos": 1.0}, {"reducer_out_neg": 1.0}, {"rear_diff_out_pos": 1.0},
             {"rear_diff_out_neg": 1.0}),
)


# where the gear stages book their accounts, within their own declarations
FRONT_DIFF_POS, FRONT_DIFF_NEG = layout.offset(ACCOUNTS, "front_diff_out_pos"), layout.offset(ACCOUNTS, "front_diff_out_neg")
REDUCER_POS, REDUCER_NEG = layout.offset(ACCOUNTS, "reducer_out_pos"), layout.offset(ACCOUNTS, "reducer_out_neg")
REAR_DIFF_POS, REAR_DIFF_NEG = layout.offset(ACCOUNTS, "rear_diff_out_pos"), layout.offset(ACCOUNTS, "rear_diff_out_neg")


@kernel_inline
def book(acc, a0, p_front_diff, p_reducer, p_rear_diff, dt):
    """Books the output powers [W] (> 0 driving) of the front differential, the rear reducer and the rear
    differential into the gear stages' accounts, from ``acc[a0]``."""
    layout.book_signed(acc, a0 + FRONT_DIFF_POS, a0 + FRONT_DIFF_NEG, p_front_diff, dt)
    layout.book_signed(acc, a0 + REDUCER_POS, a0 + REDUCER_NEG, p_reducer, dt)
    layout.book_signed(acc, a0 + REAR_DIFF_POS, a0 + REAR_DIFF_NEG, p_rear_diff, dt)
