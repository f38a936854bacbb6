"""Supervisory controller (docs/spec.md §11): operating mode, torque split, braking blend, creep.

* Charge depleting (CD): electric only, engine off, transmission in neutral.
* Charge sustaining (CS), latched once SOC falls to ``cs_switch_soc``: the engine runs (idles at
  stops), drives the front axle through the automatic and holds the pack in a band around
  ``cs_target_soc`` through the road: below the target the engine pushes more and the rear motor
  regenerates the difference (charging), above it the engine pushes less and the motor drives the
  difference (discharging), by a power proportional to the SOC error within ``cs_max_charge_power_kw``
  and ``cs_max_discharge_power_kw``; the motor assists when the driver asks for more than the engine
  gives and regenerates when braking. The motor's propulsion fades to nothing as the SOC falls from
  ``cs_soc_floor`` + ``cs_floor_band`` to ``cs_soc_floor``, so the pack is never driven below the floor
  (in sport mode too). The engine's available force counts what the torque converter multiplies at its
  present speed ratio, and with ``cs_shift_torque_fill`` the motor fills the torque a shift cuts.
* Accelerator: the pedal asks for a fraction of the wheel force available in the mode (CD: motor;
  CS: engine in the present gear + motor). Sport mode (performance events): each axle at the pedal
  fraction of its own full torque.
* Braking: regeneration first, within ``regen_torque_fraction`` of the motor's torque curve, the battery's charge power and the
  regeneration speed window (off below ``regen_cut_off_rpm``, back on above ``regen_resume_rpm``);
  friction brakes for the rest.
* Creep: in Drive with the accelerator released and the brake-light switch open, the motor gives a
  creep force that fades out at ``creep_speed_mps`` (emulating the stock automatic).
* Key off or Park: no propulsion and no creep.
* Sport mode (performance events): enabled by a short accelerator pulse from standstill (the
  performance cycle's 1 s speed pulse), it starts the engine whatever the SOC, runs the automatic
  on its full-load schedule and gives each axle the pedal fraction of its full torque.
* ``motor_enabled = False``: the engine-only variant (the motor gives no torque, CS operation).
"""
from typing import NamedTuple

import numpy as np
from pydantic import Field, model_validator

from ..core.jit import kernel_inline
from ..core.layout import Account, Channel
from ..core.schema import Section
from . import battery, brakes, dcdc, engine, gearing, inverter, motor, transmission

MODE_CD = 0
MODE_CS = 1

# state layout
S_MODE = 0
S_REGEN = 1
S_SWITCH_TIME = 2
S_SWITCH_DIST = 3
S_SPORT = 4
S_PULSE_T0 = 5      # time the accelerator was pressed from standstill (-1: not pressed)
S_PULSE_VMAX = 6    # highest speed during that press
S_F_MOTOR_MAX = 7   # the motor's available wheel force at the last step [N] (for the shift-back guard)
S_PULSE_PMAX = 8    # the highest accelerator of the candidate pulse
S_SWITCH_SOC = 9    # the SOC at the CD -> CS switch (-1: no switch)
N_STATE = 10

# the cycle's key and shifter codes (docs/spec.md §12; a cycle file is checked against these in phevsim.cycles)
KEY_OFF = 0
KEY_ACC = 1
KEY_RUN = 2
KEY_CRANK = 3
SHIFT_PARK = 1
SHIFT_NEUTRAL = 3
SHIFT_DRIVE = 4
MIN_POWER_LIMIT_RADPS = 1.0   # the motor's power limit is evaluated at least at this speed
LOSS_MARGIN_W = 5.0   # an empty pack: the motor generates this much more than its own no-load loss
TORQUE_TOLERANCE_NM = 1e-6   # the motor's power-limited torque is found within this below the limit
CLOSED_THROTTLE = -1e9   # engine torque request: as low as the engine goes (the kernel clips it to its minimum)


