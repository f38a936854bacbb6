"""The compiled simulation loop. It composes the subsystem steps of a powertrain (:mod:`phevsim.powertrains`:
the through-the-road hybrid's, and a series hybrid's genset), each a short inlined function with its inputs
and outputs named, between the loop's own steps here (the cycle's inputs, the injected fault, the driver, a
plug-in controller, the mode books, the trace statistics, the non-finite guard and the record); the physics
lives in the components they call.

Integration: fixed step, semi-implicit. Component limits and maps are read at the speed at the start
of the step; the chassis advances the speed; every power is then booked at the step's mean speed
``v_avg = (v + v_new) / 2``, at which the chassis work ``sum F v_avg dt`` equals the kinetic energy
change ``1/2 m_eff (v_new^2 - v^2)`` exactly, so the energy audit can close to round-off.

State kept between steps (and between the chunks of a long run) is one structured record ``ks`` whose
fields the components declare (``STATE`` in their modules; :data:`STATE_GROUPS`, :mod:`phevsim.core.layout`).
The steps, in the order of a step (``pt.`` the through-the-road powertrain's):

cycle_inputs -> fault_step -> driver.step -> pt.supervisor -> pt.gear_selection -> pt.engine_coupling ->
pt.controller_requests -> plugin_requests (with a plug-in) -> pt.engine_response -> pt.engine_path ->
pt.motor_torque -> pt.traction_and_brakes -> pt.chassis_step -> pt.mean_speed_powers -> series.genset (a
series hybrid) -> pt.electrical -> mode_books, counters -> trace_statistics -> non-finite guard -> record.
Each writes the time-series channels it finalises into the output row (``row >= 0``).
"""
import math

import numpy as np

from . import accounts as ac
from . import layout
from ..components import battery, brakes, chassis, controller, driver, engine, generator, motor, thermal
from ..components import torque_converter, transmission
from .interp import lookup1
from .jit import kernel, kernel_inline
from ..powertrains import series as sh
from ..powertrains import through_the_road as pt
from ..units import MPH_TO_MPS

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

# A plug-in controller (phevsim.core.plugin) runs in a copy of this module generated with PLUGIN = True and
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
def plugin_requests(veh, ks, ci, co, cm, t_mot_max, t_gen_max, t_e_req, t_m_req, f_fric):
    """A plug-in controller's step: its inputs (filled by the powertrain's controller step, which ran the
    shipped controller) given the shipped controller's requests, ``control`` called, its outputs checked
    (a non-finite one stops the run: ``ks.controller_error``) and held within the limits it was given.
    Returns its (engine torque, motor torque, friction brake force); ``t_mot_max``, ``t_gen_max``: the
    motor's limits the shipped controller's requests were held within (controller.limits)."""
    i = ci[0]
    o = co[0]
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
    ``co``: the controller interface's input and output records (the shipped controller's every step, and
    a plug-in's), ``cm``: a plug-in's memory.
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
        v = ks.chassis_speed_mps
        accel, brake = driver.step(dr, dr_s, vt, vt_ahead, v, dt, c_hold[ic] > 0)
        mode, sport, engine_on, motor_ok, derate, w_m, w_m_mean, rating_m = pt.supervisor(
            ct, mo, th, r_r, rear_ratio, ks, ct_s, th_s, t, key, accel, fault_on, dt, out, row)
        drives = engine_on and not series   # the engine drives the front axle
        gear, sync_ok = pt.gear_selection(tr, cv, fd, en, ct, r_f, ks, ct_s, accel, sport, drives, shifter, dt,
                                          out, row)
        w_tri, w_e, locked, converting, sync, w_sync0, w_coupled = pt.engine_coupling(
            tr, cv, fd, en, r_f, ks, gear, accel, brake, drives, sync_ok, dt, out, row)
        mode_c = controller.MODE_CD if series else mode   # (a series car's controller depletes; its genset sustains)
        t_e_req, t_m_req, f_fric, t_mot_max, t_gen_max, t_max_e = pt.controller_requests(
            veh, tr, cv, en, ks, ct_s, ci, co, t, dt, mode_c, sport, accel, brake, key, shifter, gear, drives, w_e, w_m,
            motor_ok, derate, w_m_mean, w_tri, locked, converting, sync)
        if PLUGIN:
            t_e_req, t_m_req, f_fric = plugin_requests(veh, ks, ci, co, cm, t_mot_max, t_gen_max, t_e_req, t_m_req,
                                                       f_fric)
        t_e_req, t_alt, p_acc = pt.engine_response(en, dc, al, ks, key_on, drives, t_e_req, w_e, t_max_e, dt)
        if PLUGIN and ks.controller_error > 0:
            return ERR_CONTROLLER, t
        w_e, w_e0, t_e, t_e_own, t_tri, path_gear, slipping, t_cmd, overrun, w_pump_prev = pt.engine_path(
            tr, cv, en, fd, r_f, ks, gear, accel, drives, t_e_req, t_alt, w_e, w_tri, locked, converting, sync, w_sync0,
            w_coupled, dt)
        t_m = pt.motor_torque(mo, motor_ok, w_m, derate, t_m_req)
        (f_front, f_rear, f_slip, f_bf, f_br, t_m, t_e, t_e_own, t_tri, w_e, t_tr_out, t_fd_out, t_red_out,
         t_rd_out) = pt.traction_and_brakes(ch, br, tc, tr, cv, en, fd, red, rd, r_f, r_r, ks, grade, f_fric, t_m, t_e,
                                            t_e_own, t_tri, w_e, w_e0, w_tri, path_gear, converting, slipping, sync,
                                            t_cmd, t_alt, overrun, w_pump_prev, dt)
        v_new, v_avg, m_eff = pt.chassis_step(ch, wh, tr, en, fd, red, rd, mo, ks, acc, grade, gear, locked, f_front,
                                              f_rear, f_slip, f_bf, f_br, dt, out, row)
        w_m_a, p_m, p_fuel, p_alt_in = pt.mean_speed_powers(
            en, tr, fd, red, rd, r_f, r_r, ks, acc, v_avg, path_gear, drives, locked, converting, slipping, w_e0, w_e,
            w_pump_prev, t_e, t_e_own, t_alt, t_tri, t_tr_out, t_fd_out, t_m, t_red_out, t_rd_out, dt, out, row)
        p_gen = 0.0
        if series:
            p_gen, p_fuel = sh.genset(gn, en, mo, inv, ba, dc, ct, ks, acc, key_on, engine_on, motor_ok, w_m_a,
                                      t_m, p_acc, dt, out, row)
        p_elec, p_b, i_b = pt.electrical(mo, inv, ba, dc, al, th, ks, acc, th_s, key_on, motor_ok, rating_m, w_m_a,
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
