"""On-board charger (docs/spec.md §8): not simulated while driving; its measured AC-to-battery efficiency
turns battery energy into wall (AC) energy for the energy metrics."""
from pydantic import Field

from ..core.schema import Section


class ChargerConfig(Section):
    power_kw: float = Field(gt=0,
                            description="rated AC charging power at the wall")
    efficiency: float = Field(gt=0.3, le=1.0, description="AC wall to battery (measured)")


def ac_energy_j(cfg: ChargerConfig, battery_energy_j):
    """AC (wall) energy needed to put ``battery_energy_j`` back into the pack."""
    return battery_energy_j / cfg.efficiency