class ControllerConfig(Section):
    mode: str = Field(pattern="^(auto|cd|cs)$", description="auto: CD until cs_switch_soc, then CS")
    cs_switch_soc: float = Field(ge=0, le=1,
                                 description="auto mode switches from charge depleting to charge sustaining at this SOC")
    cs_target_soc: float = Field(ge=0, le=1,
                                 description="the SOC charge sustaining holds")
    cs_charge_power_per_soc_w: float = Field(ge=0, description="charge (below the target) or discharge (above it) power per unit SOC error")
    cs_max_charge_power_kw: float = Field(ge=0, description="charge power asked for in CS at most")
    cs_max_discharge_power_kw: float = Field(ge=0, description="discharge power asked for in CS above the "
                                                                     "target at most (0: charge only)")
    cs_min_charge_speed_mps: float = Field(ge=0,
                                           description="in charge sustaining the pack is charged (or discharged toward the target) only above this speed")
    cs_soc_floor: float = Field(ge=0.0, le=0.9, description="in CS the motor never drives the pack below "
                                                                  "this SOC", json_schema_extra={"unit": "-"})
    cs_floor_band: float = Field(gt=0.0, le=0.3, description="the motor's propulsion fades out over this "
                                                                   "much SOC above the floor")
    cs_regen_band: float = Field(0.0, ge=0.0, le=0.5, description="in CS regeneration fades out over this much "
                                 "SOC above the target (0: regenerate at any SOC)")
    cs_assist_band: float = Field(0.0, ge=0.0, le=0.5, description="in CS the motor's assist beyond the SOC's own "
                                  "request fades out over this much SOC below the target (0: assist down to the floor)")
    cs_shift_torque_fill: bool = Field(False, description="in CS the motor fills the engine torque a shift cuts")
    pedal_exponent: float = Field(1.0, ge=0.5, le=3.0, description="torque demand = accelerator^k x available (progressive pedal map; tuned)")
    regen_torque_fraction: float = Field(1.0, ge=0, le=1, description="share of the motor curve used to regenerate when braking")
    creep_force_n: float = Field(0.0, ge=0,
                                 description="the motor's creep force at rest with the accelerator released and the brake off")
    creep_speed_mps: float = Field(gt=0,
                                   description="the creep force fades out linearly up to this speed")
    sport_mode: bool = Field(False, description="start in sport mode (else enabled by the pedal pulse)")
    sport_pulse_enable: bool = Field(False, description="a short accelerator pulse from rest enables sport mode")
    sport_pulse_max_s: float = Field(gt=0, description="the pulse: pressed at most this long")
    sport_pulse_max_speed_mps: float = Field(gt=0, description="the pulse: vehicle stays below this speed")
    sport_pulse_min_pedal: float = Field(ge=0.0, lt=1.0, description="the pulse: the accelerator goes past "
                                         "this, a deliberate press (a converter's creep makes the driver touch it)")
    motor_enabled: bool = Field(description="false: engine-only variant (motor never used)")

    @model_validator(mode="after")
    def _soc_levels(self):
        if self.cs_soc_floor + self.cs_floor_band > self.cs_target_soc:
            raise ValueError(f"cs_soc_floor ({self.cs_soc_floor:g}) + cs_floor_band ({self.cs_floor_band:g}) must not "
                             f"exceed cs_target_soc ({self.cs_target_soc:g}): the motor could never assist at the target")
        return self


class Controller(NamedTuple):
    mode: int            # -1 auto, 0 CD, 1 CS
    cs_switch_soc: float
    cs_target_soc: float
    k_charge: float
    p_charge_max: float
    p_discharge_max: float
    v_charge_min: float
    soc_floor: float
    floor_band: float
    regen_band: float
    assist_band: float
    shift_torque_fill: bool
    pedal_exponent: float
    regen_fraction: float
    creep_force_n: float
    creep_speed_mps: float
    sport_mode: bool
    pulse_enable: bool
    pulse_max_s: float
    pulse_max_v: float
    pulse_min_pedal: float
    motor_enabled: bool


def pack(cfg: ControllerConfig) -> Controller:
    mode = {"auto": -1, "cd": MODE_CD, "cs": MODE_CS}[cfg.mode]
    return Controller(mode, cfg.cs_switch_soc, cfg.cs_target_soc, cfg.cs_charge_power_per_soc_w,
                      cfg.cs_max_charge_power_kw * 1e3, cfg.cs_max_discharge_power_kw * 1e3, cfg.cs_min_charge_speed_mps,
                      cfg.cs_soc_floor, cfg.cs_floor_band, cfg.cs_regen_band, cfg.cs_assist_band, cfg.cs_shift_torque_fill,
                      cfg.pedal_exponent, cfg.regen_torque_fraction, cfg.creep_force_n,
                      cfg.creep_speed_mps, cfg.sport_mode, cfg.sport_pulse_enable, cfg.sport_pulse_max_s,
                      cfg.sport_pulse_max_speed_mps, cfg.sport_pulse_min_pedal, cfg.motor_enabled)


def initial_state(ctrl: Controller, soc0: float):
    s = np.zeros(N_STATE)
    if ctrl.mode >= 0:
        s[S_MODE] = ctrl.mode
    else:
        s[S_MODE] = MODE_CS if soc0 <= ctrl.cs_switch_soc else MODE_CD
    s[S_SWITCH_TIME] = -1.0
    s[S_SWITCH_DIST] = -1.0
    s[S_SWITCH_SOC] = -1.0
    s[S_REGEN] = 0.0
    s[S_SPORT] = 1.0 if ctrl.sport_mode else 0.0
    s[S_PULSE_T0] = -1.0
    return s


