"""Engine (docs/spec.md §6): 2.4 L naturally aspirated inline-4 running on E85.

Brake torque = accelerator demand x wide-open-throttle (WOT) torque at the current speed, clipped to
the WOT curve; fuel mass flow from a 2-D map f(speed, torque); fuel power = mdot x LHV.

The manufacturer's fuel map is not public. phevsim builds one from a Willans-line / mean-effective-
pressure model (documented in docs/model.md, reproduced by ``fuel_map_model``):

* indicated torque  T_i = T_brake + T_friction(N) + T_pumping(N, load)
* T_friction = FMEP(N) V_d / (4 pi), FMEP = f0 + f1 N + f2 N^2 (Chen-Flynn form, N in krpm, bar)
* T_pumping  = PMEP0 (1 - T/T_wot) V_d / (4 pi): throttling loss that vanishes at WOT
* indicated efficiency eta_i = eta_i0 (1 - k_heat (1000/N)) (1 - k_rich x rich), with
  rich = max(0, (T/T_wot - 0.85)/0.15) the WOT enrichment
* fuel power = T_i omega / eta_i; at T = 0 (closed throttle) the fuel flow is that of zero torque
  (no deceleration fuel cut-off in the reference model).

Engine braking with deceleration fuel cut-off (``engine_braking``, docs/spec.md: the complete model, off in every
preset): with the clutch locked, a closed throttle and the engine above ``fuel_cutoff_resume_rpm``, the
fuel is cut and the driveline turns the engine: its brake torque is minus the motoring torque
T_mot = (FMEP(N) + PMEP0) V_d / (4 pi) (friction and closed-throttle pumping), plus any alternator load.
Below the resume speed the engine fires again and its brake torque is zero, as without the feature.

With the defaults the map gives a peak brake efficiency of 35-36 % near 2000-3000 rpm at 85 % load and
an idle fuel flow of about 0.9 L/h of E85 (figures checked in tests/components/test_components.py).
"""
import math
from typing import Annotated, ClassVar, NamedTuple

import numpy as np
from pydantic import Field, model_validator

from ..core.interp import lookup1, lookup2
from ..core import layout
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, AuditRow, Channel
from ..core.schema import Section
from ..units import BAR_PA, G_PER_KG, KW_PER_W, M3_PER_L, RPM_TO_RADPS


# fuels chosen by name, with their own properties: (lower heating value J/kg, density kg/L). E85: the
# reference vehicle's fuel (29.0 MJ/kg, 0.786 kg/L); gasoline (E0): 43.0 MJ/kg x 0.745 kg/L = 8.90 kWh/L,
# one litre of gasoline equivalent (units.KWH_PER_LGE). Another fuel: any other name, with both
# properties given.
FUELS = {"e85": (29.0e6, 0.786), "gasoline": (43.0e6, 0.745), "e0": (43.0e6, 0.745)}
FUEL_PROPERTY_TOLERANCE = 0.02


