"""The compiled simulation loop. It composes the subsystem steps of the powertrain below, each a short
inlined function with its inputs and outputs named; the physics lives in the components they call.

Integration: fixed step, semi-implicit. Component limits and maps are read at the speed at the start
of the step; the chassis advances the speed; every power is then booked at the step's mean speed
``v_avg = (v + v_new) / 2``, at which the chassis work ``sum F v_avg dt`` equals the kinetic energy
change ``1/2 m_eff (v_new^2 - v^2)`` exactly, so the energy audit can close to round-off.

State kept between steps (and between the chunks of a long run) is one structured record ``ks`` whose
fields the components declare (``STATE`` in their modules; :data:`STATE_GROUPS`, :mod:`phevsim.layout`).
The subsystem steps, in the order of a step:

cycle_inputs -> fault_step -> driver.step -> supervisor -> gear_selection -> engine_coupling ->
torque_requests -> engine_path -> motor torque -> traction_and_brakes -> chassis_step ->
mean_speed_powers -> electrical -> mode_books, counters -> trace_statistics -> non-finite guard -> record.
Each writes the time-series channels it finalises into the output row (``row >= 0``).
"""
import math

import numpy as np

from . import accounts as ac
from . import layout
from .components import alternator, battery, brakes, chassis, controller, dcdc, driver, engine, gearing, generator, inverter
from .components import motor
from .components import rating, thermal, torque_converter, traction, transmission
from .interp import lookup1
from .jit import kernel, kernel_inline
from .units import MPH_TO_MPS, RPM_TO_RADPS

ERR_NONE = 0
ERR_SPEED = 1
ERR_BATTERY = 2
ERR_ENGINE = 3
ERR_MOTOR = 4
ERR_THERMAL = 5
ERR_CONTROLLER = 6   # a plug-in controller's output is not finite (ks.controller_error names it)
ERR_NAMES = {ERR_SPEED: "chassis (vehicle speed)", ERR_BATTERY: "battery (SOC/current)",
             ERR_ENGINE: "engine (fuel flow)", ERR_MOTOR: "motor (electrical power)",
             ERR_THERMAL: "thermal (temperatures)", ERR_CONTROLLER: "plug-in controller"}

# A plug-in controller (phevsim.plugin) runs in a copy of this module generated with PLUGIN = True and
# its own function bound below; here the plug-in's step is compiled out.
PLUGIN = False
# >>> plug-in controller
@kernel_inline
def _plugin_control(veh, inp, out, mem):
    return None
# <<< plug-in controller

# the loop's own state (the components declare theirs in their modules)
FAULT_STATE = (
    ("on", np.bool_, False, "the injected motor-inverter fault is active"),
    ("done", np.bool_, False, "the injected fault is over"),
    ("saw_off", np.bool_, False, "a key-off was seen while the fault was active (it clears at the next key-on)"),
)
TRACE_STATE = (
    ("in_stop", np.bool_, False, "the target is at rest (a stop of the cycle is under way)"),
    ("stop_len_s", np.float64, 0.0, "the stop's duration so far"),
    ("stop_min_mps", np.float64, 0.0, "the lowest speed in the stop"),
    ("stop_drift_mps", np.float64, 0.0, "the highest speed after the car came to rest in the stop"),
    ("rested", np.bool_, False, "the car came to rest in this stop"),
)
RECORD_STATE = (
    ("n_out", np.int64, 0, "rows of the time series written"),
)
STATE_GROUPS = (("chassis", chassis.STATE), ("battery", battery.STATE), ("motor", motor.STATE),
                ("engine", engine.STATE), ("transmission", transmission.STATE),
                ("torque_converter", torque_converter.STATE), ("controller", controller.STATE),
                ("generator", generator.STATE), ("fault", FAULT_STATE), ("trace", TRACE_STATE), ("record", RECORD_STATE))
LOOP_STATE = layout.state_dtype(STATE_GROUPS)


def initial_state(v0_mps: float, soc0: float) -> np.recarray:
    """The loop's state before the first step (one record)."""
    return layout.initial_state(STATE_GROUPS, LOOP_STATE, chassis_speed_mps=float(v0_mps), battery_soc=soc0)


MPH2 = 2.0 * MPH_TO_MPS            # trace-miss tolerance
STOP_REST_MPS = 0.1 * MPH_TO_MPS   # "at rest"


@kernel
def _book(acc, i_pos, i_neg, p, dt):
    if p >= 0.0:
        acc[i_pos] += p * dt
    else:
        acc[i_neg] += p * dt


@kernel
def _close_stop(acc, stop_len, stop_min, stop_drift):
    if stop_len >= 1.0:
        acc[ac.A_N_STOPS] += 1.0
        if stop_min > acc[ac.A_STOP_CREEP_MPS]:
            acc[ac.A_STOP_CREEP_MPS] = stop_min
        if stop_drift > acc[ac.A_STOP_DRIFT_MPS]:
            acc[ac.A_STOP_DRIFT_MPS] = stop_drift


@kernel_inline
def cycle_inputs(cyc_dt, c_speed, c_grade, n_cyc, t, lookahead_s):
    """The cycle at time t: (target speed, target speed a look-ahead later, grade, row of the cycle)."""
    vt = lookup1(0.0, cyc_dt, c_speed, t)
    vt_ahead = lookup1(0.0, cyc_dt, c_speed, t + lookahead_s)
    grade = lookup1(0.0, cyc_dt, c_grade, t)
    ic = int(t / cyc_dt + 1e-9)
    if ic > n_cyc - 1:
        ic = n_cyc - 1
    return vt, vt_ahead, grade, ic


@kernel_inline
def fault_step(ks, t, key, fault_t0, fault_t1, fault_until_key):
    """The injected motor-inverter fault: on over [t0, t1), or from t0 until the next key cycle.
    Returns whether it is on."""
    if not ks.fault_done and t >= fault_t0:
        if t >= fault_t1:
            ks.fault_on = False
            ks.fault_done = True
        else:
            ks.fault_on = True
            if fault_until_key:
                if key == controller.KEY_OFF:
                    ks.fault_saw_off = True
                elif ks.fault_saw_off:
                    ks.fault_on = False
                    ks.fault_done = True
    return ks.fault_on


@kernel_inline
def supervisor(ct, mo, th, r_r, rear_ratio, ks, ct_s, th_s, t, key, accel, fault_on, dt, out, row):
    """The controller's mode and sport state, whether the engine runs, and the motor's availability:
    (mode, sport, engine on, motor ok, derate, motor speed, its mean over the step, its rating factor)."""
    v = ks.chassis_speed_mps
    running = key == controller.KEY_RUN or key == controller.KEY_CRANK
    derate = thermal.derate(th, th_s)
    motor_ok = (not fault_on) and derate > 0.0 and ct.motor_enabled
    mode = controller.update_mode(ct, ct_s, ks.battery_soc, t, ks.chassis_distance_m)
    sport = controller.update_sport(ct, ct_s, accel, v, t, key)
    engine_on = (mode == controller.MODE_CS or sport) and running
    if PLUGIN and ks.controller_engine_request >= 0:   # a plug-in's request of the last step
        engine_on = ks.controller_engine_request > 0 and running
    w_m = v / r_r * rear_ratio
    # the motor speed expected over the step (powers are booked at its mean speed), for its power limit
    w_m_mean = (v + 0.5 * max(ks.chassis_accel_mps2, 0.0) * dt) / r_r * rear_ratio
    rating_m = motor.rating_factor(mo, w_m, ks.motor_rating)   # 1 unless the motor's rating limit is on
    derate *= rating_m
    if row >= 0:
        out[row, ac.C_MODE] = mode
        out[row, ac.C_KEY] = key
        out[row, ac.C_ENGINE_ON] = 1.0 if engine_on else 0.0
        out[row, ac.C_MOTOR_DERATE] = derate
        out[row, ac.C_MOTOR_AVAILABLE] = 1.0 if motor_ok else 0.0
    return mode, sport, engine_on, motor_ok, derate, w_m, w_m_mean, rating_m