@kernel_inline
def update_sport(ct, s, accel, v, t, key):
    """Sport mode: enabled by an accelerator pulse from standstill (pressed at most pulse_max_s while
    the vehicle stays below pulse_max_v, past pulse_min_pedal), latched until the key is switched off."""
    if key == KEY_OFF:
        s[S_SPORT] = 1.0 if ct.sport_mode else 0.0
        s[S_PULSE_T0] = -1.0
        return s[S_SPORT] > 0.0
    if ct.pulse_enable and s[S_SPORT] == 0.0:
        if s[S_PULSE_T0] < 0.0:
            if accel > 0.0 and v < 0.05:
                s[S_PULSE_T0] = t
                s[S_PULSE_VMAX] = v
                s[S_PULSE_PMAX] = accel
        else:
            s[S_PULSE_VMAX] = max(s[S_PULSE_VMAX], v)
            s[S_PULSE_PMAX] = max(s[S_PULSE_PMAX], accel)
            if s[S_PULSE_VMAX] > ct.pulse_max_v or t - s[S_PULSE_T0] > ct.pulse_max_s:
                if accel <= 0.0 and v < 0.05:
                    s[S_PULSE_T0] = -1.0
            elif accel <= 0.0:
                if s[S_PULSE_PMAX] > ct.pulse_min_pedal:   # a deliberate press, not a touch
                    s[S_SPORT] = 1.0
                s[S_PULSE_T0] = -1.0
    return s[S_SPORT] > 0.0


@kernel_inline
def update_mode(ct, s, soc, t, distance_m):
    """Latch CD -> CS at the switch SOC (auto mode); returns the mode."""
    if ct.mode < 0 and s[S_MODE] == MODE_CD and soc <= ct.cs_switch_soc:
        s[S_MODE] = MODE_CS
        s[S_SWITCH_TIME] = t
        s[S_SWITCH_DIST] = distance_m
        s[S_SWITCH_SOC] = soc
    return int(s[S_MODE])


@kernel_inline
def update_regen(mo, s, w_motor):
    """Regeneration speed window with hysteresis (the inverter toggled near stops)."""
    if w_motor < mo.regen_off_radps:
        s[S_REGEN] = 0.0
    elif w_motor > mo.regen_on_radps:
        s[S_REGEN] = 1.0
    return s[S_REGEN] > 0.0


@kernel_inline
def _bus_power(mo, inv, w, t, sign):
    """DC power [W] the pack gives (sign +1, motoring) or takes (sign -1, generating) at torque sign * t."""
    return sign * inverter.dc_power(inv, motor.electrical_power(mo, w, sign * t))


@kernel_inline
def _generating_torque_within_power(mo, inv, w, t_max, p_max):
    """The largest generating torque in [0, t_max] below which the pack is never given more than p_max [W],
    where the power at t_max itself is within it. Generating, the power the bus receives rises with the
    torque and then falls (the copper loss grows with its square: at low speed a high torque returns less
    than a moderate one), so a torque between may give more than either end: the motor's
    generating_peak_torque is where the bus receives the most (the inverter's conversion keeps the order);
    if that is within p_max, all of [0, t_max] is, else the first crossing below it (:func:`_torque_at_power`).
    Called where the power at t_max is within p_max."""
    t_peak = motor.generating_peak_torque(mo, w, t_max)
    if t_peak >= t_max:   # the most at t_max itself, which is within (the caller's condition)
        return t_max
    p_peak = _bus_power(mo, inv, w, t_peak, -1.0)
    if p_peak <= p_max:
        return t_max
    return _torque_at_power(mo, inv, w, t_peak, p_peak, p_max, -1.0)   # below the peak the power rises


@kernel_inline
def _torque_within_power(mo, inv, w, t_max, p_max, sign):
    """The largest torque in [0, t_max] whose bus power stays within p_max [W]: a few proportional steps
    (exact where the power is proportional to torque), then bisection on [0, t] if they have not
    reached the limit (a map whose efficiency changes steeply with torque, e.g. near zero torque)."""
    t = t_max
    for _ in range(3):
        p = _bus_power(mo, inv, w, t, sign)
        if p <= p_max or p <= 0.0:
            if sign < 0.0 and mo.use_loss_map and t == t_max and t_max * w / inv.efficiency > p_max:
                return _generating_torque_within_power(mo, inv, w, t_max, p_max)
            return t
        t *= p_max / p
    if _bus_power(mo, inv, w, t, sign) <= p_max:
        return t
    return _last_torque_within(mo, inv, w, 0.0, t, sign, 1.0, p_max)


@kernel_inline
def _last_torque_within(mo, inv, w, lo, hi, sign, scale, p_max):
    """Bisection for the end of the torques in [lo, hi] whose ``scale`` x bus power (:func:`_bus_power` with
    ``sign``) is within ``p_max``, where it is at ``lo`` and not at ``hi`` and holds on one interval from
    ``lo``: the last torque found within it (to 1e-6 N m)."""
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if scale * _bus_power(mo, inv, w, mid, sign) <= p_max:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-6:
            break
    return lo


