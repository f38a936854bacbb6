"""6-speed automatic transmission (docs/spec.md §6).

Gear ratios 4.58 / 2.96 / 1.91 / 1.45 / 1.00 / 0.75, a constant gear efficiency (the reference
averaged 94.5 %), the gear-stage loss rule of :mod:`phevsim.components.gearing` and a shift schedule
of (accelerator pedal, vehicle speed) with hysteresis. Neutral (gear 0) whenever the engine is off.

Shift schedule (an assumption; the production maps are not public, docs/spec.md §6):

* upshift n -> n+1 at ``upshift_light_mph[n]`` for pedal <= ``light_pedal``, rising with pedal to the
  speed at which the engine reaches ``full_pedal_upshift_rpm`` at full pedal: along x^p of the pedal's
  share x between light and full pedal, p = ``upshift_pedal_exponent`` (1: linear; a fuel-economy
  schedule keeps its part-load lines low with p > 1 and rises steeply only near full pedal);
* downshift n -> n-1 when the speed falls ``downshift_offset_mph`` below the n-1 -> n upshift speed
  at the present pedal, skipping gears down to the one the schedule asks for at that pedal (a pedal
  step from cruise goes 6 -> 3 at once, as automatics do);
* kick-down: pedal >= ``kickdown_pedal`` drops to the lowest gear in which the engine speed stays
  below ``kickdown_max_rpm``;
* no shift within ``min_gear_time_s`` of the last one, except the over-speed upshift: at the full-pedal
  upshift point (the engine at ``full_pedal_upshift_rpm``) the gear goes up whatever the time in gear,
  so a kick-down followed by motor assist cannot drag the engine past its red line;
* shift execution: for ``shift_time_s`` after a change between two gears (not from neutral) the
  engine torque is cut (docs/spec.md: the complete model: about 0.5 s, 30-90 %): by ``shift_torque_cut`` at full pedal,
  by ``shift_torque_cut_light`` at or below ``light_pedal``, linearly between, at the pedal of the
  shift's start (transmission controllers cut most at high load);
* downshift synchronisation (``downshift_sync``): a downshift with the clutch locked does not jump the
  engine to the new gear's speed; over ``shift_time_s`` its speed rises along a ramp to it
  (:func:`sync_speed`), its rotor free of the wheels. Under power (a positive torque request) the
  off-going clutch of the old gear slips, the engine turning faster than the old gear's coupled speed:
  the engine's torque spins its rotor up and the rest passes through the old gear (:func:`sync_gear`).
  Coasting, the on-coming clutch of the new gear slips, the engine turning slower than the new gear's
  coupled speed: it drags the rotor up with the car's energy. Either way the torque passes from the
  faster side to the slower, so the slip loss is never negative, and the rotor's energy is paid
  (:func:`sync_torques`). Upshifts jump (the rotor's energy released is booked as a loss), unless
  ``upshift_sync`` (off in thesis and original) gives them the same inertia phase: the engine slows to the new
  gear's speed through the new gear's slipping clutch, its rotor's energy passed to the wheels;
* shift-back guard (``anti_hunting``): a schedule upshift is not taken when the pedal the driver
  would need in the new gear, for the same wheel force, makes the schedule shift straight back down
  (the controller gives that pedal, controller.pedal_in_gear). Without it a cruise between two
  gears' lines hunts: the upshift lowers the wheel force at the pedal, the driver presses further,
  and the pressed pedal calls the downshift.

Eco and sport shift-map pairs (docs/spec.md: the complete model): each map is a pair of light-pedal upshift speeds and a
full-pedal upshift engine speed (its downshifts follow from it as above). ``shift_map`` picks the map
driven in normal driving: ``normal`` (``upshift_light_mph``, ``full_pedal_upshift_rpm``), ``eco``
(the light-pedal speeds x ``eco_upshift_scale``, full pedal at ``eco_full_pedal_upshift_rpm``) or
``sport`` (x ``sport_upshift_scale``, ``sport_full_pedal_upshift_rpm``). In sport mode (the
controller's latch) the sport map is used whatever ``shift_map`` says, at full pedal (the full-load
schedule: every shift at the full-pedal line) or, with ``sport_follows_pedal``, at the accelerator's
position (a sport map that shifts later than the normal one at every pedal, and downshifts when
braking at the light-pedal lines, as the production sport modes do).
"""
from typing import Annotated, Literal, NamedTuple

import numpy as np
from pydantic import Field, model_validator