@kernel_inline
def gear_selection(tr, cv, fd, en, ct, r_f, ks, ct_s, accel, sport, engine_on, shifter, dt, out, row):
    """The shift schedule and the shift-back guard; a gear change starts a shift (its direction, its
    torque cut). Updates the transmission's state; returns (gear, a synchronisation may go on)."""
    v = ks.chassis_speed_mps
    w_tr_out = v / r_f * fd.ratio
    gear = ks.transmission_gear
    t_in_gear = ks.transmission_t_in_gear_s
    w_pump = ks.torque_converter_pump_radps
    slip = 1.0   # engine / transmission-input speed through the unlocked converter (last step's pump speed)
    if cv.enabled and not ks.torque_converter_locked and gear > 0 and w_pump > 0.0 and w_tr_out > 0.0:
        slip = max(w_pump / (w_tr_out * transmission.ratio(tr, gear)), 1.0)
    shift_pedal = transmission.schedule_pedal(tr, accel, sport)   # sport mode: full pedal, or the pedal
    new_gear = transmission.select_gear(tr, gear, t_in_gear, engine_on and shifter == controller.SHIFT_DRIVE,
                                        v, shift_pedal, w_tr_out, slip, sport)
    if PLUGIN and ks.controller_gear_request > 0 and engine_on and shifter == controller.SHIFT_DRIVE:
        new_gear = min(ks.controller_gear_request, tr.n_gears)   # a plug-in's request of the last step
    elif new_gear > gear > 0 and not sport:   # the shift-back guard: would the new gear hold?
        p_new = controller.pedal_in_gear(ct, tr, fd, en, r_f, ct_s, accel, gear, new_gear, w_tr_out)
        if not transmission.keeps_upshift(tr, gear, new_gear, v, p_new, w_tr_out, slip, sport):
            new_gear = gear
    sync_ok = ks.transmission_sync   # a synchronisation starts at the gear change and goes on without a break
    if new_gear != gear:
        sync_ok = True
        ks.transmission_shifting = gear > 0 and new_gear > 0
        ks.transmission_shift_up = new_gear > gear
        ks.transmission_shift_cut = transmission.shift_cut(tr, shift_pedal)
        ks.transmission_shift_from = gear
        ks.transmission_t_in_gear_s = 0.0
    else:
        ks.transmission_t_in_gear_s = t_in_gear + dt
    ks.transmission_gear = new_gear
    if row >= 0:
        out[row, ac.C_GEAR] = new_gear
    return new_gear, sync_ok


@kernel_inline
def engine_coupling(tr, cv, fd, en, r_f, ks, gear, accel, brake, engine_on, sync_ok, dt, out, row):
    """How the running engine meets the driveline this step: the converter's lock-up, the launch clutch,
    a gear change's synchronisation. Returns (transmission input speed, engine speed for the requests,
    locked, converting, synchronising, the engine's speed at the step's start if synchronising, the new
    gear's coupled speed)."""
    w_tr_out = ks.chassis_speed_mps / r_f * fd.ratio
    cv_locked = ks.torque_converter_locked
    w_pump = ks.torque_converter_pump_radps
    t_in_gear = ks.transmission_t_in_gear_s
    locked = False
    converting = False   # the torque converter transmits, unlocked
    sync = False         # a locked gear change synchronises: the engine's speed goes to the new gear's
    w_sync0 = 0.0        # the engine's speed at a synchronising step's start
    w_coupled = 0.0      # the new gear's coupled engine speed (synchronising)
    w_e = 0.0
    w_tri = w_tr_out * transmission.ratio(tr, gear)
    if engine_on:
        w_e = en.idle_radps
        if gear > 0:
            if cv.enabled:
                was_locked = cv_locked
                cv_locked = torque_converter.update_lockup(cv, cv_locked, gear, w_tri, w_pump, accel,
                                                           en.idle_radps, ks.torque_converter_open_s, brake)
                if was_locked and not cv_locked:
                    ks.torque_converter_open_s = 0.0
                else:
                    ks.torque_converter_open_s += dt
                if cv_locked:
                    w_e, locked = w_tri, True
                else:
                    converting = True
                    w_e = max(w_pump, w_tri, en.idle_radps)   # last step's pump speed, for the requests
            else:
                w_e, locked = transmission.launch_clutch(tr, gear, w_tr_out, en.idle_radps, en.launch_radps,
                                                         accel)
        # the engine's speed at the step's start: the old gear's, if the rotor was coupled until now
        # (at least idle: a coupled rotor a coarse step took below idle has its clutch opened there)
        w_sync0 = w_pump if ks.engine_rotor_free else max(
            w_tr_out * transmission.ratio(tr, ks.transmission_shift_from), en.idle_radps)
        if locked and sync_ok and transmission.syncing(tr, ks.transmission_shifting, ks.transmission_shift_up,
                                                       t_in_gear, w_sync0, w_e):
            sync, locked = True, False
            w_coupled = w_e
            w_e = transmission.sync_speed(tr, t_in_gear, w_sync0, w_coupled, 0.0, dt)
    if not engine_on or gear <= 0:
        cv_locked = False
    ks.torque_converter_locked = cv_locked
    ks.transmission_sync = sync
    if row >= 0:
        out[row, ac.C_CONVERTER_LOCKED] = 1.0 if (cv.enabled and cv_locked) else 0.0
        out[row, ac.C_ENGINE_COUPLED] = 1.0 if locked else 0.0
    return w_tri, w_e, locked, converting, sync, w_sync0, w_coupled