@kernel_inline
def _torque_at_power(mo, inv, w, t_hi, p_hi, p_max, sign):
    """The largest torque in [0, t_hi] whose bus power (sign +1: the pack gives it, -1: the pack takes it) is
    at most p_max [W], within TORQUE_TOLERANCE_NM below it, where the power rises with the torque over
    [0, t_hi] and is above p_max at t_hi (``p_hi``): regula falsi in the bracket with the Illinois rule
    (the end kept twice has its residual halved), a handful of evaluations where bisection takes about
    28. 0 if even no torque keeps the power within."""
    lo, f_lo = 0.0, _bus_power(mo, inv, w, 0.0, sign) - p_max
    if f_lo > 0.0:
        return 0.0
    hi, f_hi = t_hi, p_hi - p_max
    side = 0
    for _ in range(60):
        if hi - lo < TORQUE_TOLERANCE_NM:
            break
        x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        # never closer to an end than a quarter of the tolerance, so that the bracket closes
        x = min(max(x, lo + 0.25 * TORQUE_TOLERANCE_NM), hi - 0.25 * TORQUE_TOLERANCE_NM)
        f = _bus_power(mo, inv, w, x, sign) - p_max
        if f <= 0.0:
            lo, f_lo = x, f
            if side < 0:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = x, f
            if side > 0:
                f_lo *= 0.5
            side = 1
    return lo


@kernel_inline
def motor_torque_limits(mo, inv, ba, dc, soc, w, p_aux_w, derate, battery_h=0.0, w_start=-1.0, v=0.0, accel_prev=0.0,
                        m_eff=0.0, dt=0.0):
    """(max motoring torque, max generating torque) [N m, >= 0] within the torque curve, the derate
    (thermal and rating) and the battery's discharge/charge power (less the DC-DC load) in its rating
    state ``battery_h``, at the motor speed ``w``. At a pack too empty to pay the spinning motor's no-load
    loss, the motor must generate it: that torque (motoring limit < 0) and the generating limit are found at
    the lowest mean speed the step is expected to have (generation pays less the slower the motor): its
    start speed ``w_start`` with the car's previous deceleration ``accel_prev`` and that torque's own braking
    of the effective mass ``m_eff`` over half the step ``dt`` (the car's speed ``v``); without them at ``w``."""
    t_curve = motor.max_torque(mo, w) * derate
    p_dis, p_chg = battery.power_limits(ba, soc, battery_h)
    p_dis = 0.95 * p_dis - p_aux_w   # keep a 5 % reserve: the limit is estimated at the step's start
    p_chg += p_aux_w
    t_mot = t_curve
    t_gen = t_curve
    if p_dis <= 0.0:
        t_mot = 0.0
    if p_chg <= 0.0:
        t_gen = 0.0
    # at every speed, and from rest as at 1 rad/s: the step's mean speed is above its start, and a
    # near-stalled motor's losses come from the pack too
    w_p = max(w, MIN_POWER_LIMIT_RADPS)
    t_mot = _torque_within_power(mo, inv, w_p, t_mot, p_dis, 1.0)
    t_gen = _torque_within_power(mo, inv, w_p, t_gen, p_chg, -1.0)
    if t_mot <= 0.0 and mo.use_loss_map and w > MIN_POWER_LIMIT_RADPS and _bus_power(mo, inv, w, 0.0, 1.0) > max(p_dis, 0.0):
        # the pack cannot even pay the spinning motor's no-load loss: the motor must take it from the wheels,
        # a small generating torque whose bus power is the pack's limit (at most zero)
        # (a 5 % and 5 W margin, as the limits are read at the step's start: the motor charges a little rather
        # than the pack being asked for what it cannot give)
        p_own = 0.95 * max(p_dis, 0.0) - LOSS_MARGIN_W
        w_own = w
        dw_per_nm = 0.0
        if w_start > 0.0 and v > 0.0 and m_eff > 0.0 and dt > 0.0:
            k = w_start / v   # the motor's rad/s per m/s of the car
            w_own = w_start + 0.5 * min(accel_prev, 0.0) * dt * k
            dw_per_nm = 0.5 * dt * k * k / m_eff   # the mean speed a generating N m takes off by braking the car
        t_own = _torque_paying_own_loss(mo, inv, w_own, t_curve, p_own) if w_own > MIN_POWER_LIMIT_RADPS else 0.0
        if t_own > 0.0 and dw_per_nm > 0.0:   # again at the speed its own braking leaves
            w_own -= dw_per_nm * t_own
            t_own = _torque_paying_own_loss(mo, inv, w_own, t_curve, p_own) if w_own > MIN_POWER_LIMIT_RADPS else 0.0
        t_mot = -t_own
        # nor may it brake so hard that its copper loss (slow, at a high torque) costs more than it generates:
        # its generating limit is the largest torque that still pays its own loss (none if no torque does)
        t_gen = _largest_torque_paying_own_loss(mo, inv, w_own, t_own, t_gen, p_own) if t_own > 0.0 else 0.0
    return t_mot, t_gen


