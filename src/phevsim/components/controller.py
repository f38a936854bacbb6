"""Supervisory controller (SPEC §8): operating mode, torque split, braking blend, creep.

* Charge depleting (CD): electric only, engine off, transmission in neutral.
* Charge sustaining (CS), latched once SOC falls to ``cs_switch_soc``: the engine runs (idles at
  stops), drives the front axle through the automatic and charges the pack toward ``cs_target_soc``
  through the road (engine pushes more, the rear motor regenerates the difference); the motor assists
  when the driver asks for more than the engine gives and regenerates when braking.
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
from pydantic import Field

from ..jit import kernel_inline
from ..schema import Section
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
N_STATE = 8

# the cycle's key and shifter codes (SPEC §9; a cycle file is checked against these in phevsim.cycles)
KEY_OFF = 0
KEY_ACC = 1
KEY_RUN = 2
KEY_CRANK = 3
SHIFT_PARK = 1
SHIFT_NEUTRAL = 3
SHIFT_DRIVE = 4
MIN_POWER_LIMIT_RADPS = 1.0   # the motor's power limit is evaluated at least at this speed
CLOSED_THROTTLE = -1e9   # engine torque request: as low as the engine goes (the kernel clips it to its minimum)


class ControllerConfig(Section):
    mode: str = Field("auto", pattern="^(auto|cd|cs)$", description="auto: CD until cs_switch_soc, then CS")
    cs_switch_soc: float = Field(0.20, ge=0, le=1)
    cs_target_soc: float = Field(0.385, ge=0, le=1)
    cs_charge_power_per_soc_w: float = Field(300000.0, ge=0, description="charge power per unit SOC deficit")
    cs_max_charge_power_kw: float = Field(20.0, ge=0)
    cs_min_charge_speed_mps: float = Field(3.0, ge=0)
    pedal_exponent: float = Field(1.46, ge=0.5, le=3.0, description="torque demand = accelerator^k x available (progressive pedal map; tuned)")
    regen_torque_fraction: float = Field(1.0, ge=0, le=1, description="share of the motor curve used to regenerate when braking")
    creep_force_n: float = Field(500.0, ge=0)
    creep_speed_mps: float = Field(1.5, gt=0)
    sport_mode: bool = Field(False, description="start in sport mode (else enabled by the pedal pulse)")
    sport_pulse_enable: bool = Field(True, description="a short accelerator pulse from rest enables sport mode")
    sport_pulse_max_s: float = Field(1.5, gt=0, description="the pulse: pressed at most this long")
    sport_pulse_max_speed_mps: float = Field(1.5, gt=0, description="the pulse: vehicle stays below this speed")
    motor_enabled: bool = Field(True, description="false: engine-only variant (motor never used)")


class Controller(NamedTuple):
    mode: int            # -1 auto, 0 CD, 1 CS
    cs_switch_soc: float
    cs_target_soc: float
    k_charge: float
    p_charge_max: float
    v_charge_min: float
    pedal_exponent: float
    regen_fraction: float
    creep_force_n: float
    creep_speed_mps: float
    sport_mode: bool
    pulse_enable: bool
    pulse_max_s: float
    pulse_max_v: float
    motor_enabled: bool


def pack(cfg: ControllerConfig) -> Controller:
    mode = {"auto": -1, "cd": MODE_CD, "cs": MODE_CS}[cfg.mode]
    return Controller(mode, cfg.cs_switch_soc, cfg.cs_target_soc, cfg.cs_charge_power_per_soc_w,
                      cfg.cs_max_charge_power_kw * 1e3, cfg.cs_min_charge_speed_mps, cfg.pedal_exponent, cfg.regen_torque_fraction,
                      cfg.creep_force_n,
                      cfg.creep_speed_mps, cfg.sport_mode, cfg.sport_pulse_enable, cfg.sport_pulse_max_s,
                      cfg.sport_pulse_max_speed_mps, cfg.motor_enabled)


def initial_state(ctrl: Controller, soc0: float):
    s = np.zeros(N_STATE)
    if ctrl.mode >= 0:
        s[S_MODE] = ctrl.mode
    else:
        s[S_MODE] = MODE_CS if soc0 <= ctrl.cs_switch_soc else MODE_CD
    s[S_SWITCH_TIME] = -1.0
    s[S_SWITCH_DIST] = -1.0
    s[S_REGEN] = 0.0
    s[S_SPORT] = 1.0 if ctrl.sport_mode else 0.0
    s[S_PULSE_T0] = -1.0
    return s


@kernel_inline
def update_sport(ct, s, accel, v, t, key):
    """Sport mode: enabled by an accelerator pulse from standstill (pressed at most pulse_max_s while
    the vehicle stays below pulse_max_v), latched until the key is switched off."""
    if key == KEY_OFF:
        s[S_SPORT] = 1.0 if ct.sport_mode else 0.0
        s[S_PULSE_T0] = -1.0
        return s[S_SPORT] > 0.0
    if ct.pulse_enable and s[S_SPORT] == 0.0:
        if s[S_PULSE_T0] < 0.0:
            if accel > 0.0 and v < 0.05:
                s[S_PULSE_T0] = t
                s[S_PULSE_VMAX] = v
        else:
            s[S_PULSE_VMAX] = max(s[S_PULSE_VMAX], v)
            if s[S_PULSE_VMAX] > ct.pulse_max_v or t - s[S_PULSE_T0] > ct.pulse_max_s:
                if accel <= 0.0 and v < 0.05:
                    s[S_PULSE_T0] = -1.0
            elif accel <= 0.0:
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
def _torque_within_power(mo, inv, w, t_max, p_max, sign):
    """The largest torque in [0, t_max] whose bus power stays within p_max [W]: a few proportional steps
    (exact where the power is proportional to torque), then bisection on [0, t] if they have not
    reached the limit (a map whose efficiency changes steeply with torque, e.g. near zero torque)."""
    t = t_max
    for _ in range(3):
        p = _bus_power(mo, inv, w, t, sign)
        if p <= p_max or p <= 0.0:
            return t
        t *= p_max / p
    if _bus_power(mo, inv, w, t, sign) <= p_max:
        return t
    lo, hi = 0.0, t
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if _bus_power(mo, inv, w, mid, sign) <= p_max:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-6:
            break
    return lo


@kernel_inline
def motor_torque_limits(mo, inv, ba, dc, soc, w, p_aux_w, derate, battery_h=0.0):
    """(max motoring torque, max generating torque) [N m, >= 0] within the torque curve, the derate
    (thermal and rating) and the battery's discharge/charge power (less the DC-DC load) in its rating
    state ``battery_h``."""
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
    return t_mot, t_gen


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
def split(ct, br, mo, inv, ba, dc, en, tr, fd, rd, rr, r_front, r_rear, s, mode, accel, brake, v, soc,
          key, shifter, gear, w_engine, w_motor, motor_ok, derate, w_motor_mean=-1.0, engine_locked=False,
          battery_h=0.0):
    """Torque requests for this step: (engine torque, motor torque, friction brake force [N]).
    ``w_motor_mean``: the motor speed expected over the step (for its battery-power limit; default: w_motor).
    ``engine_locked``: the running engine is coupled to the wheels (gear engaged, clutch locked); with
    engine braking (``engine.engine_braking``) a closed throttle then asks for :data:`CLOSED_THROTTLE`
    and the braking demand is reduced by the engine's braking force. ``battery_h``: the pack's rating
    state (battery.rating_step)."""
    propel = (key == KEY_RUN) and (shifter == SHIFT_DRIVE)
    key_on = key != KEY_OFF
    p_aux = dcdc.input_power(dc, dcdc.accessory_power(dc, key_on))
    regen_ok = update_regen(mo, s, w_motor) and motor_ok
    t_mot_max, t_gen_max = motor_torque_limits(mo, inv, ba, dc, soc, max(w_motor, w_motor_mean), p_aux, derate,
                                               battery_h)
    if not motor_ok or not ct.motor_enabled:
        t_mot_max = 0.0
        t_gen_max = 0.0
    f_mot_max = motor_wheel_force(rd, rr, r_rear, t_mot_max)
    s[S_F_MOTOR_MAX] = f_mot_max
    f_gen_max = -motor_wheel_force(rd, rr, r_rear, -t_gen_max) if regen_ok else 0.0
    f_eng_max = 0.0
    if gear > 0:
        f_eng_max = engine_wheel_force(tr, fd, r_front, gear, engine.max_torque(en, w_engine))

    # engine braking: the braking force of the closed-throttle, fuel-cut engine (0 without the feature)
    f_eng_brake = 0.0
    if en.engine_braking and engine_locked and gear > 0:
        f_eng_brake = -engine_wheel_force(tr, fd, r_front, gear, engine.min_torque(en, w_engine))

    f_motor = 0.0
    f_engine = 0.0
    f_friction = 0.0
    f_b = brakes.demand_force(br, brake)
    if f_b > 0.0:
        f_b = max(f_b - f_eng_brake, 0.0)
        f_regen = min(f_b, f_gen_max * ct.regen_fraction)
        f_motor = -f_regen
        f_friction = f_b - f_regen
    elif propel:
        if ct.pedal_exponent != 1.0 and accel > 0.0:
            accel = accel ** ct.pedal_exponent
        sport = s[S_SPORT] > 0.0
        if sport:
            f_motor = accel * f_mot_max
            f_engine = accel * f_eng_max
        elif mode == MODE_CD:
            f_motor = accel * f_mot_max
        else:
            f_dem = accel * (f_mot_max + f_eng_max)
            f_chg = 0.0
            if v > ct.v_charge_min and soc < ct.cs_target_soc:
                p_chg = min(ct.k_charge * (ct.cs_target_soc - soc), ct.p_charge_max)
                f_chg = p_chg / v
            f_engine = min(f_dem + f_chg, f_eng_max)
            f_motor = f_dem - f_engine
            if f_motor < -f_gen_max:
                f_motor = -f_gen_max
                f_engine = min(max(f_dem - f_motor, 0.0), f_eng_max)
    if propel and accel <= 0.0 and not brakes.switch_on(br, brake) and v < ct.creep_speed_mps and motor_ok:
        f_motor += min(ct.creep_force_n * (1.0 - v / ct.creep_speed_mps), f_mot_max)
    t_engine = engine_torque_for_force(tr, fd, r_front, gear, f_engine) if gear > 0 else 0.0
    if f_eng_brake > 0.0 and f_engine <= 0.0 and accel <= 0.0:   # closed throttle, engine not asked for work
        t_engine = CLOSED_THROTTLE
    t_motor = motor_torque_for_force(rd, rr, r_rear, f_motor)
    return t_engine, t_motor, f_friction