@kernel_inline
def torque_requests(veh, tr, cv, en, dc, al, ks, ct_s, ci, co, cm, mode, accel, brake, key, shifter, gear, engine_on, motor_ok,
                    derate, w_m, w_m_mean, w_e, w_tri, locked, converting, sync, dt):
    """The supervisory controller's requests, told what the engine's path passes: (engine torque after
    its air path's response, motor torque, friction brake force, the alternator's load on the engine,
    the accessories' power)."""
    shifting, shift_up = ks.transmission_shifting, ks.transmission_shift_up
    t_in_gear = ks.transmission_t_in_gear_s
    # what the controller knows of the engine's path: the open converter's torque ratio at its last speed
    # ratio, the share a shift in progress passes, whether the converter creeps the car
    w_pump = ks.torque_converter_pump_radps
    cv_tr = torque_converter.torque_ratio(cv, w_pump, w_tri) if converting else 1.0
    k_shift = transmission.shift_torque_factor(tr, t_in_gear, shifting, ks.transmission_shift_cut)
    if converting and shifting and not shift_up:
        k_shift = 1.0   # (a downshift through the open converter flares the engine uncut)
    e_locked = locked or (sync and not shift_up)
    t_e_req, t_m_req, f_fric, t_mot_max, t_gen_max = controller.split(
        veh, ct_s, mode, accel, brake, ks.chassis_speed_mps, ks.battery_soc, key, shifter, gear, w_e, w_m, motor_ok,
        derate, w_m_mean, e_locked, ks.battery_rating, cv_tr, k_shift, converting)
    if PLUGIN:
        t_e_req, t_m_req, f_fric = plugin_requests(veh, ks, ct_s, ci, co, cm, mode, accel, brake, key, shifter,
                                                   gear, engine_on, locked, converting, motor_ok, t_mot_max,
                                                   t_gen_max, w_e, w_m, cv_tr, k_shift, t_e_req, t_m_req, f_fric, dt)
    t_e_req = engine.torque_response(en, t_e_req, ks.engine_torque_nm if engine_on else 0.0, dt)
    ks.engine_torque_nm = max(t_e_req, 0.0) if engine_on else 0.0   # the air path's torque (spark cuts act on top)
    # the alternator's load (a conventional vehicle's 12 V supply) on the running engine
    p_acc = dcdc.accessory_power(dc, key != controller.KEY_OFF)
    t_alt = 0.0
    if engine_on:
        t_alt = alternator.load_torque(al, p_acc, w_e, engine.max_torque(en, w_e))
    return t_e_req, t_m_req, f_fric, t_alt, p_acc


@kernel_inline
def plugin_requests(veh, ks, s, ci, co, cm, mode, accel, brake, key, shifter, gear, engine_on, locked,
                    converting, motor_ok, t_mot_max, t_gen_max, w_e, w_m, cv_tr, k_shift, t_e_req, t_m_req, f_fric, dt):
    """A plug-in controller's step: its inputs filled, ``control`` called, its outputs checked (a non-finite
    one stops the run: ``ks.controller_error``) and held within the limits it was given. Returns its
    (engine torque, motor torque, friction brake force); ``t_mot_max``, ``t_gen_max``: the motor's limits the
    shipped controller's requests were held within (controller.split)."""
    ct, en = veh.controller, veh.engine
    i = ci[0]
    o = co[0]
    soc = ks.battery_soc
    i.time_s = ks.controller_t_s
    i.dt_s = dt
    i.accel_pedal = accel
    i.brake_pedal = brake
    i.speed_mps = ks.chassis_speed_mps
    i.soc = soc
    i.cs_target_soc = ct.cs_target_soc
    i.mode = mode
    i.sport = 1 if s[controller.S_SPORT] > 0.0 else 0
    i.key = key
    i.shifter = shifter
    i.gear = gear
    i.engine_on = 1 if engine_on else 0
    i.engine_coupled = 1 if locked else 0
    i.converting = 1 if converting else 0
    i.motor_available = 1 if motor_ok else 0
    i.engine_speed_radps = w_e
    i.motor_speed_radps = w_m
    i.engine_max_torque_nm = engine.max_torque(en, w_e) if engine_on else 0.0
    i.engine_min_torque_nm = engine.min_torque(en, w_e) if engine_on else 0.0
    i.motor_max_torque_nm = t_mot_max
    i.motor_min_torque_nm = -t_gen_max
    i.brake_force_demand_n = brakes.demand_force(veh.brakes, brake)
    i.shift_torque_factor = k_shift
    i.converter_torque_ratio = cv_tr
    i.rule_engine_torque_nm = t_e_req
    i.rule_motor_torque_nm = t_m_req
    i.rule_friction_brake_n = f_fric
    o.engine_torque_nm = t_e_req
    o.motor_torque_nm = t_m_req
    o.friction_brake_n = f_fric
    o.engine_on = -1
    o.gear = 0
    _plugin_control(veh, i, o, cm)
    if not math.isfinite(o.engine_torque_nm):
        ks.controller_error = 1
    elif not math.isfinite(o.motor_torque_nm):
        ks.controller_error = 2
    elif not math.isfinite(o.friction_brake_n):
        ks.controller_error = 3
    if ks.controller_error > 0:
        return t_e_req, t_m_req, f_fric
    ks.controller_engine_request = o.engine_on if o.engine_on >= 0 else -1
    ks.controller_gear_request = o.gear if o.gear > 0 else 0
    return o.engine_torque_nm, min(max(o.motor_torque_nm, -t_gen_max), t_mot_max), max(o.friction_brake_n, 0.0)


@kernel_inline
def engine_path(tr, cv, en, fd, r_f, ks, gear, accel, engine_on, t_e_req, t_alt, w_e, w_tri, locked, converting, sync,
                w_sync0, w_coupled, dt):
    """The engine's torque into the driveline through the converter, a synchronising gear change or the
    slipping launch clutch. Returns (engine speed at the step's end, at its start, torque into the
    driveline, the engine's own torque, transmission input torque, the gear whose clutch passes it,
    slipping, the converter's engine request, whether it passes overrun torque, last step's pump speed)."""
    w_pump = ks.torque_converter_pump_radps
    shifting, shift_up = ks.transmission_shifting, ks.transmission_shift_up
    t_in_gear, shift_cut = ks.transmission_t_in_gear_s, ks.transmission_shift_cut
    slipping = False   # the launch clutch slips (no converter), or a gear change synchronises
    t_e = 0.0      # engine torque into the driveline (through the clutch, or into the converter's pump)
    t_e_own = 0.0  # the engine's own brake torque (sets the fuel); differs from t_e while the pump spins up
    t_tri = 0.0    # transmission input torque: the engine's through the clutch, or the converter's turbine
    w_e0 = w_e
    path_gear = gear   # the gear whose clutch passes the engine's torque (the old one in a powered downshift)
    t_cmd = 0.0        # the converter's engine request, and whether it passes overrun torque
    overrun = True
    if converting:
        # an upshift cuts the engine's torque; a downshift lets it flare, the on-coming clutch taking
        # no drag from the turbine while under power (no overrun torque)
        downshift = shifting and not shift_up and t_in_gear < tr.shift_time_s
        t_cmd = max(t_e_req, 0.0)
        if not downshift:
            t_cmd *= transmission.shift_torque_factor(tr, t_in_gear, shifting, shift_cut)
        w_e0 = max(w_pump, en.idle_radps)
        overrun = not (downshift and accel > 0.0)
        w_e, t_e_own, t_e, t_tri = torque_converter.solve(cv, en, w_tri, w_pump, t_cmd, t_alt, dt, overrun)
    elif engine_on and gear > 0:
        t_lo = 0.0
        if locked or (sync and not shift_up):   # (synchronising: at the step's mean speed, where it is booked)
            t_min = engine.min_torque(en, 0.5 * (w_sync0 + w_e) if sync else w_e)
            if t_min < 0.0:   # engine braking, fuel cut: the driveline turns the engine and the alternator
                t_lo = t_min - t_alt
        power_on = t_e_req > 0.0
        if sync:   # the rotor goes to the new gear's speed; never below the speed its torque passes to
            slipping = True
            w_e0 = w_sync0
            path_gear = transmission.sync_gear(gear, ks.transmission_shift_from, power_on, shift_up)
            if shift_up or power_on:   # (coasting down, the engine is the slower side)
                w_floor = ((ks.chassis_speed_mps + max(ks.chassis_accel_mps2, 0.0) * dt) / r_f
                           * fd.ratio * transmission.ratio(tr, path_gear))
                w_e = transmission.sync_speed(tr, t_in_gear, w_e0, w_coupled, w_floor, dt)
                w_e = transmission.slip_speed_reached(en, w_e0, w_e, t_alt, dt)
        elif not locked:   # the launch clutch slips: the engine's rotor follows the slip speed
            slipping = True
            w_e0 = max(w_pump, en.idle_radps)
            w_e = transmission.slip_speed_reached(en, w_e0, w_e, t_alt, dt)
        # the full-load limit at the speed the engine's work is booked at (the step's mean, slipping)
        t_max_e = engine.max_torque(en, 0.5 * (w_e0 + w_e) if slipping else w_e) - t_alt
        t_e = min(max(t_e_req, t_lo), max(t_max_e, t_lo))
        if t_e > 0.0:   # the shift's torque cut reduces the engine's drive, not its braking
            t_e *= transmission.shift_torque_factor(tr, t_in_gear, shifting, shift_cut)
        t_e_own = t_e
        if sync:
            t_e_own, t_e = transmission.sync_torques(en.inertia_kgm2, w_e0, w_e, t_e, t_max_e, dt,
                                                     power_on or shift_up)
        elif slipping:
            t_e_own, t_e = transmission.launch_clutch_torques(en.inertia_kgm2, w_e0, w_e, t_e, t_max_e, dt)
        t_tri = t_e
    ks.torque_converter_pump_radps = w_e if engine_on else 0.0   # the engine's speed at the step's end
    return w_e, w_e0, t_e, t_e_own, t_tri, path_gear, slipping, t_cmd, overrun, w_pump