from ..core import layout
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, AuditRow, Channel
from ..core.schema import Section
from . import engine
from .gearing import input_torque as stage_input_torque
from .gearing import output_torque as stage_output_torque
from .gearing import reflected_inertia
from ..units import MPH_TO_MPS, RPM_TO_RADPS


class TransmissionConfig(Section):
    ratios: list[Annotated[float, Field(gt=0)]] = Field(
                                description="gear ratios (input speed / output speed), 1st to top gear, falling", json_schema_extra={"unit": "-"}, min_length=1)
    efficiency: float = Field(gt=0, le=1,
                              description="mechanical efficiency of the gearbox in every gear")
    reverse_flow_loss: bool = Field(False,
                                    description="losses also when back-driven (T_out = ratio T_in / efficiency)")
    inertia_in_kgm2: float = Field(ge=0, description="input shaft and gears")
    inertia_out_kgm2: float = Field(ge=0, description="output shaft and gears")
    upshift_light_mph: list[Annotated[float, Field(gt=0)]] = Field(
                                           description="the schedule's upshift speeds at light_pedal (1-2, 2-3, ...), one per upshift")
    light_pedal: float = Field(ge=0, lt=1,
                               description="accelerator position (0-1) of the schedule's light-pedal line")
    upshift_pedal_exponent: float = Field(1.0, ge=0.5, le=5.0, description="the upshift speeds rise with x^p of "
                                          "the pedal's share x between light and full pedal (1: linear)")
    full_pedal_upshift_rpm: float = Field(gt=1000,
                                          description="normal map: the engine speed of an upshift at full pedal")
    downshift_offset_mph: float = Field(ge=0,
                                        description="a downshift comes this far below the upshift speed into the gear")
    downshift_pedal_offset: float = Field(ge=0, lt=1, description="the downshift line at a pedal is the "
                                          "upshift line at this much less pedal (and downshift_offset_mph lower)",
                                          json_schema_extra={"unit": "-"})
    kickdown_pedal: float = Field(gt=0, le=1.0,
                                  description="accelerator position (0-1) at or above which a kick-down drops gears")
    kickdown_max_rpm: float = Field(gt=1000,
                                    description="a kick-down drops to the lowest gear whose engine speed stays below this")
    min_gear_time_s: float = Field(ge=0,
                                   description="no shift within this time of the last one (but the over-speed upshift)")
    shift_time_s: float = Field(ge=0, lt=3, description="shift execution: duration of a gear change")
    shift_torque_cut: float = Field(0.0, ge=0, le=1, description="engine torque cut during a shift at full "
                                                                 "pedal (0-1, tuned)", json_schema_extra={"unit": "-"})
    shift_torque_cut_light: float = Field(0.0, ge=0, le=1, description="the cut at or below light_pedal "
                                                                       "(0-1, assumed)", json_schema_extra={"unit": "-"})
    shift_map: Literal["normal", "eco", "sport"] = Field("normal", description="the map of normal driving")
    eco_upshift_scale: float = Field(1.0, gt=0.3, le=1.0, description="eco map: light-pedal upshift speeds "
                                                                       "x this")
    eco_full_pedal_upshift_rpm: float = Field(gt=1000,
                                              description="eco map: the engine speed of an upshift at full pedal")
    sport_upshift_scale: float = Field(1.0, ge=1.0, lt=3.0, description="sport map: light-pedal upshift "
                                                                       "speeds x this")
    sport_full_pedal_upshift_rpm: float = Field(gt=1000,
                                                description="sport map: the engine speed of an upshift at full pedal")
    anti_hunting: bool = Field(False, description="shift-back guard: no schedule upshift into a gear the "
                                                 "schedule would leave again at the pedal it needs")
    downshift_sync: bool = Field(False, description="a locked downshift spins the engine up to the new gear's "
                                                   "speed over shift_time_s, paid by the engine's torque under "
                                                   "power and by the car's when coasting (off: it jumps there)")
    sport_follows_pedal: bool = Field(False, description="in sport mode the schedule reads the accelerator on the "
                                                          "sport map (off: it reads full pedal, the full-load schedule)")
    upshift_sync: bool = Field(False, description="an upshift's inertia phase: the engine slows to the new "
                                                  "gear's speed over shift_time_s through the new gear's slipping "
                                                  "clutch, its rotor's energy passed to the wheels (off: it "
                                                  "jumps there, the energy booked as a loss)")

    @model_validator(mode="after")
    def _check(self):
        if len(self.ratios) < 1:
            raise ValueError("ratios must not be empty")
        if any(r <= 0 for r in self.ratios):
            raise ValueError("ratios must be positive")
        if len(self.upshift_light_mph) != len(self.ratios) - 1:
            raise ValueError("upshift_light_mph needs one speed per upshift (len(ratios) - 1)")
        return self


