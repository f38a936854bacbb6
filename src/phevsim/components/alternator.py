"""Belt-driven alternator: the 12 V supply of a conventional vehicle (the ``stock`` preset).

With ``accessories.supply = "alternator"`` the accessory load is carried by the running engine
instead of the high-voltage pack through the DC-DC converter:

    P_shaft = P_accessories / efficiency,    T_load = P_shaft / omega_engine

The engine makes ``T_load`` on top of the torque it sends to the transmission (its fuel is that of
the sum), and ``P_shaft - P_accessories`` is the alternator's loss (belt, rectifier, regulator,
windings). It serves at most ``rated_output_w``, and never takes more than the engine's full-load
torque; what it cannot serve is not delivered (and not booked). With the engine off the 12 V battery would carry the loads; it is not modelled, so
nothing is drawn then (a conventional vehicle only stops its engine with the key).
"""
from typing import NamedTuple

from pydantic import Field

from ..core import layout
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, AuditRow
from ..core.schema import Section


class AlternatorConfig(Section):
    efficiency: float = Field(gt=0.2, le=1.0,
                              description="shaft to 12 V electrical, belt included (typical 0.5-0.7)")
    rated_output_w: float = Field(gt=0, lt=20000,
                                  description="most it delivers (a 150 A, 14 V alternator); a larger load is not served")


class Alternator(NamedTuple):
    enabled: bool
    efficiency: float
    rated_output_w: float


def pack(cfg: AlternatorConfig, supply: str) -> Alternator:
    return Alternator(supply == "alternator", cfg.efficiency, cfg.rated_output_w)


@kernel
def load_torque(al, p_accessories_w, w_engine, t_engine_max):
    """Torque [N m] the alternator takes from the engine at speed ``w_engine`` [rad/s]: the load up
    to the rated output, and never more than the engine's full-load torque ``t_engine_max`` (0 if
    the accessories are not on the alternator, or the engine is not turning)."""
    if not al.enabled or w_engine <= 0.0:
        return 0.0
    p = min(p_accessories_w, al.rated_output_w)
    return min(p / al.efficiency / w_engine, max(t_engine_max, 0.0))


@kernel
def output_power(al, p_shaft_w):
    """Electrical power [W] delivered for a shaft power ``p_shaft_w``."""
    return p_shaft_w * al.efficiency


# the alternator's books (layout.book_layout): engine shaft -> alternator -> accessories
ACCOUNTS = (
    Account("alternator_in", "J", "flow", "the engine's shaft power into the alternator"),
    Account("alternator_out", "J", "flow", "the alternator's electrical output to the accessories"),
)
AUDIT_ROWS = (
    AuditRow("alternator", {"alternator_in": 1.0}, {}, {"alternator_out": 1.0}, {}),
)


# where the alternator books its accounts, within its own declarations (book)
IN, OUT = layout.offset(ACCOUNTS, "alternator_in"), layout.offset(ACCOUNTS, "alternator_out")


@kernel_inline
def book(al, acc, a0, p_shaft, p_out, dt):
    """Books the alternator's shaft input ``p_shaft`` and, when it supplies the accessories, its output
    ``p_out`` [W] into its accounts, from ``acc[a0]``."""
    acc[a0 + IN] += p_shaft * dt
    if al.enabled:
        acc[a0 + OUT] += p_out * dt
