"""DC-DC converter (accessory power module) and 12 V accessory loads (docs/spec.md §8).

``P_dcdc = P_accessories / eta`` drawn from the high-voltage bus whenever the key is on
(accessory, run or crank); nothing with the key off. With ``accessories.supply = "alternator"``
(a conventional vehicle) the loads are on the engine instead (:mod:`.alternator`) and the DC-DC
draws nothing.
"""
from typing import Literal, NamedTuple

from pydantic import Field

from ..core import layout
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, AuditRow, Channel
from ..core.schema import Section
from ..units import KW_PER_W


class DcdcConfig(Section):
    efficiency: float = Field(gt=0.3, le=1.0,
                              description="high-voltage pack to 12 V efficiency")


class AccessoriesConfig(Section):
    load_w: float = Field(0.0, ge=0, lt=20000, description="average 12 V load (night, headlights on)")
    supply: Literal["dcdc", "alternator"] = Field(
        description="dcdc: from the high-voltage pack; alternator: from the running engine (stock car)")


class Dcdc(NamedTuple):
    efficiency: float
    load_w: float
    from_pack: bool  # the accessories are on the DC-DC (not on an alternator)


def pack(cfg: DcdcConfig, acc: AccessoriesConfig) -> Dcdc:
    return Dcdc(cfg.efficiency, acc.load_w, acc.supply == "dcdc")


@kernel
def accessory_power(dc, key_on):
    return dc.load_w if key_on else 0.0


@kernel
def input_power(dc, p_out, key_on):
    """DC-DC input [W] from the pack for an accessory output ``p_out`` with the key on or off (0 when the
    accessories are on the alternator). The shipped converter's input does not depend on the key beyond
    ``p_out`` (0 with the key off); ``key_on`` is passed for a converter whose does, such as one with a
    no-load loss while it is switched on (docs/contributing.md's worked example)."""
    if not dc.from_pack:
        return 0.0
    return p_out / dc.efficiency


@kernel
def output_power(dc, p_in):
    return p_in * dc.efficiency


@kernel_inline
def supply(dc, key_on, p_accessories, p_available_w, p_other_w):
    """(draw from the HV bus, what the accessories receive) [W] this step, for the accessories' load
    ``p_accessories`` with the pack able to give ``p_available_w`` while the other bus loads (less a
    series generator's output) take ``p_other_w``: the draw of :func:`input_power`, cut by :func:`brownout`
    where the pack cannot carry it."""
    p_in = input_power(dc, p_accessories, key_on)
    if dc.from_pack and p_other_w + p_in > p_available_w:
        return brownout(dc, p_in, p_available_w, p_other_w)
    return p_in, p_accessories


@kernel
def brownout(dc, p_in, p_available_w, p_other_w):
    """(DC-DC input, accessory output) when the pack can give only ``p_available_w`` in all and the
    inverter already takes ``p_other_w``: an empty pack cannot carry the 12 V loads."""
    if p_other_w + p_in > p_available_w and p_in > 0.0:
        p_in = max(min(p_in, p_available_w - p_other_w), 0.0)
    return p_in, output_power(dc, p_in)


# the DC-DC converter's books (layout.book_layout): its input, and the accessories it (with an alternator,
# less the alternator's share) supplies
ACCOUNTS = (
    Account("dcdc_in", "J", "flow", "energy from the HV bus into the DC-DC converter"),
    Account("accessories", "J", "sink", "the 12 V accessories' energy"),
)
AUDIT_ROWS = (
    AuditRow("dcdc", {"dcdc_in": 1.0}, {}, {"accessories": 1.0, "alternator_out": -1.0}, {}),
)
CHANNELS = (
    Channel("accessory_power_kw", "kW", "float", "held", "the accessories' power"),
)
# where the DC-DC books its accounts and writes its channel, within its own declarations (book)
IN = layout.offset(ACCOUNTS, "dcdc_in")
ACCESSORIES = layout.offset(ACCOUNTS, "accessories")
ACCESSORY_POWER = layout.offset(CHANNELS, "accessory_power_kw")


@kernel_inline
def book(dc, acc, a0, out, row, c0, key_on, p_in, p_accessories, dt):
    """Books the DC-DC's step into its accounts, which start at ``acc[a0]``, and, in an output row
    (``row >= 0``), writes its channel, from ``out[row, c0]``: ``p_in`` [W] drawn from the HV bus
    (:func:`input_power`, after a brown-out), ``p_accessories`` [W] the accessories received (from the DC-DC
    or the alternator), ``key_on`` the key (accessory, run or crank)."""
    acc[a0 + IN] += p_in * dt
    acc[a0 + ACCESSORIES] += p_accessories * dt
    if row >= 0:
        out[row, c0 + ACCESSORY_POWER] = p_accessories * KW_PER_W