class Transmission(NamedTuple):
    ratios: np.ndarray
    n_gears: int
    efficiency: float
    reverse_flow_loss: bool
    inertia_in_kgm2: float
    inertia_out_kgm2: float
    up_light_mps: np.ndarray   # [map, upshift]: map 0 the one of normal driving, map 1 sport mode's
    up_full_mps: np.ndarray
    light_pedal: float
    up_pedal_exponent: float
    down_offset_mps: float
    down_pedal_offset: float
    kickdown_pedal: float
    kickdown_max_radps: float
    min_gear_time_s: float
    shift_time_s: float
    shift_torque_cut: float
    shift_torque_cut_light: float
    anti_hunting: bool
    downshift_sync: bool
    upshift_sync: bool
    sport_follows_pedal: bool


def shift_map(cfg: TransmissionConfig, name: str, final_ratio: float, wheel_radius_m: float):
    """(light-pedal upshift speeds, full-pedal upshift speeds) [m/s] of the map ``name`` (normal, eco,
    sport)."""
    scale, rpm = {"normal": (1.0, cfg.full_pedal_upshift_rpm),
                  "eco": (cfg.eco_upshift_scale, cfg.eco_full_pedal_upshift_rpm),
                  "sport": (cfg.sport_upshift_scale, cfg.sport_full_pedal_upshift_rpm)}[name]
    ratios = np.asarray(cfg.ratios, float)
    up_full = rpm * RPM_TO_RADPS / (ratios[:-1] * final_ratio) * wheel_radius_m
    up_light = np.asarray(cfg.upshift_light_mph, float) * scale * MPH_TO_MPS
    return up_light, np.maximum(up_full, up_light)


def pack(cfg: TransmissionConfig, final_ratio: float, wheel_radius_m: float) -> Transmission:
    ratios = np.asarray(cfg.ratios, float)
    maps = [shift_map(cfg, name, final_ratio, wheel_radius_m) for name in (cfg.shift_map, "sport")]
    up_light = np.ascontiguousarray(np.array([m[0] for m in maps]).reshape(2, len(ratios) - 1))
    up_full = np.ascontiguousarray(np.array([m[1] for m in maps]).reshape(2, len(ratios) - 1))
    return Transmission(ratios, len(ratios), cfg.efficiency, cfg.reverse_flow_loss, cfg.inertia_in_kgm2,
                        cfg.inertia_out_kgm2, up_light, up_full,
                        cfg.light_pedal, cfg.upshift_pedal_exponent, cfg.downshift_offset_mph * MPH_TO_MPS,
                        cfg.downshift_pedal_offset,
                        cfg.kickdown_pedal,
                        cfg.kickdown_max_rpm * RPM_TO_RADPS, cfg.min_gear_time_s, cfg.shift_time_s,
                        cfg.shift_torque_cut, cfg.shift_torque_cut_light, cfg.anti_hunting,
                        cfg.downshift_sync, cfg.upshift_sync, cfg.sport_follows_pedal)


@kernel
def ratio(tr, gear):
    if gear <= 0:
        return 0.0
    return tr.ratios[gear - 1]


@kernel
def schedule_pedal(tr, accel, sport):
    """The pedal the shift schedule reads: the accelerator, or in sport mode full pedal (the full-load
    schedule) unless ``sport_follows_pedal``, which reads the accelerator on the sport map."""
    if sport and not tr.sport_follows_pedal:
        return 1.0
    return accel


@kernel
def load_share(tr, pedal):
    """Where the pedal lies between light pedal (0) and full pedal (1), clipped: the axis along which
    the upshift speeds and the shift's torque cut rise."""
    x = (pedal - tr.light_pedal) / (1.0 - tr.light_pedal)
    return min(max(x, 0.0), 1.0)


@kernel
def upshift_speed(tr, gear, pedal, sport=False):
    """Vehicle speed [m/s] of the gear -> gear+1 upshift at this accelerator pedal (``sport``: on the
    sport map)."""
    m = 1 if sport else 0
    x = load_share(tr, pedal)
    if tr.up_pedal_exponent != 1.0:
        x = x ** tr.up_pedal_exponent
    lo = tr.up_light_mps[m, gear - 1]
    return lo + (tr.up_full_mps[m, gear - 1] - lo) * x