@kernel_inline
def traction_and_brakes(ch, br, tc, tr, cv, en, fd, red, rd, r_f, r_r, ks, grade, f_fric, t_m, t_e, t_e_own, t_tri, w_e, w_e0, w_tri, path_gear,
                        converting, slipping, sync, t_cmd, t_alt, overrun, w_pump_prev, dt):
    """The axles' forces: the driveline's torques to the wheels, the friction brakes' split, and the
    tyres' limit (traction control / ABS cut the source torque of an axle at its limit). Returns
    (front and rear wheel forces, the driven tyres' slip loss [N], front and rear friction brake force,
    motor torque, engine torque into the driveline, its own, transmission input torque, engine speed,
    transmission, front differential, reducer and rear differential output torques)."""
    a_prev = ks.chassis_accel_mps2
    shift_up = ks.transmission_shift_up
    t_tr_out = transmission.output_torque(tr, path_gear, t_tri)
    t_fd_out = gearing.stage_out(fd, t_tr_out)
    t_red_out = gearing.stage_out(red, t_m)
    t_rd_out = gearing.stage_out(rd, t_red_out)
    f_front = t_fd_out / r_f
    f_rear = t_rd_out / r_r
    f_slip = 0.0   # the driven tyres' slip loss [N at the car's speed]
    share_f = br.front_share
    fz_f, fz_r = 0.0, 0.0
    if br.split_from_load or tc.enabled:   # the dynamic axle loads, once for the brakes and the tyres
        fz_f, fz_r = traction.axle_loads(tc, ch.vehicle_mass_kg, ch.gravity_mps2, grade, a_prev)
    if br.split_from_load:
        share_f = brakes.front_share(br, fz_f, fz_r)
    f_bf, f_br = brakes.wheel_forces(br, f_fric, r_f, r_r, share_f)
    if tc.enabled:
        lim_f, lim_r = traction.grip_limits(tc, fz_f, fz_r)
        k_f = traction.scale(f_front, lim_f)
        k_r = traction.scale(f_rear, lim_r)
        if k_f < 1.0 and converting and t_tri > 0.0:
            # the engine's request is cut before the converter (re-solved), so its pump follows its law
            t_tri_fit = k_f * t_tri
            w_e, t_e_own, t_e, t_tri = torque_converter.solve_within(cv, en, w_tri, w_pump_prev, t_cmd, t_alt,
                                                                     dt, overrun, t_tri_fit)
            ks.torque_converter_pump_radps = w_e
            k_f = min(t_tri_fit / t_tri, 1.0) if t_tri > 0.0 else 1.0   # < 1 only for the idling pump's drag
            t_tr_out = transmission.output_torque(tr, path_gear, t_tri)
            t_fd_out = gearing.stage_out(fd, t_tr_out)
            f_front = t_fd_out / r_f
        if k_f < 1.0:
            if converting or (sync and (shift_up or t_e < 0.0)):
                # the converter's, a coasting sync's or an upshift's clutch torque is cut; the free rotor
                # takes what the engine's own torque leaves (the converter's law is then not met within
                # this step; its books are)
                w_e = engine.rotor_speed_after(en, w_e0, t_e_own, t_e * k_f, dt)
                for _ in range(3):   # the full load at the step's new mean speed bounds the engine's own torque
                    t_cap = engine.max_torque(en, 0.5 * (w_e0 + w_e)) - t_alt
                    if t_e_own <= t_cap:
                        break
                    t_e_own = t_cap
                    w_e = engine.rotor_speed_after(en, w_e0, t_e_own, t_e * k_f, dt)
                ks.torque_converter_pump_radps = w_e
            elif slipping and t_e_own >= t_e:   # the drive is cut, not what spins the rotor up
                t_e_own -= (1.0 - k_f) * t_e
            else:
                t_e_own *= k_f
            t_e *= k_f
            t_tri *= k_f
            t_tr_out = transmission.output_torque(tr, path_gear, t_tri)
            t_fd_out = gearing.stage_out(fd, t_tr_out)
            f_front = t_fd_out / r_f
        if k_r < 1.0:
            f_rear_req = f_rear
            t_m *= k_r
            t_red_out = gearing.stage_out(red, t_m)
            t_rd_out = gearing.stage_out(rd, t_red_out)
            f_rear = t_rd_out / r_r
            if f_rear_req < 0.0:
                f_fric = controller.friction_after_regen_cut(f_fric, f_rear_req, f_rear)
                f_bf, f_br = brakes.wheel_forces(br, f_fric, r_f, r_r, share_f)
        f_bf, f_br = traction.brake_limits(f_bf, f_br, max(lim_f - max(-f_front, 0.0), 0.0),
                                           max(lim_r - max(-f_rear, 0.0), 0.0))
        # the driven tyres' slip: the car receives F / (1 + s), the tyres dissipate the rest
        s_f = traction.slip_ratio(tc, f_front, lim_f)
        s_r = traction.slip_ratio(tc, f_rear, lim_r)
        f_slip = f_front * s_f / (1.0 + s_f) + f_rear * s_r / (1.0 + s_r)
    return f_front, f_rear, f_slip, f_bf, f_br, t_m, t_e, t_e_own, t_tri, w_e, t_tr_out, t_fd_out, t_red_out, t_rd_out


