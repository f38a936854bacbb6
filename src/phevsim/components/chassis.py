"""Chassis and road load (docs/spec.md §4): longitudinal dynamics only.

    m_eff dv/dt = F_tractive - F_roll - F_aero - F_grade - F_brakes

``F_roll = mu m g cos(alpha)``, ``F_aero = 1/2 rho (Cd A + dCdA_trailer) v^2``, ``F_grade = m g sin(alpha)``,
and ``F_parasitic = parasitic_drag_n``: a constant drag of the parts that turn with the wheels (bearings,
brake pads, a driveline turning in neutral), 0 in the presets but ``thesis_dyno``.
Rolling resistance, parasitic drag and friction brakes only oppose motion: at standstill they hold, and within a step
they can bring the vehicle to rest but never push it backwards (the vehicle does not reverse; a grade
steeper than brakes + rolling resistance can hold is held by the parking pawl).

The effective mass adds the rotating inertia reflected to each axle (wheels + driveline, built by the
powertrain modules, so it changes with the engaged gear) over r_wheel^2.
"""
import math
from typing import NamedTuple

import numpy as np
from pydantic import Field

from ..core import layout
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, Channel
from ..core.schema import Section


class ChassisConfig(Section):
    mass_kg: float = Field(gt=100, lt=20000, description="test mass of the vehicle")
    rolling_coefficient: float = Field(ge=0, lt=0.1,
                                       description="rolling resistance coefficient of the car: rolling force / normal load")
    air_density_kgpm3: float = Field(gt=0, lt=2,
                                     description="density of the ambient air (aerodynamic drag)")
    drag_coefficient: float = Field(ge=0, lt=2,
                                    description="aerodynamic drag coefficient Cd (drag = 1/2 rho Cd A v^2)")
    frontal_area_m2: float = Field(ge=0, lt=15,
                                   description="frontal area A of the car (aerodynamic drag)")
    gravity_mps2: float = Field(gt=0,
                                description="gravitational acceleration (weight, rolling resistance, grade)")
    parasitic_drag_n: float = Field(0.0, ge=0, lt=2000, description="constant drag of the parts turning with "
                                                                   "the wheels (bearings, brakes, driveline)")


class TrailerConfig(Section):
    enabled: bool = Field(False, description="tow the emissions trailer")
    mass_kg: float = Field(0.0, ge=0, lt=5000,
                           description="mass of the emissions trailer (counted when enabled)")
    rolling_coefficient: float = Field(0.0, ge=0, lt=0.1,
                                       description="rolling resistance coefficient of the trailer's tyres")
    delta_cda_m2: float = Field(0.0, ge=0, lt=5, description="added drag area Cd*A of the trailer")
    include_in_inertia: bool = Field(False, description="trailer mass also in the inertia term (thesis fix)")


class Chassis(NamedTuple):
    vehicle_mass_kg: float    # the car alone (axle loads)
    gravity_mps2: float
    mass_kg: float            # vehicle + trailer (road load)
    inertial_mass_kg: float   # the mass that is accelerated (trailer left out by the original model)
    roll_weight_n: float      # sum of mu_i m_i g
    weight_n: float           # (m + m_trailer) g
    aero_k: float             # 1/2 rho CdA_total  [N/(m/s)^2]
    parasitic_n: float        # constant drag of what turns with the wheels [N]


def pack(cfg: ChassisConfig, trailer: TrailerConfig) -> Chassis:
    m_tr = trailer.mass_kg if trailer.enabled else 0.0
    dcda = trailer.delta_cda_m2 if trailer.enabled else 0.0
    inertial = cfg.mass_kg + (m_tr if trailer.include_in_inertia else 0.0)
    roll = (cfg.rolling_coefficient * cfg.mass_kg + trailer.rolling_coefficient * m_tr) * cfg.gravity_mps2
    return Chassis(cfg.mass_kg, cfg.gravity_mps2, cfg.mass_kg + m_tr, inertial, roll, (cfg.mass_kg + m_tr) * cfg.gravity_mps2,
                   0.5 * cfg.air_density_kgpm3 * (cfg.drag_coefficient * cfg.frontal_area_m2 + dcda),
                   cfg.parasitic_drag_n)