@kernel_inline
def _torque_paying_own_loss(mo, inv, w, t_max, p_dis):
    """The smallest generating torque in [0, t_max] at which the pack gives at most ``p_dis`` [W] (>= 0) to the
    motor, that is whose own generation pays the rest of its no-load loss; where none does (near standstill,
    where torque costs more copper loss than it generates), none. The draw is convex
    in the torque (generation linear, copper loss quadratic): its least at the motor's generating_peak_torque,
    then bisection."""
    t_least = motor.generating_peak_torque(mo, w, t_max)
    if -_bus_power(mo, inv, w, t_least, -1.0) > p_dis:
        return 0.0   # no torque pays it (too slow): none, and the inverter idles off (the kernel)
    lo, hi = 0.0, t_least
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if -_bus_power(mo, inv, w, mid, -1.0) > p_dis:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-6:
            break
    return hi


@kernel_inline
def _largest_torque_paying_own_loss(mo, inv, w, t_lo, t_hi, p_dis):
    """The largest generating torque in [t_lo, t_hi] at which the pack gives at most ``p_dis`` [W] to the motor,
    where at ``t_lo`` it does (:func:`_torque_paying_own_loss`): the draw is convex in the torque, so the
    torques that keep within ``p_dis`` are one interval, beyond whose end the copper loss outgrows the
    generation. ``t_hi`` if it is within; else bisection."""
    if t_hi <= t_lo or -_bus_power(mo, inv, w, t_hi, -1.0) <= p_dis:
        return t_hi
    return _last_torque_within(mo, inv, w, t_lo, t_hi, -1.0, -1.0, p_dis)


@kernel_inline
def pedal_in_gear(ct, tr, fd, en, r_front, s, accel, gear, new_gear, w_tr_out):
    """The accelerator pedal that asks, in ``new_gear``, for the wheel force that ``accel`` asks for in
    ``gear`` under the charge-sustaining demand law (pedal^k of the engine's force in the gear plus the
    motor's, the motor's as at the last step); 1 if the new gear cannot give that force. The
    transmission's shift-back guard (transmission.keeps_upshift) asks it before an upshift."""
    if accel <= 0.0:
        return accel
    f_m = s[S_F_MOTOR_MAX]
    w_old = max(w_tr_out * transmission.ratio(tr, gear), en.idle_radps)
    w_new = max(w_tr_out * transmission.ratio(tr, new_gear), en.idle_radps)
    f_old = f_m + engine_wheel_force(tr, fd, r_front, gear, engine.max_torque(en, w_old))
    f_new = f_m + engine_wheel_force(tr, fd, r_front, new_gear, engine.max_torque(en, w_new))
    share = accel ** ct.pedal_exponent * f_old / f_new if f_new > 0.0 else 1.0
    if share >= 1.0:
        return 1.0
    return share ** (1.0 / ct.pedal_exponent)


@kernel_inline
def motor_wheel_force(rd, rr, r_rear, t_motor):
    return gearing.stage_out(rr, gearing.stage_out(rd, t_motor)) / r_rear


@kernel_inline
def motor_torque_for_force(rd, rr, r_rear, f_wheel):
    return gearing.stage_in(rd, gearing.stage_in(rr, f_wheel * r_rear))


@kernel_inline
def engine_wheel_force(tr, fd, r_front, gear, t_engine):
    return gearing.stage_out(fd, transmission.output_torque(tr, gear, t_engine)) / r_front


@kernel_inline
def engine_torque_for_force(tr, fd, r_front, gear, f_wheel):
    return transmission.input_torque(tr, gear, gearing.stage_in(fd, f_wheel * r_front))


@kernel_inline
def friction_after_regen_cut(f_friction, f_regen_asked, f_regen_got):
    """Brake blending when the rear's grip cuts regeneration (both forces negative, N): the friction
    brakes take over the braking force regeneration lost."""
    return f_friction + (f_regen_got - f_regen_asked)


@kernel_inline
def cs_battery_power(ct, soc, p_drain=0.0):
    """The pack power [W] the CS controller asks the engine to make through the road: > 0 charging (below
    the target), < 0 discharging (above it), proportional to the SOC error, plus ``p_drain``, what the pack
    gives anyway at the moment (the DC-DC's load, the spinning motor's no-load loss), within the two
    limits."""
    p = ct.k_charge * (ct.cs_target_soc - soc) + p_drain
    return min(max(p, -ct.p_discharge_max), ct.p_charge_max)


@kernel_inline
def assist_share(ct, soc):
    """Share (0-1) of the motor's propulsion allowed in CS: 1 down to ``cs_soc_floor + cs_floor_band``, fading
    linearly to 0 at the floor."""
    return min(max((soc - ct.soc_floor) / ct.floor_band, 0.0), 1.0)