@kernel_inline
def chassis_step(ch, wh, tr, en, fd, red, rd, mo, ks, acc, grade, gear, locked, f_front, f_rear, f_slip, f_bf, f_br, dt, out, row):
    """The effective mass (the rotors coupled to the wheels), the road load and the speed's step; books
    the chassis's accounts. Returns (new speed, mean speed, effective mass, the share of the resisting
    forces that acted, rolling, aerodynamic and grade forces, parasitic drag)."""
    r_f, r_r = wh.front_radius_m, wh.rear_radius_m
    v = ks.chassis_speed_mps
    j_front = wh.axle_inertia_kgm2 + gearing.stage_inertia(
        fd, transmission.output_inertia(tr, gear, en.inertia_kgm2 if locked else 0.0))
    j_rear = wh.axle_inertia_kgm2 + gearing.stage_inertia(rd, gearing.stage_inertia(red, mo.inertia_kgm2))
    m_eff = chassis.effective_mass(ch, j_front, r_f, j_rear, r_r)
    m_eff_prev = ks.chassis_m_eff_kg
    if m_eff_prev > 0.0 and m_eff != m_eff_prev:
        acc[ac.A_SHIFT_EXCHANGE] += 0.5 * (m_eff_prev - m_eff) * v * v
    elif m_eff_prev < 0.0:
        acc[ac.A_KE_START] = 0.5 * m_eff * v * v
    ks.chassis_m_eff_kg = m_eff
    f_roll, f_aero, f_grade = chassis.road_load(ch, v, grade)
    f_drive = f_front + f_rear - f_slip - f_aero - f_grade
    f_par = ch.parasitic_n
    v_new, share = chassis.step(m_eff, v, f_drive, f_roll + f_par + f_bf + f_br, dt)
    v_avg = 0.5 * (v + v_new)
    ks.chassis_accel_mps2 = (v_new - v) / dt
    acc[ac.A_AERO] += f_aero * v_avg * dt
    acc[ac.A_ROLLING] += share * f_roll * v_avg * dt
    acc[ac.A_PARASITIC] += share * f_par * v_avg * dt
    acc[ac.A_TYRE_SLIP] += f_slip * v_avg * dt
    acc[ac.A_BRAKE_FRONT] += share * f_bf * v_avg * dt
    acc[ac.A_BRAKE_REAR] += share * f_br * v_avg * dt
    _book(acc, ac.A_GRADE_POS, ac.A_GRADE_NEG, f_grade * v_avg, dt)
    acc[ac.A_KINETIC_STEPS] += 0.5 * m_eff * (v_new * v_new - v * v)
    p_req = chassis.required_power(m_eff, v, v_new, dt, f_aero, f_grade, share * (f_roll + f_par))
    _book(acc, ac.A_REQUIRED_POS, ac.A_REQUIRED_NEG, p_req, dt)
    if row >= 0:
        out[row, ac.C_GRADE] = grade
        out[row, ac.C_FRICTION_BRAKE_FORCE_N] = share * (f_bf + f_br)
        out[row, ac.C_FRONT_FORCE_N] = f_front
        out[row, ac.C_REAR_FORCE_N] = f_rear
        out[row, ac.C_EFFECTIVE_MASS_KG] = m_eff
    return v_new, v_avg, m_eff


@kernel_inline
def mean_speed_powers(en, tr, fd, red, rd, r_f, r_r, ks, acc, v_avg, path_gear, engine_on, locked, converting, slipping, w_e0, w_e,
                      w_pump_prev, t_e, t_e_own, t_alt, t_tri, t_tr_out, t_fd_out, t_m, t_red_out, t_rd_out,
                      dt, out, row):
    """Every mechanical power at the step's mean speed, the engine rotor's energy moving in and out of
    the car's effective mass, and the fuel; books the driveline's accounts. Returns (engine speed at
    the mean, motor speed at the mean, fuel rate, fuel power, alternator input power)."""
    wf_a = v_avg / r_f
    wr_a = v_avg / r_r
    w_tro_a = wf_a * fd.ratio
    w_tri_a = w_tro_a * transmission.ratio(tr, path_gear)
    rotor_free = converting or slipping   # the engine's rotor turns apart from the wheels
    w_e_a = w_tri_a if locked else (0.5 * (w_e0 + w_e) if rotor_free else w_e)
    w_m_a = wr_a * (red.ratio * rd.ratio)
    p_eng = t_e_own * w_e_a   # the engine's work; unlocked, part of it spins up its rotor
    if rotor_free:
        acc[ac.A_ENGINE_ROTOR_STEPS] += (t_e_own - t_e) * w_e_a * dt
        if not ks.engine_rotor_free:   # the rotor's energy leaves the vehicle's effective mass (or the idling engine)
            e_rot = engine.rotor_energy(en, w_e0)
            acc[ac.A_ENGINE_ROTOR_TRANSFERS] += e_rot
            acc[ac.A_SHIFT_EXCHANGE] -= e_rot
    elif ks.engine_rotor_free:   # lock-up (or neutral, or engine off): the rotor's energy goes back
        e_rot = engine.rotor_energy(en, w_pump_prev)
        acc[ac.A_ENGINE_ROTOR_TRANSFERS] -= e_rot
        acc[ac.A_SHIFT_EXCHANGE] += e_rot
    ks.engine_rotor_free = rotor_free
    p_alt_in = t_alt * w_e_a
    p_fd = t_fd_out * wf_a
    p_m = t_m * w_m_a
    p_rd = t_rd_out * wr_a
    mdot = engine.fuel_rate(en, w_e_a, t_e_own + t_alt) if engine_on else 0.0
    p_fuel = mdot * en.lhv_j_per_kg
    acc[ac.A_FUEL] += p_fuel * dt
    acc[ac.A_FUEL_KG] += mdot * dt
    _book(acc, ac.A_ENGINE_OUT_POS, ac.A_ENGINE_OUT_NEG, p_eng, dt)
    _book(acc, ac.A_PUMP_IN_POS, ac.A_PUMP_IN_NEG, t_e * w_e_a, dt)
    _book(acc, ac.A_CLUTCH_OUT_POS, ac.A_CLUTCH_OUT_NEG, t_tri * w_tri_a, dt)
    _book(acc, ac.A_TRANSMISSION_OUT_POS, ac.A_TRANSMISSION_OUT_NEG, t_tr_out * w_tro_a, dt)
    _book(acc, ac.A_FRONT_DIFF_OUT_POS, ac.A_FRONT_DIFF_OUT_NEG, p_fd, dt)
    _book(acc, ac.A_MOTOR_MECH_POS, ac.A_MOTOR_MECH_NEG, p_m, dt)
    _book(acc, ac.A_REDUCER_OUT_POS, ac.A_REDUCER_OUT_NEG, t_red_out * wr_a * rd.ratio, dt)
    _book(acc, ac.A_REAR_DIFF_OUT_POS, ac.A_REAR_DIFF_OUT_NEG, p_rd, dt)
    _book(acc, ac.A_TRACTIVE_POS, ac.A_TRACTIVE_NEG, p_fd + p_rd, dt)
    if row >= 0:
        out[row, ac.C_ENGINE_SPEED_RPM] = w_e_a / RPM_TO_RADPS
        out[row, ac.C_ENGINE_TORQUE_NM] = t_e_own + t_alt
        out[row, ac.C_ENGINE_POWER_KW] = (t_e_own + t_alt) * w_e_a * 1e-3
        out[row, ac.C_FUEL_RATE_GPS] = mdot * 1e3
        out[row, ac.C_ENGINE_EFFICIENCY] = engine.efficiency(en, (t_e_own + t_alt) * w_e_a, p_fuel)
        out[row, ac.C_MOTOR_SPEED_RPM] = w_m_a / RPM_TO_RADPS
        out[row, ac.C_MOTOR_TORQUE_NM] = t_m
        out[row, ac.C_MOTOR_MECH_POWER_KW] = p_m * 1e-3
    return w_m_a, p_m, p_fuel, p_alt_in