@kernel
def downshift_speed(tr, gear, pedal, sport=False):
    """Vehicle speed [m/s] below which the gear+1 -> gear downshift happens at this pedal: the upshift
    line at ``downshift_pedal_offset`` less pedal, ``downshift_offset_mph`` lower."""
    return upshift_speed(tr, gear, pedal - tr.down_pedal_offset, sport) - tr.down_offset_mps


@kernel
def schedule_gear(tr, v, pedal, sport=False):
    """Gear the schedule picks from rest of shift history (used when the engine is started)."""
    g = 1
    while g < tr.n_gears and v > upshift_speed(tr, g, pedal, sport):
        g += 1
    return g


@kernel
def select_gear(tr, gear, time_in_gear, engine_on, v, pedal, w_per_ratio, slip=1.0, sport=False):
    """Next gear. ``w_per_ratio``: transmission output speed [rad/s] (engine speed = it x ratio x slip);
    ``slip``: engine / transmission-input speed (> 1 through an unlocked torque converter), so that the
    engine-speed limits (full-pedal upshift, kick-down) hold for the engine itself; ``sport``: on the
    sport map (sport mode)."""
    if not engine_on:
        return 0
    if gear == 0:
        return schedule_gear(tr, v, pedal, sport)
    if over_speed(tr, gear, v, slip, sport):
        return gear + 1   # over-speed: the full-pedal upshift point is reached, even within min_gear_time_s
    if time_in_gear < tr.min_gear_time_s:
        return gear
    if gear < tr.n_gears and v > upshift_speed(tr, gear, pedal, sport):
        return gear + 1
    return downshift_gear(tr, gear, v, pedal, w_per_ratio, slip, sport)


@kernel
def downshift_gear(tr, gear, v, pedal, w_per_ratio, slip=1.0, sport=False):
    """The gear the schedule shifts down to from ``gear`` at this speed and pedal (``gear`` itself if
    none): a schedule downshift, straight to the gear the schedule asks for (skip-shift), or a
    kick-down, to the lowest gear that keeps the engine below ``kickdown_max_rpm``."""
    if gear > 1:
        if v < downshift_speed(tr, gear - 1, pedal, sport):
            g = gear - 1
            while g > 1 and v < downshift_speed(tr, g - 1, pedal, sport):
                g -= 1
            return g
        if pedal >= tr.kickdown_pedal and w_per_ratio * slip * tr.ratios[gear - 2] < tr.kickdown_max_radps:
            g = gear - 1
            while g > 1 and w_per_ratio * slip * tr.ratios[g - 2] < tr.kickdown_max_radps:
                g -= 1
            return g
    return gear


@kernel
def over_speed(tr, gear, v, slip=1.0, sport=False):
    """The engine has reached the full-pedal upshift point in ``gear`` (the upshift is then forced)."""
    return 0 < gear < tr.n_gears and v * slip > tr.up_full_mps[1 if sport else 0, gear - 1]


@kernel
def keeps_upshift(tr, gear, new_gear, v, pedal_new, w_per_ratio, slip=1.0, sport=False):
    """Shift-back guard (``anti_hunting``): a schedule upshift ``gear -> new_gear`` is taken only if, at
    the pedal the driver needs in ``new_gear`` for the same wheel force, ``pedal_new``, the schedule
    would neither shift straight back down nor kick down. Over-speed upshifts are always taken."""
    if not tr.anti_hunting or new_gear <= gear or gear <= 0 or over_speed(tr, gear, v, slip, sport):
        return True
    return downshift_gear(tr, new_gear, v, pedal_new, w_per_ratio, slip, sport) == new_gear


@kernel
def shift_cut(tr, pedal):
    """The engine torque cut of a shift started at this pedal: ``shift_torque_cut_light`` at or below
    ``light_pedal``, rising linearly to ``shift_torque_cut`` at full pedal."""
    x = load_share(tr, pedal)
    return tr.shift_torque_cut_light * (1.0 - x) + tr.shift_torque_cut * x


@kernel
def shift_torque_factor(tr, time_in_gear, shifting, cut):
    """Share of the engine torque passed while a shift executes (``cut``: the shift's, shift_cut)."""
    if shifting and time_in_gear < tr.shift_time_s:
        return 1.0 - cut
    return 1.0