@kernel
def road_load(ch, v, grade):
    """(F_roll magnitude, F_aero, F_grade) at speed v [m/s] on grade [rise/run]."""
    f_aero = ch.aero_k * v * v
    if grade == 0.0:
        return ch.roll_weight_n, f_aero, 0.0
    alpha = math.atan(grade)
    return ch.roll_weight_n * math.cos(alpha), f_aero, ch.weight_n * math.sin(alpha)


@kernel
def effective_mass(ch, j_front_axle, r_front, j_rear_axle, r_rear):
    """m_eff = m + sum_axles J_axle / r^2 (J_axle: wheels + driveline reflected to the axle)."""
    return ch.inertial_mass_kg + j_front_axle / (r_front * r_front) + j_rear_axle / (r_rear * r_rear)


@kernel
def step(m_eff, v, f_drive, f_resist, dt):
    """Advance the speed one step.

    f_drive: forces that may act either way (tractive - aero - grade); f_resist >= 0: rolling
    resistance + friction brakes, which only oppose motion. Returns (v_new, share of f_resist used).
    """
    if v > 0.0:
        v_new = v + (f_drive - f_resist) / m_eff * dt
        if v_new >= 0.0:
            return v_new, 1.0
        # resistive forces bring the vehicle to rest within the step: only the part needed is used
        used = f_drive + m_eff * v / dt
        if f_resist <= 0.0 or used <= 0.0:
            return 0.0, 0.0
        return 0.0, min(used / f_resist, 1.0)
    if f_drive > f_resist:
        return (f_drive - f_resist) / m_eff * dt, 1.0
    return 0.0, 0.0


@kernel
def required_power(m_eff, v, v_new, dt, f_aero, f_grade, f_roll_used):
    """Wheel power the driven trace required over the step (at its mean speed): inertia + road load
    (``f_roll_used``: the rolling resistance and parasitic drag the step used)."""
    return (m_eff * (v_new - v) / dt + f_aero + f_grade + f_roll_used) * 0.5 * (v + v_new)

# the chassis's state between steps (layout.state_dtype): fields chassis_<name> of the loop's record
STATE = (
    ("speed_mps", np.float64, 0.0, "the car's speed at the step's start"),
    ("distance_m", np.float64, 0.0, "distance driven"),
    ("accel_mps2", np.float64, 0.0, "the last step's acceleration"),
    ("m_eff_kg", np.float64, -1.0, "the last step's effective mass (negative before the first step)"),
)


# the chassis's books (layout.book_layout): the road load, the car's kinetic and potential energy, the
# work at the wheels; and its record channels
ACCOUNTS = (
    Account("aero", "J", "sink", "aerodynamic drag's work"),
    Account("rolling", "J", "sink", "rolling resistance's work"),
    Account("parasitic", "J", "sink", "the constant drag of the parts turning with the wheels (parasitic_drag_n)"),
    Account("ke_start", "J", "stored", "kinetic energy at the start, rotating parts included", label="kinetic", sign=-1.0),
    Account("ke_end", "J", "stored", "kinetic energy at the end, rotating parts included", label="kinetic"),
    Account("grade_pos", "J", "stored", "potential energy gained climbing", label="potential"),
    Account("grade_neg", "J", "stored", "potential energy given descending (negative)", label="potential"),
    Account("kinetic_steps", "J", "statistic", "the kinetic energy's change summed step by step (a check of ke_end - ke_start)"),
    Account("shift_exchange", "J", "loss", "kinetic energy exchanged with the rotating parts when the effective mass "
            "changes at a shift or a clutch change", label="shift_inertia_exchange"),
    Account("tractive_pos", "J", "flow", "positive work of the driveline at the wheels (into the tyres)"),
    Account("tractive_neg", "J", "statistic", "negative work at the wheels (braking by the driveline and brakes)"),
    Account("required_pos", "J", "statistic", "positive work the driven trace required at the wheels (the audit's reference)"),
    Account("required_neg", "J", "statistic", "negative work the driven trace required at the wheels"),
    Account("distance_m", "m", "statistic", "distance driven"),
    Account("driving_time_s", "s", "statistic", "time with the target speed above zero"),
)
CHANNELS = (
    Channel("speed_mps", "m/s", "float", "speed", "the car's speed"),
    Channel("distance_m", "m", "float", "zero", "distance driven"),
    Channel("front_force_n", "N", "float", "zero", "the front axle's longitudinal force at the tyres"),
    Channel("rear_force_n", "N", "float", "zero", "the rear axle's longitudinal force at the tyres"),
    Channel("effective_mass_kg", "kg", "float", "held", "the mass with the rotating parts' inertia through the engaged gears"),
)