@kernel_inline
def genset(gn, en, mo, inv, ba, dc, ct, ks, acc, key_on, engine_on, motor_ok, w_m_a, t_m, p_acc, dt, out, row):
    """A series hybrid's engine and generator (components/generator.py): the power follower's request,
    the engine's speed toward its operating line, its torque (the generator's and its rotor's), the
    fuel; books the engine's, the rotor's and the generator's accounts and writes the engine's channels.
    Returns (the generator's power onto the bus, the fuel power)."""
    w0 = ks.generator_speed_radps
    if not engine_on:
        if w0 > 0.0:   # stopped: the rotor's energy leaves with it (as at a decoupling)
            e_rot = engine.rotor_energy(en, w0)
            acc[ac.A_ENGINE_ROTOR_TRANSFERS] -= e_rot
            acc[ac.A_SHIFT_EXCHANGE] += e_rot
        ks.generator_speed_radps = 0.0
        if row >= 0:
            out[row, ac.C_GENERATOR_POWER_KW] = 0.0
        return 0.0, 0.0
    if w0 <= 0.0:   # started: the rotor turns at idle (as the parallel car's starts)
        w0 = en.idle_radps
        e_rot = engine.rotor_energy(en, w0)
        acc[ac.A_ENGINE_ROTOR_TRANSFERS] += e_rot
        acc[ac.A_SHIFT_EXCHANGE] -= e_rot
    soc = ks.battery_soc
    p_elec = motor.electrical_power(mo, w_m_a, t_m) if motor_ok else 0.0
    p_demand = inverter.dc_power(inv, p_elec) + dcdc.input_power(dc, p_acc, key_on)
    _, p_charge = battery.power_limits(ba, soc, ks.battery_rating)
    p_take = max(min(p_demand + generator.CHARGE_MARGIN * p_charge, gn.max_power_w), 0.0)   # what the bus takes
    p_sh = generator.shaft_power(gn, generator.power_request(gn, p_demand, generator.CHARGE_MARGIN * p_charge, soc,
                                                             ct.cs_target_soc))
    p_sh_cap = generator.shaft_power(gn, p_take)
    step = gn.rate_radps2 * dt
    w1 = min(max(w0 + min(max(generator.line_speed(gn, p_sh) - w0, -step), step), en.idle_radps), en.max_radps)
    j_dt = en.inertia_kgm2 / dt
    for _ in range(3):   # the rotor's acceleration within the full load; its slowing within what the
        w_a = 0.5 * (w0 + w1)   # closed-throttle engine and the generator (as far as the bus takes it) absorb
        t_max = engine.max_torque(en, w_a)
        t_floor = engine.min_torque(en, w_a) - p_sh_cap / w_a
        t_acc = j_dt * (w1 - w0)
        if t_acc > t_max:
            w1 = w0 + max(t_max, 0.0) / j_dt
        elif t_acc < t_floor:
            w1 = w0 + min(t_floor, 0.0) / j_dt
        else:
            break
    w_a = 0.5 * (w0 + w1)
    t_acc = j_dt * (w1 - w0)
    # the generator's torque: the request, more while the rotor slows faster than the engine's friction
    # takes, within the full load
    t_gen = max(p_sh / w_a, engine.min_torque(en, w_a) - t_acc)
    t_gen = min(t_gen, max(engine.max_torque(en, w_a) - t_acc, 0.0))
    t_own = t_gen + t_acc
    p_gen_sh = t_gen * w_a
    p_gen = generator.bus_power(gn, p_gen_sh)
    mdot = engine.fuel_rate(en, w_a, t_own)
    p_fuel = mdot * en.lhv_j_per_kg
    acc[ac.A_FUEL] += p_fuel * dt
    acc[ac.A_FUEL_KG] += mdot * dt
    _book(acc, ac.A_ENGINE_OUT_POS, ac.A_ENGINE_OUT_NEG, t_own * w_a, dt)
    acc[ac.A_ENGINE_ROTOR_STEPS] += t_acc * w_a * dt
    acc[ac.A_GENERATOR_IN] += p_gen_sh * dt
    acc[ac.A_GENERATOR_OUT] += p_gen * dt
    ks.generator_speed_radps = w1
    if row >= 0:
        out[row, ac.C_ENGINE_SPEED_RPM] = w_a / RPM_TO_RADPS
        out[row, ac.C_ENGINE_TORQUE_NM] = t_own
        out[row, ac.C_ENGINE_POWER_KW] = t_own * w_a * 1e-3
        out[row, ac.C_FUEL_RATE_GPS] = mdot * 1e3
        out[row, ac.C_ENGINE_EFFICIENCY] = engine.efficiency(en, t_own * w_a, p_fuel)
        out[row, ac.C_GENERATOR_POWER_KW] = p_gen * 1e-3
    return p_gen, p_fuel