@kernel_inline
def assist_fade(ct, soc):
    """Share (0-1) of the motor's assist beyond the SOC's own request allowed in CS: 1 at and above the
    target, fading linearly to 0 at ``cs_target_soc - cs_assist_band`` (1 everywhere with no band)."""
    if ct.assist_band <= 0.0:
        return 1.0
    return min(max((soc - ct.cs_target_soc + ct.assist_band) / ct.assist_band, 0.0), 1.0)


@kernel_inline
def limits(veh, soc, key, w_motor, w_motor_mean, motor_ok, derate, battery_h=0.0, v=0.0, accel_prev=0.0, m_eff=0.0,
           dt=0.0):
    """The motor's motoring and generating torque limits [N m, >= 0 but for an empty pack's motoring
    limit] that this step's requests are held within (the interface's ``motor_max_torque_nm`` and minus
    ``motor_min_torque_nm``): the torque curve at the motor's speed with the ``derate`` (thermal and
    rating), and the pack's discharge and charge power in its rating state ``battery_h`` less the
    accessories' load; at the larger of the motor's speed and ``w_motor_mean``, the speed expected over
    the step (an empty pack's own-loss torque at the lowest: :func:`motor_torque_limits`, with the car's
    speed ``v``, its last acceleration ``accel_prev``, effective mass ``m_eff`` and the step ``dt``). Both 0
    with the motor unavailable or disabled."""
    mo, inv, ba, dc = veh.motor, veh.inverter, veh.battery, veh.dcdc
    key_on = key != KEY_OFF
    p_aux = dcdc.input_power(dc, dcdc.accessory_power(dc, key_on), key_on)
    t_mot_max, t_gen_max = motor_torque_limits(mo, inv, ba, dc, soc, max(w_motor, w_motor_mean), p_aux, derate,
                                               battery_h, w_motor, v, accel_prev, m_eff, dt)
    if not motor_ok or not veh.controller.motor_enabled:
        return 0.0, 0.0
    return t_mot_max, t_gen_max