# where the chassis books its accounts and writes its channels, within its own declarations
AERO, ROLLING, PARASITIC = (layout.offset(ACCOUNTS, "aero"), layout.offset(ACCOUNTS, "rolling"),
                            layout.offset(ACCOUNTS, "parasitic"))
KE_START, GRADE_POS, GRADE_NEG = (layout.offset(ACCOUNTS, "ke_start"), layout.offset(ACCOUNTS, "grade_pos"),
                                  layout.offset(ACCOUNTS, "grade_neg"))
KINETIC_STEPS, SHIFT_EXCHANGE = layout.offset(ACCOUNTS, "kinetic_steps"), layout.offset(ACCOUNTS, "shift_exchange")
TRACTIVE_POS, TRACTIVE_NEG = layout.offset(ACCOUNTS, "tractive_pos"), layout.offset(ACCOUNTS, "tractive_neg")
REQUIRED_POS, REQUIRED_NEG = layout.offset(ACCOUNTS, "required_pos"), layout.offset(ACCOUNTS, "required_neg")
FRONT_FORCE, REAR_FORCE = layout.offset(CHANNELS, "front_force_n"), layout.offset(CHANNELS, "rear_force_n")
EFFECTIVE_MASS = layout.offset(CHANNELS, "effective_mass_kg")


@kernel_inline
def book_mass_change(acc, a0, m_eff_prev, m_eff, v):
    """Books a change of the effective mass at speed ``v`` (a shift, a clutch's change): the kinetic energy
    the rotating parts exchange with the car, into the chassis's accounts from ``acc[a0]``; at the first
    step (``m_eff_prev`` < 0) the kinetic energy at the start."""
    if m_eff_prev > 0.0 and m_eff != m_eff_prev:
        acc[a0 + SHIFT_EXCHANGE] += 0.5 * (m_eff_prev - m_eff) * v * v
    elif m_eff_prev < 0.0:
        acc[a0 + KE_START] = 0.5 * m_eff * v * v


@kernel_inline
def book_exchange(acc, a0, e_j):
    """Books ``e_j`` [J] of kinetic energy the car's effective mass takes from a rotor that leaves it (an
    engine's rotor at a decoupling; negative when one joins it)."""
    acc[a0 + SHIFT_EXCHANGE] += e_j


@kernel_inline
def book(acc, a0, out, row, c0, m_eff, v, v_new, share, f_roll, f_aero, f_grade, f_parasitic, f_front, f_rear,
         p_required, dt):
    """Books the chassis's step into its accounts, from ``acc[a0]``, and writes its channels in an output row
    (``row >= 0``), from ``out[row, c0]``: the road load's work at the step's mean speed (rolling and
    parasitic drag for the ``share`` of the step they acted), the potential and kinetic energy's changes,
    the work the driven trace required (``p_required`` [W]), the axles' forces and the effective mass."""
    v_avg = 0.5 * (v + v_new)
    acc[a0 + AERO] += f_aero * v_avg * dt
    acc[a0 + ROLLING] += share * f_roll * v_avg * dt
    acc[a0 + PARASITIC] += share * f_parasitic * v_avg * dt
    layout.book_signed(acc, a0 + GRADE_POS, a0 + GRADE_NEG, f_grade * v_avg, dt)
    acc[a0 + KINETIC_STEPS] += 0.5 * m_eff * (v_new * v_new - v * v)
    layout.book_signed(acc, a0 + REQUIRED_POS, a0 + REQUIRED_NEG, p_required, dt)
    if row >= 0:
        out[row, c0 + FRONT_FORCE] = f_front
        out[row, c0 + REAR_FORCE] = f_rear
        out[row, c0 + EFFECTIVE_MASS] = m_eff


@kernel_inline
def book_tractive(acc, a0, p_wheels, dt):
    """Books the driveline's power at the wheels [W] (> 0 driving, both axles) into the chassis's accounts."""
    layout.book_signed(acc, a0 + TRACTIVE_POS, a0 + TRACTIVE_NEG, p_wheels, dt)