@kernel
def output_torque(tr, gear, t_in):
    if gear <= 0:
        return 0.0
    return stage_output_torque(tr.ratios[gear - 1], tr.efficiency, tr.reverse_flow_loss, t_in)


@kernel
def input_torque(tr, gear, t_out):
    if gear <= 0:
        return 0.0
    return stage_input_torque(tr.ratios[gear - 1], tr.efficiency, tr.reverse_flow_loss, t_out)


@kernel
def output_inertia(tr, gear, j_source):
    """Inertia at the output shaft; the input side (and the engine) only count in gear."""
    if gear <= 0:
        return tr.inertia_out_kgm2
    return reflected_inertia(tr.ratios[gear - 1], tr.inertia_in_kgm2, tr.inertia_out_kgm2, j_source)


@kernel
def launch_clutch(tr, gear, w_out, idle_radps, launch_radps, accel):
    """Engine speed and lock state with a gear engaged. There is no torque converter (as in the
    reference): below the slip speed ``idle + accel (launch - idle)`` a launch clutch slips with the
    engine held at that speed, passing the engine torque; above it the clutch is locked."""
    w_coupled = w_out * ratio(tr, gear)
    w_slip = idle_radps + accel * max(launch_radps - idle_radps, 0.0)
    if w_coupled >= w_slip:
        return w_coupled, True
    return w_slip, False


@kernel
def slip_speed_reached(en, w_e0, w_slip, t_alt, dt):
    """The engine's speed at the step's end while the launch clutch slips: the slip speed, unless the
    engine's full-load torque (less the alternator's ``t_alt``) cannot spin its rotor up that far in one
    step (an engagement from idle with the pedal already down); then the speed to which that torque,
    at the step's mean speed, spins it, the clutch passing nothing (bisection)."""
    j_dt = en.inertia_kgm2 / dt
    if w_slip <= w_e0 or j_dt * (w_slip - w_e0) <= engine.max_torque(en, 0.5 * (w_e0 + w_slip)) - t_alt:
        return w_slip
    lo, hi = w_e0, w_slip
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if j_dt * (mid - w_e0) <= engine.max_torque(en, 0.5 * (w_e0 + mid)) - t_alt:
            lo = mid
        else:
            hi = mid
    return lo


@kernel
def launch_clutch_torques(j_engine, w_e0, w_e, t_drive, t_max, dt):
    """Torques while the launch clutch slips: (the engine's own torque, the clutch's input torque).
    The engine turns at the slip speed; its rotor (inertia ``j_engine``) goes from ``w_e0`` to ``w_e``
    over the step, so ``j_engine (w_e - w_e0) / dt`` of torque spins it. Speeding up, the engine gives
    that on top of ``t_drive`` (within ``t_max``, the rest coming off the clutch's share, which never
    goes below zero); slowing down, the rotor's energy passes through the clutch with ``t_drive``. The
    difference, times the step's mean engine speed, is the rotor's energy change exactly."""
    spin = j_engine * (w_e - w_e0) / dt
    if spin <= 0.0:
        return t_drive, t_drive - spin
    t_own = min(t_drive + spin, max(t_max, spin))
    return t_own, t_own - spin


@kernel
def syncing(tr, shifting, shift_up, time_in_gear, w_e0, w_coupled):
    """A locked gear change's synchronisation is under way, within its ``shift_time_s``: a downshift
    (``downshift_sync``) with the engine (at ``w_e0``) still slower than the new gear's coupled speed, or
    an upshift's inertia phase (``upshift_sync``) with the engine still faster."""
    if not shifting or time_in_gear >= tr.shift_time_s:
        return False
    if shift_up:
        return tr.upshift_sync and w_e0 > w_coupled
    return tr.downshift_sync and w_e0 < w_coupled


@kernel
def sync_speed(tr, time_in_gear, w_e0, w_coupled, w_floor, dt):
    """The engine's speed at the end of this step of a gear change's synchronisation: the rest of the way
    from ``w_e0`` to the new gear's coupled speed ``w_coupled`` closed evenly over the shift time left,
    so it arrives as the shift ends; never below ``w_floor``, the speed of the side the clutch passes
    the engine's torque to (a powered downshift: the old gear's; an upshift: the new gear's, as the car
    gains speed). A downshift's speed never rises above ``w_coupled``."""
    share = min(dt / max(tr.shift_time_s - time_in_gear, dt), 1.0)
    w = max(w_e0 + (w_coupled - w_e0) * share, w_floor)
    return min(w, w_coupled) if w_coupled >= w_e0 else w