@kernel_inline
def control(veh, inp, out, s):
    """The shipped rule-based controller as an implementation of the plug-in interface (:data:`INPUTS`,
    :data:`OUTPUTS`; docs/controllers.md): this step's engine torque, motor torque and friction brake
    force from the inputs ``inp``, written into ``out``, of the vehicle ``veh`` (its packed components:
    vehicle.Vehicle). ``s``: its memory, the controller's state (:data:`N_STATE` values: the
    regeneration window, the motor's last available force; the mode and sport state the loop's
    supervisor keeps with :func:`update_mode` and :func:`update_sport` are read from ``inp``). It leaves
    ``out.engine_on`` and ``out.gear`` as they are: the engine's on/off and the gear are the mode logic's
    and the shift schedule's.

    With engine braking (``engine.engine_braking``) and the engine turned by the wheels
    (``inp.engine_dragged``), a closed throttle asks for :data:`CLOSED_THROTTLE` and the braking demand
    is reduced by the engine's braking force. The engine's available force counts the converter's torque
    ratio (``inp.converter_torque_ratio``: its torque at the turbine is that times its own; the request
    returned is the engine's own); the motor fills the share a shift cuts (``inp.shift_torque_factor``)
    in CS with ``cs_shift_torque_fill``; an engine that creeps the car through the open converter in
    gear (``inp.converting``) leaves the motor no creep of its own."""
    ct, br, mo, inv, dc = veh.controller, veh.brakes, veh.motor, veh.inverter, veh.dcdc
    tr, fd, rd, rr, en = veh.transmission, veh.front_differential, veh.reducer, veh.rear_differential, veh.engine
    r_front, r_rear = veh.wheels.front_radius_m, veh.wheels.rear_radius_m
    mode, accel, brake, v, soc = inp.mode, inp.accel_pedal, inp.brake_pedal, inp.speed_mps, inp.soc
    key, gear, w_motor = inp.key, inp.gear, inp.motor_speed_radps
    motor_ok = inp.motor_available > 0
    engine_tr, shift_factor = inp.converter_torque_ratio, inp.shift_torque_factor
    t_mot_max, t_gen_max = inp.motor_max_torque_nm, -inp.motor_min_torque_nm
    propel = (key == KEY_RUN) and (inp.shifter == SHIFT_DRIVE)
    regen_ok = update_regen(mo, s, w_motor) and motor_ok
    f_mot_max = motor_wheel_force(rd, rr, r_rear, t_mot_max)
    s[S_F_MOTOR_MAX] = f_mot_max
    f_gen_max = -motor_wheel_force(rd, rr, r_rear, -t_gen_max) if regen_ok else 0.0
    if mode == MODE_CS and ct.regen_band > 0.0:   # above the target the pack takes less, the brakes the rest
        f_gen_max *= min(max((ct.cs_target_soc + ct.regen_band - soc) / ct.regen_band, 0.0), 1.0)
    f_eng_max = 0.0
    if gear > 0:
        f_eng_max = engine_wheel_force(tr, fd, r_front, gear, engine_tr * inp.engine_max_torque_nm)

    # engine braking: the braking force of the closed-throttle, fuel-cut engine (0 without the feature)
    f_eng_brake = 0.0
    if en.engine_braking and inp.engine_dragged > 0 and gear > 0:
        f_eng_brake = -engine_wheel_force(tr, fd, r_front, gear, inp.engine_min_torque_nm)

    f_motor = 0.0
    f_engine = 0.0
    f_friction = 0.0
    f_b = inp.brake_force_demand_n
    if f_b > 0.0:
        f_b = max(f_b - f_eng_brake, 0.0)
        f_regen = min(f_b, f_gen_max * ct.regen_fraction)
        f_motor = -f_regen
        f_friction = f_b - f_regen
    elif propel:
        if ct.pedal_exponent != 1.0 and accel > 0.0:
            accel = accel ** ct.pedal_exponent
        if inp.sport > 0:
            f_motor = accel * f_mot_max
            f_engine = accel * f_eng_max
            if mode == MODE_CS:   # the pack's floor holds in sport mode too
                f_motor = min(f_motor, assist_share(ct, soc) * f_mot_max)
        elif mode == MODE_CD:
            f_motor = accel * f_mot_max
        else:
            f_dem = accel * (f_mot_max + f_eng_max)
            f_chg = 0.0
            if v > ct.v_charge_min:
                key_on = key != KEY_OFF
                p_drain = dcdc.input_power(dc, dcdc.accessory_power(dc, key_on), key_on) if dc.from_pack else 0.0
                if motor_ok:
                    p_drain += inverter.dc_power(inv, motor.electrical_power(mo, w_motor, 0.0))
                f_chg = cs_battery_power(ct, soc, p_drain) / v
            f_mot_allow = assist_share(ct, soc) * f_mot_max   # the floor guard
            if f_chg < 0.0:   # above the target: the motor may drive what the SOC asks, and assist in full
                f_mot_allow = min(f_mot_allow, max(-f_chg, 0.0) + assist_fade(ct, soc) * f_mot_max)
            else:             # below: assist fades over the band
                f_mot_allow = min(f_mot_allow, assist_fade(ct, soc) * f_mot_max)
            # the engine takes the demand and the SOC's request, but never leaves the motor more than it may give
            f_engine = min(max(f_dem + f_chg, f_dem - f_mot_allow, 0.0), f_eng_max)
            k_eng = shift_factor if ct.shift_torque_fill else 1.0   # what of the engine's force reaches the road
            f_motor = min(f_dem - k_eng * f_engine, f_mot_allow)
            if f_motor < -f_gen_max:
                f_motor = -f_gen_max
                f_engine = min(max((f_dem - f_motor) / k_eng if k_eng > 0.0 else 0.0, 0.0), f_eng_max)
    if (propel and accel <= 0.0 and not brakes.switch_on(br, brake) and v < ct.creep_speed_mps and motor_ok
            and inp.converting == 0):
        f_creep = min(ct.creep_force_n * (1.0 - v / ct.creep_speed_mps), f_mot_max)
        f_motor += f_creep * assist_share(ct, soc) if mode == MODE_CS else f_creep
    t_engine = engine_torque_for_force(tr, fd, r_front, gear, f_engine) / engine_tr if gear > 0 else 0.0
    if f_eng_brake > 0.0 and f_engine <= 0.0 and accel <= 0.0:   # closed throttle, engine not asked for work
        t_engine = CLOSED_THROTTLE
    t_motor = motor_torque_for_force(rd, rr, r_rear, f_motor)
    if t_mot_max < 0.0 and motor_ok:   # (an empty pack: the motor generates its own no-load loss)
        t_motor = min(t_motor, t_mot_max)
    out.engine_torque_nm = t_engine
    out.motor_torque_nm = t_motor
    out.friction_brake_n = f_friction