class FuelConfig(Section):
    # fields that follow from another one when not given (config leaves them out of the defaults it fills in)
    DERIVED_FROM: ClassVar[dict] = {"lower_heating_value_j_per_kg": "name", "density_kg_per_l": "name"}
    name: str = Field(description="E85 or gasoline (E0) take their own heating value and density; "
                                         "another name needs both given",
                      min_length=1, max_length=80)
    lower_heating_value_j_per_kg: float | None = Field(None, gt=1e6, lt=60e6,
                                                       description="default: the named fuel's")
    density_kg_per_l: float | None = Field(None, gt=0.3, lt=1.2, description="default: the named fuel's")
    tank_l: float = Field(gt=0, lt=1000, description="usable fuel tank volume")

    @model_validator(mode="before")
    @classmethod
    def _named_fuel(cls, data):
        """A known fuel's properties fill what is not given; a given one that contradicts the name (by more
        than 2 %) is an error, so that naming a fuel can never keep another fuel's heating value."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        name = data.get("name", "E85")
        props = FUELS.get(str(name).strip().lower())
        for key, i, unit, scale in (("lower_heating_value_j_per_kg", 0, "MJ/kg", 1e-6), ("density_kg_per_l", 1, "kg/L", 1.0)):
            given = data.get(key)
            if given is None:
                if props is None:
                    raise ValueError(f"fuel {name!r} is not one phevsim knows (E85, gasoline): give its "
                                     f"{key}")
                data[key] = props[i]
            elif props is not None and isinstance(given, (int, float)) and not isinstance(given, bool) \
                    and abs(given / props[i] - 1.0) > FUEL_PROPERTY_TOLERANCE:
                raise ValueError(f"{key} {given:g} contradicts the fuel {name!r} ({props[i] * scale:g} {unit}): "
                                 f"leave it out to take the fuel's own, or give the fuel another name")
        return data


class EngineConfig(Section):
    displacement_l: float = Field(gt=0.1, lt=10,
                                  description="swept volume (the fuel map's friction and pumping torques from their mean effective pressures)")
    idle_speed_rpm: float = Field(gt=200, lt=2000,
                                  description="idle speed")
    max_speed_rpm: float = Field(gt=2000, lt=12000, description="fuel cut-off (red line)")
    wot_speed_rpm: list[Annotated[float, Field(gt=0)]] = Field(
                                       description="speeds of the full-load (wide-open throttle) torque curve, rising", min_length=2)
    wot_torque_nm: list[Annotated[float, Field(ge=0)]] = Field(
                                       description="full-load brake torque at each of wot_speed_rpm", min_length=2)
    inertia_kgm2: float = Field(ge=0, lt=5,
                                description="rotating inertia of the engine (crank, flywheel)")
    launch_speed_rpm: float = Field(gt=0, description="clutch-slip launch speed at full pedal (tuned)")
    torque_response_s: float = Field(0.0, ge=0.0, lt=2.0, description="time constant of the brake torque's rise "
                                     "toward a higher request (intake filling, throttle; 0: at once)")
    engine_braking: bool = Field(
        False, description="engine braking with deceleration fuel cut-off: a closed throttle in gear, clutch "
                           "locked, above fuel_cutoff_resume_rpm, cuts the fuel and the driveline turns the engine")
    fuel_cutoff_resume_rpm: float = Field(gt=0, lt=6000,
                                          description="below this the fuel cut-off ends (engine_braking)")
    efficiency_bound: bool = Field(False, description="report efficiency clipped to [0, 1] (thesis fix)")
    # Willans / MEP fuel-map model
    indicated_efficiency: float = Field(gt=0.1, lt=0.6,
                                        description="fuel map: indicated efficiency eta_i0 of the combustion")
    heat_loss_coefficient: float = Field(ge=0, lt=0.5,
                                         description="fuel map: heat-loss fall of the indicated efficiency, eta_i0 (1 - k_heat 1000/N), N in rpm")
    enrichment_loss: float = Field(ge=0, lt=0.5,
                                   description="fuel map: indicated efficiency lost to full enrichment at wide-open throttle (k_rich)", json_schema_extra={"unit": "-"})
    fmep_bar: list[Annotated[float, Field(gt=-1000, lt=1000)]] = Field(min_length=3, max_length=3, description="FMEP = c0 + c1 N + c2 N^2, N in krpm")
    pmep_bar: float = Field(ge=0, lt=1.0, description="pumping MEP at closed throttle")
    fuel: FuelConfig

    @model_validator(mode="after")
    def _curve(self):
        if self.engine_braking and self.fuel_cutoff_resume_rpm <= self.idle_speed_rpm:
            raise ValueError(f"fuel_cutoff_resume_rpm ({self.fuel_cutoff_resume_rpm:g}) must be above idle_speed_rpm "
                             f"({self.idle_speed_rpm:g}): the fuel comes back before the engine falls to idle")
        if len(self.wot_speed_rpm) != len(self.wot_torque_nm) or len(self.wot_speed_rpm) < 2:
            raise ValueError("wot_speed_rpm and wot_torque_nm must be lists of the same length (>= 2)")
        if any(b <= a for a, b in zip(self.wot_speed_rpm, self.wot_speed_rpm[1:])):
            raise ValueError("wot_speed_rpm must increase")
        if any(t <= 0 for t in self.wot_torque_nm):
            raise ValueError("wot_torque_nm must be positive")
        return self


N_SPEED = 141
N_TORQUE = 81


class Engine(NamedTuple):
    torque_response_s: float
    idle_radps: float
    max_radps: float
    launch_radps: float
    inertia_kgm2: float
    lhv_j_per_kg: float
    engine_braking: bool
    resume_radps: float      # fuel cut-off ends below this speed
    efficiency_bound: bool
    w0: float
    dw: float
    wot_nm: np.ndarray       # WOT torque on the speed grid
    motoring_nm: np.ndarray  # friction + closed-throttle pumping torque on the speed grid (engine braking)
    t0: float
    dt_nm: float
    fuel_kgps: np.ndarray    # [speed, torque]


def mep_torque_nm(cfg: EngineConfig, mep_bar):
    """Torque [N m] of a mean effective pressure [bar] on a four-stroke engine: MEP V_d / (4 pi)."""
    return mep_bar * BAR_PA * cfg.displacement_l * M3_PER_L / (4 * math.pi)


def friction_torque_nm(cfg: EngineConfig, speed_rpm):
    n = np.asarray(speed_rpm, float) / 1000.0
    f0, f1, f2 = cfg.fmep_bar
    return mep_torque_nm(cfg, f0 + f1 * n + f2 * n * n)


def motoring_torque_nm(cfg: EngineConfig, speed_rpm):
    """Torque that turns the unfuelled engine at a closed throttle: friction plus pumping (FMEP + PMEP0)."""
    return friction_torque_nm(cfg, speed_rpm) + mep_torque_nm(cfg, cfg.pmep_bar)


def wot_torque_curve_nm(cfg: EngineConfig, speed_rpm):
    return np.interp(speed_rpm, cfg.wot_speed_rpm, cfg.wot_torque_nm)


def fuel_map_model(cfg: EngineConfig, speed_rpm, torque_nm):
    """Fuel mass flow [kg/s] of the Willans/MEP model (vectorised; see module docstring)."""
    n = np.maximum(np.asarray(speed_rpm, float), 1.0)
    t = np.maximum(np.asarray(torque_nm, float), 0.0)
    wot = wot_torque_curve_nm(cfg, n)
    load = np.clip(t / wot, 0.0, 1.0)
    t_ind = t + friction_torque_nm(cfg, n) + mep_torque_nm(cfg, cfg.pmep_bar * (1.0 - load))
    rich = np.clip((load - 0.85) / 0.15, 0.0, 1.0)
    eta_i = (cfg.indicated_efficiency * (1.0 - cfg.heat_loss_coefficient * np.minimum(1000.0 / n, 2.0))
             * (1.0 - cfg.enrichment_loss * rich))
    p_fuel = t_ind * n * RPM_TO_RADPS / eta_i
    return p_fuel / cfg.fuel.lower_heating_value_j_per_kg


def pack(cfg: EngineConfig) -> Engine:
    w_max = cfg.max_speed_rpm * RPM_TO_RADPS
    w = np.linspace(0.0, w_max, N_SPEED)
    rpm = w / RPM_TO_RADPS
    wot = wot_torque_curve_nm(cfg, rpm)
    t_max = max(cfg.wot_torque_nm) * 1.02
    t = np.linspace(0.0, t_max, N_TORQUE)
    fuel = fuel_map_model(cfg, rpm[:, None], t[None, :])
    return Engine(cfg.torque_response_s, cfg.idle_speed_rpm * RPM_TO_RADPS, w_max, cfg.launch_speed_rpm * RPM_TO_RADPS,
                  cfg.inertia_kgm2, cfg.fuel.lower_heating_value_j_per_kg, cfg.engine_braking,
                  cfg.fuel_cutoff_resume_rpm * RPM_TO_RADPS,
                  cfg.efficiency_bound, 0.0, w[1] - w[0], wot, motoring_torque_nm(cfg, rpm),
                  0.0, t[1] - t[0], np.ascontiguousarray(fuel))


@kernel
def max_torque(en, w):
    """WOT torque at speed w [rad/s]; zero past the fuel cut-off speed."""
    if w > en.max_radps:
        return 0.0
    return lookup1(en.w0, en.dw, en.wot_nm, w)


@kernel
def torque_response(en, t_request, t_last, dt):
    """The torque the engine can give this step toward ``t_request`` from its last ``t_last`` [N m]: a
    rise follows a first-order lag of ``torque_response_s`` (the intake manifold filling and the throttle's
    travel), t_last + (t_request - t_last)(1 - exp(-dt / tau)); a fall, and any request without the
    lag, at once."""
    if en.torque_response_s <= 0.0 or t_request <= t_last:
        return t_request
    return t_last + (t_request - t_last) * (1.0 - math.exp(-dt / en.torque_response_s))


@kernel
def rotor_energy(en, w):
    """Kinetic energy [J] of the engine's rotor (crank, flywheel, and a converter's pump) at w [rad/s]."""
    return 0.5 * en.inertia_kgm2 * w * w


@kernel
def rotor_speed_after(en, w0, t_own, t_clutch, dt):
    """The speed [rad/s] at the step's end of a rotor turning apart from the wheels, from ``w0``, when it
    takes the difference between the engine's own torque and the clutch's (or pump's):
    ``J dw/dt = T_own - T_clutch``. Booked at the step's mean speed, that difference is the rotor's
    energy change exactly."""
    return w0 + (t_own - t_clutch) * dt / en.inertia_kgm2


@kernel
def min_torque(en, w):
    """Closed-throttle brake torque with the clutch locked: minus the motoring torque while the fuel is
    cut (engine braking, above the resume speed), else zero."""
    if en.engine_braking and w >= en.resume_radps:
        return -lookup1(en.w0, en.dw, en.motoring_nm, w)
    return 0.0


@kernel
def fuel_rate(en, w, t):
    """Fuel mass flow [kg/s] at speed w [rad/s] and brake torque t [N m] (engine on). A negative brake
    torque is the crank turned by the driveline: with engine braking the fuel is cut (nothing burnt),
    without it the zero-torque flow is burnt."""
    if t < 0.0:
        if en.engine_braking:
            return 0.0
        t = 0.0
    return lookup2(en.w0, en.dw, en.t0, en.dt_nm, en.fuel_kgps, w, t)


@kernel
def efficiency(en, p_mech, p_fuel):
    """Brake efficiency; bounded to [0, 1] with the thesis fix (the original went negative)."""
    if p_fuel <= 0.0:
        return 0.0
    e = p_mech / p_fuel
    if en.efficiency_bound:
        if e < 0.0:
            return 0.0
        if e > 1.0:
            return 1.0
    return e

# the engine's state between steps (layout.state_dtype)
STATE = (
    ("torque_nm", np.float64, 0.0, "the air path's torque of the last step (its torque response)"),
    ("rotor_free", np.bool_, False, "the rotor turned apart from the wheels in the last step (converter or slip)"),
)


# the engine's books (layout.book_layout)
ACCOUNTS = (
    Account("fuel", "J", "source", "fuel energy burnt (lower heating value)"),
    Account("engine_out_pos", "J", "flow", "the crankshaft's output, driving"),
    Account("engine_out_neg", "J", "flow", "the crankshaft's output, motored (negative)"),
    Account("pump_in_pos", "J", "flow", "what enters the launch clutch or the converter's pump (the engine's output "
            "less its rotor's change), driving"),
    Account("pump_in_neg", "J", "flow", "what enters the launch clutch or the converter's pump, back-driven (negative)"),
    Account("engine_rotor_steps", "J", "stored", "the free engine's rotor energy, changed step by step", label="engine_rotor"),
    Account("engine_rotor_transfers", "J", "stored", "the rotor energy moved in or out when the engine couples or "
            "uncouples", label="engine_rotor"),
    Account("fuel_kg", "kg", "statistic", "fuel mass burnt"),
    Account("engine_on_s", "s", "statistic", "time with the engine running"),
)
AUDIT_ROWS = (
    AuditRow("engine", {"fuel": 1.0}, {}, {"engine_out_pos": 1.0, "alternator_in": 1.0}, {"engine_out_neg": 1.0}),
)
CHANNELS = (
    Channel("engine_on", "-", "int", "held", "1: the engine runs"),
    Channel("engine_speed_rpm", "rpm", "float", "held", "engine speed"),
    Channel("engine_torque_nm", "N m", "float", "zero", "engine brake torque"),
    Channel("engine_power_kw", "kW", "float", "zero", "engine brake power"),
    Channel("fuel_rate_gps", "g/s", "float", "zero", "fuel mass flow"),
    Channel("engine_efficiency", "-", "float", "held", "brake thermal efficiency"),
)


# where the engine books its accounts and writes its channels, within its own declarations
FUEL, FUEL_KG = layout.offset(ACCOUNTS, "fuel"), layout.offset(ACCOUNTS, "fuel_kg")
OUT_POS, OUT_NEG = layout.offset(ACCOUNTS, "engine_out_pos"), layout.offset(ACCOUNTS, "engine_out_neg")
PUMP_IN_POS, PUMP_IN_NEG = layout.offset(ACCOUNTS, "pump_in_pos"), layout.offset(ACCOUNTS, "pump_in_neg")
ROTOR_STEPS, ROTOR_TRANSFERS = layout.offset(ACCOUNTS, "engine_rotor_steps"), layout.offset(ACCOUNTS, "engine_rotor_transfers")
SPEED, TORQUE, POWER = (layout.offset(CHANNELS, "engine_speed_rpm"), layout.offset(CHANNELS, "engine_torque_nm"),
                        layout.offset(CHANNELS, "engine_power_kw"))
FUEL_RATE, EFFICIENCY = layout.offset(CHANNELS, "fuel_rate_gps"), layout.offset(CHANNELS, "engine_efficiency")


@kernel_inline
def book(en, acc, a0, out, row, c0, w, t_out, t_alt, mdot, p_fuel, dt):
    """Books the engine's step into its accounts, from ``acc[a0]``, and writes its channels in an output row
    (``row >= 0``), from ``out[row, c0]``: the fuel (``mdot`` [kg/s], its power ``p_fuel`` [W]) and the
    crankshaft's output at the speed ``w`` [rad/s] where it is booked, ``t_out`` [N m] into the driveline or
    the generator (the alternator's ``t_alt`` on top: its own account)."""
    acc[a0 + FUEL] += p_fuel * dt
    acc[a0 + FUEL_KG] += mdot * dt
    layout.book_signed(acc, a0 + OUT_POS, a0 + OUT_NEG, t_out * w, dt)
    if row >= 0:
        out[row, c0 + SPEED] = w / RPM_TO_RADPS
        out[row, c0 + TORQUE] = t_out + t_alt
        out[row, c0 + POWER] = (t_out + t_alt) * w * KW_PER_W
        out[row, c0 + FUEL_RATE] = mdot * G_PER_KG
        out[row, c0 + EFFICIENCY] = efficiency(en, (t_out + t_alt) * w, p_fuel)


@kernel_inline
def book_pump_in(acc, a0, p_pump, dt):
    """Books what enters the launch clutch or the converter's pump [W] (the engine's output less its rotor's
    change; > 0 driving) into the engine's accounts, from ``acc[a0]``."""
    layout.book_signed(acc, a0 + PUMP_IN_POS, a0 + PUMP_IN_NEG, p_pump, dt)


@kernel_inline
def book_rotor(acc, a0, e_steps_j, e_transfer_j):
    """Books the free rotor's energy change this step (``e_steps_j`` [J], spun up by the engine's own torque
    beyond what it passes on) and what moves into it when it uncouples from the car (``e_transfer_j``,
    negative when it couples and gives it back) into the engine's accounts, from ``acc[a0]``."""
    acc[a0 + ROTOR_STEPS] += e_steps_j
    acc[a0 + ROTOR_TRANSFERS] += e_transfer_j
