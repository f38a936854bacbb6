"""Motor inverter (docs/spec.md §7): constant efficiency between the DC bus and the motor's AC side.

Losses are always added: motoring ``P_dc = P_ac / eta``, regenerating ``P_dc = P_ac * eta``.
``loss_always_positive = False`` reproduces the original model's accounting, where the loss was
``P_ac (1/eta - 1)`` with the sign of the power flow, so regenerating losses were subtracted from
motoring losses (and regeneration came out more than 100 % efficient).
"""
from typing import NamedTuple

from pydantic import Field

from ..core import layout
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, AuditRow, Channel
from ..core.schema import Section
from ..units import KW_PER_W


class InverterConfig(Section):
    efficiency: float = Field(gt=0.3, le=1.0,
                              description="DC to AC efficiency, the same both ways")
    loss_always_positive: bool = Field(False, description="losses added both ways (thesis fix)")


class Inverter(NamedTuple):
    efficiency: float
    loss_always_positive: bool


def pack(cfg: InverterConfig) -> Inverter:
    return Inverter(cfg.efficiency, cfg.loss_always_positive)


@kernel
def dc_power(inv, p_ac):
    """DC bus power [W] drawn (> 0) or delivered (< 0) for an AC-side power p_ac."""
    if p_ac >= 0.0 or not inv.loss_always_positive:
        return p_ac / inv.efficiency
    return p_ac * inv.efficiency


# the inverter's books (layout.book_layout)
ACCOUNTS = (
    Account("inverter_dc_pos", "J", "flow", "DC power into the inverter, motoring"),
    Account("inverter_dc_neg", "J", "flow", "DC power out of the inverter, generating (negative)"),
)
AUDIT_ROWS = (
    AuditRow("inverter", {"inverter_dc_pos": 1.0}, {"inverter_dc_neg": 1.0}, {"motor_elec_pos": 1.0},
             {"motor_elec_neg": 1.0}),
)
CHANNELS = (
    Channel("inverter_dc_power_kw", "kW", "float", "zero", "the inverter's DC power"),
)


# where the inverter books its accounts and writes its channel, within its own declarations (book)
DC_POS, DC_NEG = layout.offset(ACCOUNTS, "inverter_dc_pos"), layout.offset(ACCOUNTS, "inverter_dc_neg")
DC_POWER = layout.offset(CHANNELS, "inverter_dc_power_kw")


@kernel_inline
def book(inv, acc, a0, out, row, c0, p_dc, dt):
    """Books the inverter's DC power ``p_dc`` [W] (> 0 motoring) into its accounts, from ``acc[a0]``, and
    writes its channel in an output row (``row >= 0``), from ``out[row, c0]``."""
    layout.book_signed(acc, a0 + DC_POS, a0 + DC_NEG, p_dc, dt)
    if row >= 0:
        out[row, c0 + DC_POWER] = p_dc * KW_PER_W