# ---- the plug-in controller's interface (phevsim.core.plugin; docs/controllers.md)
# A plug-in controller is a Python function ``control(veh, inp, out, mem)`` that numba compiles into the
# loop. Each step it reads ``inp`` (one record of the fields below) and writes ``out``; ``mem`` is a
# float64 array of MEMORY_SIZE values it keeps between steps (zero at the start). The shipped
# controller's requests of the step are among its inputs (``rule_*``): a plug-in may keep, amend or
# replace them. (name, numpy type, initial value, description [unit])
INPUTS = (
    ("time_s", np.float64, 0.0, "time at the step's start [s]"),
    ("dt_s", np.float64, 0.0, "the step [s]"),
    ("accel_pedal", np.float64, 0.0, "accelerator pedal, 0-1"),
    ("brake_pedal", np.float64, 0.0, "brake pedal, 0-1"),
    ("speed_mps", np.float64, 0.0, "the car's speed [m/s]"),
    ("soc", np.float64, 0.0, "the pack's state of charge, 0-1"),
    ("cs_target_soc", np.float64, 0.0, "the charge-sustaining target SOC of the vehicle's controller"),
    ("mode", np.int64, 0, "supervisory mode: 0 charge depleting, 1 charge sustaining"),
    ("sport", np.int64, 0, "sport mode active (1)"),
    ("key", np.int64, 0, "key position: 0 off, 1 accessory, 2 run, 3 crank"),
    ("shifter", np.int64, 0, "shifter: 1 park, 3 neutral, 4 drive"),
    ("gear", np.int64, 0, "engaged gear (0: neutral)"),
    ("engine_on", np.int64, 0, "the engine runs this step (1)"),
    ("engine_coupled", np.int64, 0, "the running engine is locked to the wheels, gear engaged (1)"),
    ("engine_dragged", np.int64, 0, "the wheels turn the engine: locked, or in a downshift's synchronisation, so "
                                    "its closed-throttle torque brakes the car (1)"),
    ("converting", np.int64, 0, "the engine drives through the open torque converter (1)"),
    ("motor_available", np.int64, 0, "the motor may be used (no fault, not shut down by temperature) (1)"),
    ("engine_speed_radps", np.float64, 0.0, "the engine's speed for this step's requests [rad/s]"),
    ("motor_speed_radps", np.float64, 0.0, "the motor's speed [rad/s]"),
    ("engine_max_torque_nm", np.float64, 0.0, "the engine's full-load torque at its speed (0 with the engine off) [N m]"),
    ("engine_min_torque_nm", np.float64, 0.0, "the closed-throttle torque at its speed (negative with engine braking; "
                                              "0 with the engine off) [N m]"),
    ("motor_max_torque_nm", np.float64, 0.0, "the motor's motoring limit now: curve, derate, pack power [N m]"),
    ("motor_min_torque_nm", np.float64, 0.0, "the motor's generating limit now (<= 0): curve, derate, pack charge power [N m]"),
    ("brake_force_demand_n", np.float64, 0.0, "the braking force the brake pedal asks for at the wheels [N]"),
    ("shift_torque_factor", np.float64, 1.0, "the share of the engine's torque a shift in progress passes, 0-1"),
    ("converter_torque_ratio", np.float64, 1.0, "the open converter's torque ratio (1 locked or without one)"),
    ("rule_engine_torque_nm", np.float64, 0.0, "the shipped controller's engine torque request [N m]"),
    ("rule_motor_torque_nm", np.float64, 0.0, "the shipped controller's motor torque request [N m]"),
    ("rule_friction_brake_n", np.float64, 0.0, "the shipped controller's friction brake force [N]"),
)
OUTPUTS = (
    ("engine_torque_nm", np.float64, 0.0, "engine torque request [N m] (the engine's path limits it)"),
    ("motor_torque_nm", np.float64, 0.0, "motor torque request [N m] (clipped to motor_min/max_torque_nm)"),
    ("friction_brake_n", np.float64, 0.0, "friction brake force at the wheels [N] (at least 0)"),
    ("engine_on", np.int64, -1, "engine on (1) or off (0) from the next step on; -1: the vehicle's mode logic"),
    ("gear", np.int64, 0, "gear to engage from the next step on; 0: the shift schedule's"),
)
MEMORY_SIZE = 64
# the plug-in's requests kept between steps, and its error (layout.state_dtype)
STATE = (
    ("engine_request", np.int64, -1, "the plug-in's engine on/off request (-1: none)"),
    ("gear_request", np.int64, 0, "the plug-in's gear request (0: none)"),
    ("error", np.int64, 0, "1 + the index in OUTPUTS of the plug-in's first non-finite output (0: none)"),
)


# the controller's books (layout.book_layout): the figures split by mode, and its state in the record
ACCOUNTS = (
    Account("cd_distance_m", "m", "statistic", "distance driven in charge depleting"),
    Account("cd_battery_out", "J", "statistic", "battery energy discharged in charge depleting (a view of the battery's books)"),
    Account("cd_battery_net", "J", "statistic", "net battery energy in charge depleting"),
    Account("cd_fuel", "J", "statistic", "fuel energy in charge depleting"),
    Account("cs_fuel", "J", "statistic", "fuel energy in charge sustaining"),
    Account("cs_distance_m", "m", "statistic", "distance driven in charge sustaining"),
    Account("cs_battery_net", "J", "statistic", "net battery energy in charge sustaining"),
    Account("regen_cut_events", "-", "statistic", "times the regeneration was cut at low speed"),
)
CHANNELS = (
    Channel("mode", "-", "int", "held", "0 charge depleting, 1 charge sustaining"),
    Channel("key", "-", "int", "held", "0 off, 1 accessory, 2 run, 3 crank"),
    Channel("regen_enabled", "-", "int", "held", "1: regenerative braking enabled"),
)
