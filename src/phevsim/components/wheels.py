"""Wheels and tyres (docs/spec.md §5): effective rolling radius per axle, rotational inertia per wheel
assembly (tyre + wheel + brake disc). Converts axle torque to force and vehicle speed to wheel speed."""
from typing import NamedTuple

from pydantic import Field

from ..core.jit import kernel
from ..core.schema import Section


class WheelsConfig(Section):
    front_radius_m: float = Field(gt=0.1, lt=1.0, description="effective rolling radius, front")
    rear_radius_m: float = Field(gt=0.1, lt=1.0, description="effective rolling radius, rear")
    free_radius_m: float = Field(gt=0.1, lt=1.0, description="unloaded radius (reference only)")
    inertia_per_wheel_kgm2: float = Field(ge=0, description="tyre + wheel + disc, each")
    wheels_per_axle: int = Field(ge=1,
                                 description="wheels on each axle (their inertia adds up)", json_schema_extra={"unit": "-"})


class Wheels(NamedTuple):
    front_radius_m: float
    rear_radius_m: float
    axle_inertia_kgm2: float


def pack(cfg: WheelsConfig) -> Wheels:
    return Wheels(cfg.front_radius_m, cfg.rear_radius_m, cfg.inertia_per_wheel_kgm2 * cfg.wheels_per_axle)


@kernel
def force(torque_nm, radius_m):
    """Longitudinal tyre force of an axle torque."""
    return torque_nm / radius_m


@kernel
def speed(vehicle_speed_mps, radius_m):
    """Wheel angular speed (rad/s) of a vehicle speed (no slip)."""
    return vehicle_speed_mps / radius_m