@kernel_inline
def electrical(mo, inv, ba, dc, al, th, ks, acc, th_s, key_on, motor_ok, rating_m, w_m_a, t_m, p_m, p_alt_in, p_acc, p_gen,
               dt, out, row):
    """The high-voltage bus: motor and inverter, the accessories' supply (DC/DC or alternator), a series
    hybrid's generator (``p_gen`` onto the bus), the pack (current, terminal voltage, losses, SOC), the
    ratings' states and the thermal system; books the electrical accounts. Returns (motor electrical
    power, pack terminal power, current)."""
    soc = ks.battery_soc
    h_b = ks.battery_rating
    p_elec = motor.electrical_power(mo, w_m_a, t_m) if motor_ok else 0.0   # (off: the inverter draws nothing)
    p_dc = inverter.dc_power(inv, p_elec)
    p_avail, _ = battery.power_limits(ba, soc, h_b)
    if t_m == 0.0 and p_dc > 0.0 and p_dc - p_gen > p_avail:
        p_elec = 0.0   # an empty pack cannot pay the idle motor's no-load loss: the inverter idles off
        p_dc = 0.0
    if al.enabled:
        p_acc = alternator.output_power(al, p_alt_in)   # what the alternator delivers
    p_dcdc, p_acc = dcdc.supply(dc, key_on, p_acc, p_avail, p_dc - p_gen)
    i_b, clipped = battery.current(ba, soc, p_dc + p_dcdc - p_gen, h_b)
    v_b = battery.terminal_voltage(ba, soc, i_b)
    p_b = v_b * i_b                              # at the pack's terminals
    loss_w = battery.wiring_loss_power(ba, i_b)  # the HV wiring's, between the pack and the bus
    loss_b = battery.loss_power(ba, soc, i_b)
    dsoc = battery.soc_rate(ba, i_b) * dt
    stored = battery.ocv(ba, soc) * dsoc * ba.capacity_c
    soc += dsoc
    ks.battery_soc = soc
    if ba.rating_limit and rating.peak_share(h_b) < 1.0:
        acc[ac.A_BATTERY_RATING_LIMITED_S] += dt
    ks.battery_rating = battery.rating_step(ba, h_b, i_b, dt)
    if rating_m < 1.0:
        acc[ac.A_MOTOR_RATING_LIMITED_S] += dt
    ks.motor_rating = motor.rating_step(mo, ks.motor_rating, w_m_a, t_m, dt)
    q_rej = thermal.step(th, th_s, max(p_elec - p_m, 0.0), max(p_dc - p_elec, 0.0), key_on, dt)
    _book(acc, ac.A_MOTOR_ELEC_POS, ac.A_MOTOR_ELEC_NEG, p_elec, dt)
    _book(acc, ac.A_INVERTER_DC_POS, ac.A_INVERTER_DC_NEG, p_dc, dt)
    _book(acc, ac.A_BATTERY_OUT_POS, ac.A_BATTERY_OUT_NEG, p_b, dt)
    acc[ac.A_BATTERY_LOSS] += loss_b * dt
    if i_b >= 0.0:
        acc[ac.A_BATTERY_LOSS_DISCHARGING] += loss_b * dt
    acc[ac.A_BATTERY_STORED_CHANGE] += stored
    _book(acc, ac.A_WIRING_LOSS_DISCHARGING, ac.A_WIRING_LOSS_CHARGING, loss_w if i_b >= 0.0 else -loss_w, dt)
    dcdc.book(dc, acc, ac.A0_DCDC, out, row, ac.C0_DCDC, key_on, p_dcdc, p_acc, dt)
    acc[ac.A_ALTERNATOR_IN] += p_alt_in * dt
    if al.enabled:
        acc[ac.A_ALTERNATOR_OUT] += p_acc * dt
    acc[ac.A_HEAT_REJECTED] += q_rej * dt
    if clipped:
        acc[ac.A_BATTERY_CLIPPED_S] += dt
        # the pack could not deliver what the bus drew: booked, so the audit shows it
        acc[ac.A_BATTERY_UNSERVED] += (p_dc + p_dcdc - p_gen - (p_b - loss_w)) * dt
    if row >= 0:
        out[row, ac.C_MOTOR_ELEC_POWER_KW] = p_elec * 1e-3
        out[row, ac.C_INVERTER_DC_POWER_KW] = p_dc * 1e-3
        out[row, ac.C_BATTERY_CURRENT_A] = -i_b
        out[row, ac.C_BATTERY_VOLTAGE_V] = v_b
        out[row, ac.C_BATTERY_POWER_KW] = p_b * 1e-3
        out[row, ac.C_SOC] = soc
        out[row, ac.C_MOTOR_TEMP_C] = th_s[thermal.S_MOTOR]
        out[row, ac.C_INVERTER_TEMP_C] = th_s[thermal.S_INVERTER]
        out[row, ac.C_COOLANT_TEMP_C] = th_s[thermal.S_COOLANT]
        out[row, ac.C_FEED_PUMP_DUTY] = th_s[thermal.S_FEED_DUTY]
        out[row, ac.C_SCAVENGE_PUMP_DUTY] = th_s[thermal.S_SCAV_DUTY]
        out[row, ac.C_INVERTER_PUMP_DUTY] = th_s[thermal.S_INV_DUTY]
        out[row, ac.C_FAN_STATE] = th_s[thermal.S_FAN]
        out[row, ac.C_MOTOR_OVERLOAD] = ks.motor_rating
        out[row, ac.C_BATTERY_OVERLOAD] = ks.battery_rating
    return p_elec, p_b, i_b


@kernel_inline
def mode_books(acc, mode, engine_on, fault_on, accel, brake, v_avg, p_b, p_fuel, dt):
    """The charge-depleting and charge-sustaining shares of distance, pack energy and fuel, and the
    counters of the run (engine-on time, fault time, steps with both pedals pressed)."""
    if engine_on:
        acc[ac.A_ENGINE_ON_S] += dt
    if fault_on:
        acc[ac.A_MOTOR_OFF_FAULT_S] += dt
    if accel > 0.0 and brake > 0.0:
        acc[ac.A_PEDAL_OVERLAP_STEPS] += 1.0
    if mode == controller.MODE_CD:
        acc[ac.A_CD_DISTANCE_M] += v_avg * dt
        acc[ac.A_CD_BATTERY_NET] += p_b * dt
        if p_b > 0.0:
            acc[ac.A_CD_BATTERY_OUT] += p_b * dt
        acc[ac.A_CD_FUEL] += p_fuel * dt
    else:
        acc[ac.A_CS_DISTANCE_M] += v_avg * dt
        acc[ac.A_CS_BATTERY_NET] += p_b * dt
        acc[ac.A_CS_FUEL] += p_fuel * dt


@kernel_inline
def trace_statistics(ks, acc, mode, v, vt, vt_ahead, dt):
    """The trace against the target at the start of the step: driving time, time outside the 2 mph
    band, the mean absolute error by mode, and the stops (their creep and drift)."""
    if vt > 0.0:
        acc[ac.A_DRIVING_TIME_S] += dt
        err = abs(v - vt)
        if err > MPH2:
            acc[ac.A_MISS_TIME_S] += dt
        if mode == controller.MODE_CD:
            acc[ac.A_ABS_ERR_CD] += err * dt
            acc[ac.A_TIME_CD] += dt
        else:
            acc[ac.A_ABS_ERR_CS] += err * dt
            acc[ac.A_TIME_CS] += dt
        if ks.trace_in_stop:
            _close_stop(acc, ks.trace_stop_len_s, ks.trace_stop_min_mps, ks.trace_stop_drift_mps)
            ks.trace_in_stop = False
    else:
        if not ks.trace_in_stop:
            ks.trace_in_stop = True
            ks.trace_stop_len_s = 0.0
            ks.trace_stop_min_mps = v
            ks.trace_stop_drift_mps = 0.0
            ks.trace_rested = False
        ks.trace_stop_len_s += dt
        ks.trace_stop_min_mps = min(ks.trace_stop_min_mps, v)
        if v < STOP_REST_MPS:
            ks.trace_rested = True
        elif ks.trace_rested and vt_ahead <= 0.0:
            ks.trace_stop_drift_mps = max(ks.trace_stop_drift_mps, v)


@kernel_inline
def non_finite(ks, i_b, p_fuel, p_elec, th_s):
    """The component whose state went non-finite this step (ERR_NONE if none)."""
    if not math.isfinite(ks.chassis_speed_mps):
        return ERR_SPEED
    if not (math.isfinite(ks.battery_soc) and math.isfinite(i_b)):
        return ERR_BATTERY
    if not math.isfinite(p_fuel):
        return ERR_ENGINE
    if not math.isfinite(p_elec):
        return ERR_MOTOR
    if not math.isfinite(th_s[thermal.S_MOTOR] + th_s[thermal.S_INVERTER] + th_s[thermal.S_COOLANT]):
        return ERR_THERMAL
    return ERR_NONE