@kernel
def sync_gear(gear, from_gear, power_on, shift_up=False):
    """The gear whose clutch passes the torque during a synchronisation: in a downshift under power the
    old gear's (off-going, the engine faster than it), coasting the new gear's (on-coming, slower); in
    an upshift the new gear's (on-coming, the engine faster than it)."""
    return from_gear if (power_on and not shift_up) else gear


@kernel
def sync_torques(j_engine, w_e0, w_e, t_drive, t_max, dt, power_on):
    """Torques while a gear change synchronises: (the engine's own torque, the clutch's input torque).
    The rotor (inertia ``j_engine``) goes from ``w_e0`` to ``w_e``. ``power_on`` (a powered downshift, or
    any upshift): as a slipping launch clutch does (launch_clutch_torques), the engine spins the rotor up
    on top of its drive, within its full load, or a slowing rotor's energy passes through the clutch
    with the drive; coasting (a downshift) the engine gives ``t_drive`` (nothing, or its fuel-cut drag)
    and the clutch drags the rotor up, its torque ``t_drive`` less the spin-up torque."""
    if power_on:
        return launch_clutch_torques(j_engine, w_e0, w_e, t_drive, t_max, dt)
    return t_drive, t_drive - j_engine * (w_e - w_e0) / dt

# the transmission's state between steps (layout.state_dtype)
STATE = (
    ("gear", np.int64, 0, "engaged gear (0: neutral)"),
    ("t_in_gear_s", np.float64, 0.0, "time since the last gear change"),
    ("shifting", np.bool_, False, "the last gear change was between two gears (not from or to neutral)"),
    ("shift_up", np.bool_, False, "the last gear change was an upshift"),
    ("shift_cut", np.float64, 0.0, "the engine torque cut of the shift in progress (shift_cut)"),
    ("shift_from", np.int64, 0, "the gear before the last gear change"),
    ("sync", np.bool_, False, "the last step was a step of a gear change's synchronisation"),
)


# the transmission's books (layout.book_layout): the launch clutch or converter and the gearbox, and the
# gear in the record
ACCOUNTS = (
    Account("clutch_out_pos", "J", "flow", "the launch clutch's (or converter's) output into the gearbox, driving"),
    Account("clutch_out_neg", "J", "flow", "the launch clutch's (or converter's) output, back-driven (negative)"),
    Account("transmission_out_pos", "J", "flow", "the gearbox's output, driving"),
    Account("transmission_out_neg", "J", "flow", "the gearbox's output, back-driven (negative)"),
)
AUDIT_ROWS = (
    AuditRow("clutch", {"pump_in_pos": 1.0}, {"pump_in_neg": 1.0}, {"clutch_out_pos": 1.0}, {"clutch_out_neg": 1.0}),
    AuditRow("transmission", {"clutch_out_pos": 1.0}, {"clutch_out_neg": 1.0}, {"transmission_out_pos": 1.0},
             {"transmission_out_neg": 1.0}),
)
CHANNELS = (
    Channel("gear", "-", "int", "held", "the engaged gear (0 neutral)"),
    Channel("sport_mode", "-", "int", "held", "1: the sport shift map"),
    Channel("engine_coupled", "-", "int", "held", "1: the engine turns with the wheels, in gear with its clutch locked; "
            "0 while the launch clutch slips, an unlocked converter converts, a gear change synchronises, in "
            "neutral and with the engine off"),
)


# where the transmission books its accounts, within its own declarations
CLUTCH_POS, CLUTCH_NEG = layout.offset(ACCOUNTS, "clutch_out_pos"), layout.offset(ACCOUNTS, "clutch_out_neg")
OUT_POS, OUT_NEG = layout.offset(ACCOUNTS, "transmission_out_pos"), layout.offset(ACCOUNTS, "transmission_out_neg")


@kernel_inline
def book(acc, a0, p_clutch_out, p_out, dt):
    """Books the launch clutch's (or converter's) output into the gearbox and the gearbox's output [W]
    (> 0 driving) into the transmission's accounts, from ``acc[a0]``."""
    layout.book_signed(acc, a0 + CLUTCH_POS, a0 + CLUTCH_NEG, p_clutch_out, dt)
    layout.book_signed(acc, a0 + OUT_POS, a0 + OUT_NEG, p_out, dt)