@kernel
def run(veh, cyc_dt, c_speed, c_grade, c_key, c_shift, c_hold, dt, k_start, k_end, out_every,
        fault_t0, fault_t1, fault_until_key, out, acc, ks_arr, dr_s, ct_s, th_s, ci, co, cm):
    """Simulate steps k_start..k_end-1 of dt, continuing from the loop state ``ks_arr[0]``; ``ci``,
    ``co``, ``cm``: a plug-in controller's input and output records and its memory.
    Returns (error code, time of the error)."""
    ks = ks_arr[0]
    # the components, taken out of the vehicle once (inside the loop each would cost reference counting)
    ch, wh, br, en, tr, cv = veh.chassis, veh.wheels, veh.brakes, veh.engine, veh.transmission, veh.torque_converter
    fd, mo, inv, red, rd = veh.front_differential, veh.motor, veh.inverter, veh.reducer, veh.rear_differential
    ba, dc, al, th, dr, ct, tc = veh.battery, veh.dcdc, veh.alternator, veh.thermal, veh.driver, veh.controller, veh.traction
    gn = veh.generator
    series = gn.enabled   # a series hybrid: the engine drives the generator, never the wheels
    r_f, r_r = wh.front_radius_m, wh.rear_radius_m
    rear_ratio = red.ratio * rd.ratio
    for k in range(k_start, k_end):
        t = k * dt
        row = ks.record_n_out if ((k + 1) % out_every == 0 and ks.record_n_out < out.shape[0]) else -1
        vt, vt_ahead, grade, ic = cycle_inputs(cyc_dt, c_speed, c_grade, c_key.shape[0], t, dr.lookahead_s)
        key, shifter = c_key[ic], c_shift[ic]
        key_on = key != controller.KEY_OFF   # accessory, run or crank
        fault_on = fault_step(ks, t, key, fault_t0, fault_t1, fault_until_key)
        if PLUGIN:
            ks.controller_t_s = t
        v = ks.chassis_speed_mps
        accel, brake = driver.step(dr, dr_s, vt, vt_ahead, v, dt, c_hold[ic] > 0)
        mode, sport, engine_on, motor_ok, derate, w_m, w_m_mean, rating_m = supervisor(
            ct, mo, th, r_r, rear_ratio, ks, ct_s, th_s, t, key, accel, fault_on, dt, out, row)
        drives = engine_on and not series   # the engine drives the front axle
        gear, sync_ok = gear_selection(tr, cv, fd, en, ct, r_f, ks, ct_s, accel, sport, drives, shifter, dt,
                                       out, row)
        w_tri, w_e, locked, converting, sync, w_sync0, w_coupled = engine_coupling(
            tr, cv, fd, en, r_f, ks, gear, accel, brake, drives, sync_ok, dt, out, row)
        t_e_req, t_m_req, f_fric, t_alt, p_acc = torque_requests(
            veh, tr, cv, en, dc, al, ks, ct_s, ci, co, cm, controller.MODE_CD if series else mode, accel, brake, key,
            shifter, gear, drives, motor_ok, derate, w_m, w_m_mean, w_e, w_tri, locked, converting, sync, dt)
        if PLUGIN and ks.controller_error > 0:
            return ERR_CONTROLLER, t
        w_e, w_e0, t_e, t_e_own, t_tri, path_gear, slipping, t_cmd, overrun, w_pump_prev = engine_path(
            tr, cv, en, fd, r_f, ks, gear, accel, drives, t_e_req, t_alt, w_e, w_tri, locked, converting, sync, w_sync0,
            w_coupled, dt)
        t_m = 0.0
        if motor_ok:
            t_lim = motor.max_torque(mo, w_m) * derate
            t_m = min(max(t_m_req, -t_lim), t_lim)
        (f_front, f_rear, f_slip, f_bf, f_br, t_m, t_e, t_e_own, t_tri, w_e, t_tr_out, t_fd_out, t_red_out,
         t_rd_out) = traction_and_brakes(ch, br, tc, tr, cv, en, fd, red, rd, r_f, r_r, ks, grade, f_fric, t_m, t_e, t_e_own, t_tri, w_e, w_e0, w_tri,
                                         path_gear, converting, slipping, sync, t_cmd, t_alt, overrun,
                                         w_pump_prev, dt)
        v_new, v_avg, m_eff = chassis_step(ch, wh, tr, en, fd, red, rd, mo, ks, acc, grade, gear, locked, f_front, f_rear, f_slip, f_bf, f_br,
                                           dt, out, row)
        w_m_a, p_m, p_fuel, p_alt_in = mean_speed_powers(
            en, tr, fd, red, rd, r_f, r_r, ks, acc, v_avg, path_gear, drives, locked, converting, slipping, w_e0, w_e, w_pump_prev,
            t_e, t_e_own, t_alt, t_tri, t_tr_out, t_fd_out, t_m, t_red_out, t_rd_out, dt, out, row)
        p_gen = 0.0
        if series:
            p_gen, p_fuel = genset(gn, en, mo, inv, ba, dc, ct, ks, acc, key_on, engine_on, motor_ok, w_m_a,
                                   t_m, p_acc, dt, out, row)
        p_elec, p_b, i_b = electrical(mo, inv, ba, dc, al, th, ks, acc, th_s, key_on, motor_ok, rating_m, w_m_a,
                                      t_m, p_m, p_alt_in, p_acc, p_gen, dt, out, row)
        mode_books(acc, mode, engine_on, fault_on, accel, brake, v_avg, p_b, p_fuel, dt)
        trace_statistics(ks, acc, mode, v, vt, vt_ahead, dt)
        ks.chassis_distance_m += v_avg * dt
        ks.chassis_speed_mps = v_new
        err_code = non_finite(ks, i_b, p_fuel, p_elec, th_s)
        if err_code != ERR_NONE:   # stop with the time and the component
            return err_code, t
        if row >= 0:
            out[row, ac.C_TIME_S] = t + dt
            out[row, ac.C_TARGET_SPEED_MPS] = lookup1(0.0, cyc_dt, c_speed, t + dt)
            out[row, ac.C_SPEED_MPS] = v_new
            out[row, ac.C_DISTANCE_M] = ks.chassis_distance_m
            out[row, ac.C_ACCEL_PEDAL] = accel
            out[row, ac.C_BRAKE_PEDAL] = brake
            out[row, ac.C_REGEN_ENABLED] = ct_s[controller.S_REGEN]
            out[row, ac.C_SPORT_MODE] = ct_s[controller.S_SPORT]
            ks.record_n_out += 1
    return ERR_NONE, 0.0


@kernel
def finish(acc, ks_arr):
    """Close the statistics at the end of the run."""
    ks = ks_arr[0]
    if ks.trace_in_stop:
        _close_stop(acc, ks.trace_stop_len_s, ks.trace_stop_min_mps, ks.trace_stop_drift_mps)
    acc[ac.A_DISTANCE_M] = ks.chassis_distance_m
    v = ks.chassis_speed_mps
    acc[ac.A_KE_END] = 0.5 * ks.chassis_m_eff_kg * v * v if ks.chassis_m_eff_kg > 0.0 else 0.0
