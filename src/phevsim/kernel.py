"""The compiled simulation loop. It composes the component step functions; it holds no physics of
its own, only the order of the calls, the speeds at which energy is accounted and the records.

Integration: fixed step, semi-implicit. Component limits and maps are read at the speed at the start
of the step; the chassis advances the speed; every power is then booked at the step's mean speed
``v_avg = (v + v_new) / 2``, at which the chassis work ``sum F v_avg dt`` equals the kinetic energy
change ``1/2 m_eff (v_new^2 - v^2)`` exactly, so the energy audit can close to round-off.
"""
import math

from . import accounts as ac
from .components import alternator, battery, brakes, chassis, controller, dcdc, driver, engine, gearing, inverter
from .components import motor
from .components import rating, thermal, torque_converter, traction, transmission
from .interp import lookup1
from .jit import kernel
from .units import MPH_TO_MPS, RPM_TO_RADPS

ERR_NONE = 0
ERR_SPEED = 1
ERR_BATTERY = 2
ERR_ENGINE = 3
ERR_MOTOR = 4
ERR_THERMAL = 5
ERR_NAMES = {ERR_SPEED: "chassis (vehicle speed)", ERR_BATTERY: "battery (SOC/current)",
             ERR_ENGINE: "engine (fuel flow)", ERR_MOTOR: "motor (electrical power)",
             ERR_THERMAL: "thermal (temperatures)"}

# loop state kept between chunks (so a long run can report progress)
KS_V = 0
KS_SOC = 1
KS_X = 2
KS_GEAR = 3
KS_T_IN_GEAR = 4
KS_SHIFTING = 5
KS_M_EFF_PREV = 6
KS_IN_STOP = 7
KS_STOP_LEN = 8
KS_STOP_MIN = 9
KS_STOP_DRIFT = 10
KS_RESTED = 11
KS_FAULT_ON = 12
KS_FAULT_DONE = 13
KS_FAULT_SAW_OFF = 14
KS_A_PREV = 15
KS_N_OUT = 16
KS_CV_LOCKED = 17   # torque converter: lock-up clutch closed
KS_CV_PUMP = 18     # torque converter: pump (engine) speed of the last step [rad/s]
KS_CV_OPEN_S = 19   # torque converter: time since the lock-up clutch last opened [s]
KS_CV_CONVERTING = 20   # the engine's rotor turned apart from the wheels in the last step (converter or clutch slip)
KS_SHIFT_UP = 21    # the last gear change was an upshift
KS_MOTOR_RATING = 22     # motor's peak/continuous rating state (rating.py)
KS_BATTERY_RATING = 23   # battery's discharge rating state
KS_SHIFT_CUT = 24   # the engine torque cut of the shift in progress (transmission.shift_cut)
KS_SHIFT_FROM = 25  # the gear before the last gear change
KS_SYNC = 26        # the last step was a step of a gear change's synchronisation
KS_ENGINE_TORQUE = 27   # the engine's air-path torque of the last step (its torque response)
N_KS = 28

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


@kernel
def run(veh, cyc_dt, c_speed, c_grade, c_key, c_shift, c_hold, dt, k_start, k_end, out_every,
        fault_t0, fault_t1, fault_until_key, out, acc, ks, dr_s, ct_s, th_s):
    """Simulate steps k_start..k_end-1 of dt, continuing from the loop state ``ks``.
    Returns (error code, time of the error)."""
    ch = veh.chassis
    wh = veh.wheels
    br = veh.brakes
    en = veh.engine
    tr = veh.transmission
    cv = veh.torque_converter
    fd = veh.front_differential
    mo = veh.motor
    inv = veh.inverter
    red = veh.reducer
    rd = veh.rear_differential
    ba = veh.battery
    dc = veh.dcdc
    al = veh.alternator
    th = veh.thermal
    dr = veh.driver
    ct = veh.controller
    tc = veh.traction
    r_f = wh.front_radius_m
    r_r = wh.rear_radius_m
    n_cyc = c_key.shape[0]
    rear_ratio = red.ratio * rd.ratio

    v = ks[KS_V]
    soc = ks[KS_SOC]
    x = ks[KS_X]
    gear = int(ks[KS_GEAR])
    t_in_gear = ks[KS_T_IN_GEAR]
    shifting = ks[KS_SHIFTING] > 0.0
    shift_up = ks[KS_SHIFT_UP] > 0.0
    shift_cut = ks[KS_SHIFT_CUT]
    shift_from = int(ks[KS_SHIFT_FROM])
    sync = ks[KS_SYNC] > 0.0
    m_eff_prev = ks[KS_M_EFF_PREV]
    in_stop = ks[KS_IN_STOP] > 0.0
    stop_len = ks[KS_STOP_LEN]
    stop_min = ks[KS_STOP_MIN]
    stop_drift = ks[KS_STOP_DRIFT]
    rested = ks[KS_RESTED] > 0.0
    fault_on = ks[KS_FAULT_ON] > 0.0
    fault_done = ks[KS_FAULT_DONE] > 0.0
    fault_saw_off = ks[KS_FAULT_SAW_OFF] > 0.0
    a_prev = ks[KS_A_PREV]
    n_out = int(ks[KS_N_OUT])
    cv_locked = ks[KS_CV_LOCKED] > 0.0
    w_pump = ks[KS_CV_PUMP]
    cv_open_s = ks[KS_CV_OPEN_S]
    conv_prev = ks[KS_CV_CONVERTING] > 0.0
    h_m = ks[KS_MOTOR_RATING]
    h_b = ks[KS_BATTERY_RATING]
    t_e_last = ks[KS_ENGINE_TORQUE]
    err_code = ERR_NONE
    err_t = 0.0

    for k in range(k_start, k_end):
        t = k * dt
        # ---- cycle
        vt = lookup1(0.0, cyc_dt, c_speed, t)
        vt_ahead = lookup1(0.0, cyc_dt, c_speed, t + dr.lookahead_s)
        grade = lookup1(0.0, cyc_dt, c_grade, t)
        ic = int(t / cyc_dt + 1e-9)
        if ic > n_cyc - 1:
            ic = n_cyc - 1
        key = c_key[ic]
        shifter = c_shift[ic]
        key_on = key != controller.KEY_OFF
        running = key == controller.KEY_RUN or key == controller.KEY_CRANK

        # ---- fault injection (motor inverter fault until the next key cycle, or over an interval)
        if not fault_done and t >= fault_t0:
            if t >= fault_t1:
                fault_on = False
                fault_done = True
            else:
                fault_on = True
                if fault_until_key:
                    if key == controller.KEY_OFF:
                        fault_saw_off = True
                    elif fault_saw_off:
                        fault_on = False
                        fault_done = True
        derate = thermal.derate(th, th_s)
        motor_ok = (not fault_on) and derate > 0.0 and ct.motor_enabled

        # ---- driver
        accel, brake = driver.step(dr, dr_s, vt, vt_ahead, v, dt, c_hold[ic] > 0)

        # ---- supervisory mode and transmission
        mode = controller.update_mode(ct, ct_s, soc, t, x)
        sport = controller.update_sport(ct, ct_s, accel, v, t, key)
        engine_on = (mode == controller.MODE_CS or sport) and running
        w_tr_out = v / r_f * fd.ratio
        w_m = v / r_r * rear_ratio
        # the motor speed expected over the step (powers are booked at its mean speed), for its power limit
        w_m_mean = (v + 0.5 * max(a_prev, 0.0) * dt) / r_r * rear_ratio
        rating_m = motor.rating_factor(mo, w_m, h_m)   # 1 unless the motor's rating limit is on
        derate *= rating_m
        slip = 1.0   # engine / transmission-input speed through the unlocked converter (last step's pump speed)
        if cv.enabled and not cv_locked and gear > 0 and w_pump > 0.0 and w_tr_out > 0.0:
            slip = max(w_pump / (w_tr_out * transmission.ratio(tr, gear)), 1.0)
        shift_pedal = transmission.schedule_pedal(tr, accel, sport)   # sport mode: full pedal, or the pedal
        new_gear = transmission.select_gear(tr, gear, t_in_gear, engine_on and shifter == controller.SHIFT_DRIVE,
                                            v, shift_pedal, w_tr_out, slip, sport)
        if new_gear > gear > 0 and not sport:   # the shift-back guard: would the new gear hold?
            p_new = controller.pedal_in_gear(ct, tr, fd, en, r_f, ct_s, accel, gear, new_gear, w_tr_out)
            if not transmission.keeps_upshift(tr, gear, new_gear, v, p_new, w_tr_out, slip, sport):
                new_gear = gear
        sync_ok = sync   # a synchronisation starts at the gear change and goes on without a break
        if new_gear != gear:
            sync_ok = True
            shifting = gear > 0 and new_gear > 0
            shift_up = new_gear > gear
            shift_cut = transmission.shift_cut(tr, shift_pedal)
            shift_from = gear
            t_in_gear = 0.0
        else:
            t_in_gear += dt
        gear = new_gear
        locked = False
        converting = False   # the torque converter transmits, unlocked
        slipping = False     # the launch clutch slips (no converter), or a gear change synchronises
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
                                                               en.idle_radps, cv_open_s, brake)
                    cv_open_s = 0.0 if was_locked and not cv_locked else cv_open_s + dt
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
            w_sync0 = w_pump if conv_prev else max(w_tr_out * transmission.ratio(tr, shift_from), en.idle_radps)
            if locked and sync_ok and transmission.syncing(tr, shifting, shift_up, t_in_gear, w_sync0, w_e):
                sync, locked = True, False
                w_coupled = w_e
                w_e = transmission.sync_speed(tr, t_in_gear, w_sync0, w_coupled, 0.0, dt)
        if not engine_on or gear <= 0:
            cv_locked = False

        # ---- torque requests and limits
        # what the controller knows of the engine's path: the open converter's torque ratio at its last speed
        # ratio, the share a shift in progress passes, whether the converter creeps the car
        cv_tr = torque_converter.torque_ratio(cv, w_pump, w_tri) if converting else 1.0
        k_shift = transmission.shift_torque_factor(tr, t_in_gear, shifting, shift_cut)
        if converting and shifting and not shift_up:
            k_shift = 1.0   # (a downshift through the open converter flares the engine uncut)
        e_locked = locked or (sync and not shift_up)
        t_e_req, t_m_req, f_fric = controller.split(veh, ct_s, mode, accel, brake, v, soc, key, shifter, gear, w_e,
                                                    w_m, motor_ok, derate, w_m_mean, e_locked, h_b, cv_tr, k_shift,
                                                    converting)
        t_e_req = engine.torque_response(en, t_e_req, t_e_last if engine_on else 0.0, dt)
        t_e_last = max(t_e_req, 0.0) if engine_on else 0.0   # the air path's torque (spark cuts act on top)
        # the alternator's load (a conventional vehicle's 12 V supply) on the running engine
        p_acc = dcdc.accessory_power(dc, key_on)
        t_alt = 0.0
        if engine_on:
            t_alt = alternator.load_torque(al, p_acc, w_e, engine.max_torque(en, w_e))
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
                path_gear = transmission.sync_gear(gear, shift_from, power_on, shift_up)
                if shift_up or power_on:   # (coasting down, the engine is the slower side)
                    w_floor = (v + max(a_prev, 0.0) * dt) / r_f * fd.ratio * transmission.ratio(tr, path_gear)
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
        w_pump_prev = w_pump
        w_pump = w_e if engine_on else 0.0   # the engine's speed at the step's end (idle in neutral)
        t_m = 0.0
        if motor_ok:
            t_lim = motor.max_torque(mo, w_m) * derate
            t_m = min(max(t_m_req, -t_lim), t_lim)
        t_tr_out = transmission.output_torque(tr, path_gear, t_tri)
        t_fd_out = gearing.stage_out(fd, t_tr_out)
        t_red_out = gearing.stage_out(red, t_m)
        t_rd_out = gearing.stage_out(rd, t_red_out)
        f_front = t_fd_out / r_f
        f_rear = t_rd_out / r_r
        f_slip = 0.0   # the driven tyres' slip loss [N at the car's speed]
        share_f = br.front_share
        if br.split_from_load:
            fz_f, fz_r = traction.axle_loads(tc, ch.vehicle_mass_kg, ch.gravity_mps2, grade, a_prev)
            share_f = brakes.front_share(br, fz_f, fz_r)
        f_bf, f_br = brakes.wheel_forces(br, f_fric, r_f, r_r, share_f)
        if tc.enabled:
            # traction control / ABS: the source torque of an axle at its limit is reduced to it
            lim_f, lim_r = traction.axle_limits(tc, ch.vehicle_mass_kg, ch.gravity_mps2, grade, a_prev)
            k_f = traction.scale(f_front, lim_f)
            k_r = traction.scale(f_rear, lim_r)
            if k_f < 1.0 and converting and t_tri > 0.0:
                # the engine's request is cut before the converter (re-solved), so its pump follows its law
                t_tri_fit = k_f * t_tri
                w_e, t_e_own, t_e, t_tri = torque_converter.solve_within(cv, en, w_tri, w_pump_prev, t_cmd, t_alt,
                                                                         dt, overrun, t_tri_fit)
                w_pump = w_e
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
                    w_pump = w_e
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

        # ---- chassis
        j_front = wh.axle_inertia_kgm2 + gearing.stage_inertia(
            fd, transmission.output_inertia(tr, gear, en.inertia_kgm2 if locked else 0.0))
        j_rear = wh.axle_inertia_kgm2 + gearing.stage_inertia(rd, gearing.stage_inertia(red, mo.inertia_kgm2))
        m_eff = chassis.effective_mass(ch, j_front, r_f, j_rear, r_r)
        if m_eff_prev > 0.0 and m_eff != m_eff_prev:
            acc[ac.A_SHIFT_EXCHANGE] += 0.5 * (m_eff_prev - m_eff) * v * v
        elif m_eff_prev < 0.0:
            acc[ac.A_KE_START] = 0.5 * m_eff * v * v
        m_eff_prev = m_eff
        f_roll, f_aero, f_grade = chassis.road_load(ch, v, grade)
        f_drive = f_front + f_rear - f_slip - f_aero - f_grade
        f_par = ch.parasitic_n
        v_new, share = chassis.step(m_eff, v, f_drive, f_roll + f_par + f_bf + f_br, dt)
        v_avg = 0.5 * (v + v_new)
        a_prev = (v_new - v) / dt

        # ---- powers at the step's mean speed
        wf_a = v_avg / r_f
        wr_a = v_avg / r_r
        w_tro_a = wf_a * fd.ratio
        w_tri_a = w_tro_a * transmission.ratio(tr, path_gear)
        rotor_free = converting or slipping   # the engine's rotor turns apart from the wheels
        w_e_a = w_tri_a if locked else (0.5 * (w_e0 + w_e) if rotor_free else w_e)
        w_m_a = wr_a * rear_ratio
        p_eng = t_e_own * w_e_a   # the engine's work; unlocked, part of it spins up its rotor
        if rotor_free:
            acc[ac.A_ENGINE_ROTOR_STEPS] += (t_e_own - t_e) * w_e_a * dt
            if not conv_prev:   # the rotor's energy leaves the vehicle's effective mass (or the idling engine)
                e_rot = engine.rotor_energy(en, w_e0)
                acc[ac.A_ENGINE_ROTOR_TRANSFERS] += e_rot
                acc[ac.A_SHIFT_EXCHANGE] -= e_rot
        elif conv_prev:   # lock-up (or neutral, or engine off): the rotor's energy goes back
            e_rot = engine.rotor_energy(en, w_pump_prev)
            acc[ac.A_ENGINE_ROTOR_TRANSFERS] -= e_rot
            acc[ac.A_SHIFT_EXCHANGE] += e_rot
        conv_prev = rotor_free
        p_alt_in = t_alt * w_e_a
        p_clutch = t_tri * w_tri_a
        p_tr = t_tr_out * w_tro_a
        p_fd = t_fd_out * wf_a
        p_m = t_m * w_m_a
        p_red = t_red_out * wr_a * rd.ratio
        p_rd = t_rd_out * wr_a
        mdot = engine.fuel_rate(en, w_e_a, t_e_own + t_alt) if engine_on else 0.0
        p_fuel = mdot * en.lhv_j_per_kg
        p_elec = motor.electrical_power(mo, w_m_a, t_m) if motor_ok else 0.0   # (off: the inverter draws nothing)
        p_dc = inverter.dc_power(inv, p_elec)
        p_avail, _ = battery.power_limits(ba, soc, h_b)
        if t_m == 0.0 and p_dc > 0.0 and p_dc > p_avail:
            p_elec = 0.0   # an empty pack cannot pay the idle motor's no-load loss: the inverter idles off
            p_dc = 0.0
        if al.enabled:
            p_acc = alternator.output_power(al, p_alt_in)   # what the alternator delivers
        p_dcdc = dcdc.input_power(dc, p_acc)
        if dc.from_pack and p_dc + p_dcdc > p_avail:
            p_dcdc, p_acc = dcdc.brownout(dc, p_dcdc, p_avail, p_dc)
        i_b, clipped = battery.current(ba, soc, p_dc + p_dcdc, h_b)
        v_b = battery.terminal_voltage(ba, soc, i_b)
        p_b = v_b * i_b                              # at the pack's terminals
        loss_w = battery.wiring_loss_power(ba, i_b)  # the HV wiring's, between the pack and the bus
        loss_b = battery.loss_power(ba, soc, i_b)
        dsoc = battery.soc_rate(ba, i_b) * dt
        stored = battery.ocv(ba, soc) * dsoc * ba.capacity_c
        soc += dsoc
        if ba.rating_limit and rating.peak_share(h_b) < 1.0:
            acc[ac.A_BATTERY_RATING_LIMITED_S] += dt
        h_b = battery.rating_step(ba, h_b, i_b, dt)
        if rating_m < 1.0:
            acc[ac.A_MOTOR_RATING_LIMITED_S] += dt
        h_m = motor.rating_step(mo, h_m, w_m_a, t_m, dt)
        q_rej = thermal.step(th, th_s, max(p_elec - p_m, 0.0), max(p_dc - p_elec, 0.0), key_on, dt)

        # ---- energy accounts
        acc[ac.A_FUEL] += p_fuel * dt
        acc[ac.A_FUEL_KG] += mdot * dt
        _book(acc, ac.A_ENGINE_OUT_POS, ac.A_ENGINE_OUT_NEG, p_eng, dt)
        _book(acc, ac.A_PUMP_IN_POS, ac.A_PUMP_IN_NEG, t_e * w_e_a, dt)
        _book(acc, ac.A_CLUTCH_OUT_POS, ac.A_CLUTCH_OUT_NEG, p_clutch, dt)
        _book(acc, ac.A_TRANSMISSION_OUT_POS, ac.A_TRANSMISSION_OUT_NEG, p_tr, dt)
        _book(acc, ac.A_FRONT_DIFF_OUT_POS, ac.A_FRONT_DIFF_OUT_NEG, p_fd, dt)
        _book(acc, ac.A_MOTOR_MECH_POS, ac.A_MOTOR_MECH_NEG, p_m, dt)
        _book(acc, ac.A_MOTOR_ELEC_POS, ac.A_MOTOR_ELEC_NEG, p_elec, dt)
        _book(acc, ac.A_INVERTER_DC_POS, ac.A_INVERTER_DC_NEG, p_dc, dt)
        _book(acc, ac.A_REDUCER_OUT_POS, ac.A_REDUCER_OUT_NEG, p_red, dt)
        _book(acc, ac.A_REAR_DIFF_OUT_POS, ac.A_REAR_DIFF_OUT_NEG, p_rd, dt)
        _book(acc, ac.A_BATTERY_OUT_POS, ac.A_BATTERY_OUT_NEG, p_b, dt)
        acc[ac.A_BATTERY_LOSS] += loss_b * dt
        if i_b >= 0.0:
            acc[ac.A_BATTERY_LOSS_DISCHARGING] += loss_b * dt
        acc[ac.A_BATTERY_STORED_CHANGE] += stored
        _book(acc, ac.A_WIRING_LOSS_DISCHARGING, ac.A_WIRING_LOSS_CHARGING, loss_w if i_b >= 0.0 else -loss_w, dt)
        acc[ac.A_DCDC_IN] += p_dcdc * dt
        acc[ac.A_ACCESSORIES] += p_acc * dt
        acc[ac.A_ALTERNATOR_IN] += p_alt_in * dt
        if al.enabled:
            acc[ac.A_ALTERNATOR_OUT] += p_acc * dt
        acc[ac.A_HEAT_REJECTED] += q_rej * dt
        acc[ac.A_AERO] += f_aero * v_avg * dt
        acc[ac.A_ROLLING] += share * f_roll * v_avg * dt
        acc[ac.A_PARASITIC] += share * f_par * v_avg * dt
        acc[ac.A_TYRE_SLIP] += f_slip * v_avg * dt
        acc[ac.A_BRAKE_FRONT] += share * f_bf * v_avg * dt
        acc[ac.A_BRAKE_REAR] += share * f_br * v_avg * dt
        _book(acc, ac.A_GRADE_POS, ac.A_GRADE_NEG, f_grade * v_avg, dt)
        acc[ac.A_KINETIC_STEPS] += 0.5 * m_eff * (v_new * v_new - v * v)
        _book(acc, ac.A_TRACTIVE_POS, ac.A_TRACTIVE_NEG, p_fd + p_rd, dt)
        p_req = chassis.required_power(m_eff, v, v_new, dt, f_aero, f_grade, share * (f_roll + f_par))
        _book(acc, ac.A_REQUIRED_POS, ac.A_REQUIRED_NEG, p_req, dt)
        if clipped:
            acc[ac.A_BATTERY_CLIPPED_S] += dt
            # the pack could not deliver what the bus drew: booked, so the audit shows it
            acc[ac.A_BATTERY_UNSERVED] += (p_dc + p_dcdc - (p_b - loss_w)) * dt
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

        # ---- trace statistics (against the target at the start of the step)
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
            if in_stop:
                _close_stop(acc, stop_len, stop_min, stop_drift)
                in_stop = False
        else:
            if not in_stop:
                in_stop = True
                stop_len = 0.0
                stop_min = v
                stop_drift = 0.0
                rested = False
            stop_len += dt
            stop_min = min(stop_min, v)
            if v < STOP_REST_MPS:
                rested = True
            elif rested and vt_ahead <= 0.0:
                stop_drift = max(stop_drift, v)

        x += v_avg * dt
        v = v_new

        # ---- non-finite guard: stop with the time and the component
        if not math.isfinite(v):
            err_code = ERR_SPEED
        elif not (math.isfinite(soc) and math.isfinite(i_b)):
            err_code = ERR_BATTERY
        elif not math.isfinite(p_fuel):
            err_code = ERR_ENGINE
        elif not math.isfinite(p_elec):
            err_code = ERR_MOTOR
        elif not math.isfinite(th_s[thermal.S_MOTOR] + th_s[thermal.S_INVERTER] + th_s[thermal.S_COOLANT]):
            err_code = ERR_THERMAL
        if err_code != ERR_NONE:
            err_t = t
            break

        # ---- record
        if (k + 1) % out_every == 0 and n_out < out.shape[0]:
            o = out[n_out]
            o[ac.C_TIME_S] = t + dt
            o[ac.C_TARGET_SPEED_MPS] = lookup1(0.0, cyc_dt, c_speed, t + dt)
            o[ac.C_SPEED_MPS] = v
            o[ac.C_DISTANCE_M] = x
            o[ac.C_GRADE] = grade
            o[ac.C_ACCEL_PEDAL] = accel
            o[ac.C_BRAKE_PEDAL] = brake
            o[ac.C_MODE] = mode
            o[ac.C_KEY] = key
            o[ac.C_GEAR] = gear
            o[ac.C_ENGINE_ON] = 1.0 if engine_on else 0.0
            o[ac.C_ENGINE_SPEED_RPM] = w_e_a / RPM_TO_RADPS
            o[ac.C_ENGINE_TORQUE_NM] = t_e_own + t_alt
            o[ac.C_ENGINE_POWER_KW] = (t_e_own + t_alt) * w_e_a * 1e-3
            o[ac.C_FUEL_RATE_GPS] = mdot * 1e3
            o[ac.C_ENGINE_EFFICIENCY] = engine.efficiency(en, (t_e_own + t_alt) * w_e_a, p_fuel)
            o[ac.C_MOTOR_SPEED_RPM] = w_m_a / RPM_TO_RADPS
            o[ac.C_MOTOR_TORQUE_NM] = t_m
            o[ac.C_MOTOR_MECH_POWER_KW] = p_m * 1e-3
            o[ac.C_MOTOR_ELEC_POWER_KW] = p_elec * 1e-3
            o[ac.C_INVERTER_DC_POWER_KW] = p_dc * 1e-3
            o[ac.C_BATTERY_CURRENT_A] = -i_b
            o[ac.C_BATTERY_VOLTAGE_V] = v_b
            o[ac.C_BATTERY_POWER_KW] = p_b * 1e-3
            o[ac.C_SOC] = soc
            o[ac.C_FRICTION_BRAKE_FORCE_N] = share * (f_bf + f_br)
            o[ac.C_REGEN_ENABLED] = ct_s[controller.S_REGEN]
            o[ac.C_FRONT_FORCE_N] = f_front
            o[ac.C_REAR_FORCE_N] = f_rear
            o[ac.C_EFFECTIVE_MASS_KG] = m_eff
            o[ac.C_ACCESSORY_POWER_KW] = p_acc * 1e-3
            o[ac.C_MOTOR_TEMP_C] = th_s[thermal.S_MOTOR]
            o[ac.C_INVERTER_TEMP_C] = th_s[thermal.S_INVERTER]
            o[ac.C_COOLANT_TEMP_C] = th_s[thermal.S_COOLANT]
            o[ac.C_FEED_PUMP_DUTY] = th_s[thermal.S_FEED_DUTY]
            o[ac.C_SCAVENGE_PUMP_DUTY] = th_s[thermal.S_SCAV_DUTY]
            o[ac.C_INVERTER_PUMP_DUTY] = th_s[thermal.S_INV_DUTY]
            o[ac.C_FAN_STATE] = th_s[thermal.S_FAN]
            o[ac.C_MOTOR_DERATE] = derate
            o[ac.C_MOTOR_AVAILABLE] = 1.0 if motor_ok else 0.0
            o[ac.C_SPORT_MODE] = ct_s[controller.S_SPORT]
            o[ac.C_CONVERTER_LOCKED] = 1.0 if (cv.enabled and cv_locked) else 0.0
            o[ac.C_MOTOR_OVERLOAD] = h_m
            o[ac.C_BATTERY_OVERLOAD] = h_b
            o[ac.C_ENGINE_COUPLED] = 1.0 if locked else 0.0
            n_out += 1

    ks[KS_V] = v
    ks[KS_SOC] = soc
    ks[KS_X] = x
    ks[KS_GEAR] = gear
    ks[KS_T_IN_GEAR] = t_in_gear
    ks[KS_SHIFTING] = 1.0 if shifting else 0.0
    ks[KS_SHIFT_UP] = 1.0 if shift_up else 0.0
    ks[KS_SHIFT_CUT] = shift_cut
    ks[KS_SHIFT_FROM] = shift_from
    ks[KS_SYNC] = 1.0 if sync else 0.0
    ks[KS_M_EFF_PREV] = m_eff_prev
    ks[KS_IN_STOP] = 1.0 if in_stop else 0.0
    ks[KS_STOP_LEN] = stop_len
    ks[KS_STOP_MIN] = stop_min
    ks[KS_STOP_DRIFT] = stop_drift
    ks[KS_RESTED] = 1.0 if rested else 0.0
    ks[KS_FAULT_ON] = 1.0 if fault_on else 0.0
    ks[KS_FAULT_DONE] = 1.0 if fault_done else 0.0
    ks[KS_FAULT_SAW_OFF] = 1.0 if fault_saw_off else 0.0
    ks[KS_A_PREV] = a_prev
    ks[KS_N_OUT] = n_out
    ks[KS_CV_LOCKED] = 1.0 if cv_locked else 0.0
    ks[KS_CV_PUMP] = w_pump
    ks[KS_CV_OPEN_S] = cv_open_s
    ks[KS_CV_CONVERTING] = 1.0 if conv_prev else 0.0
    ks[KS_MOTOR_RATING] = h_m
    ks[KS_BATTERY_RATING] = h_b
    ks[KS_ENGINE_TORQUE] = t_e_last
    return err_code, err_t


@kernel
def finish(acc, ks):
    """Close the statistics at the end of the run."""
    if ks[KS_IN_STOP] > 0.0:
        _close_stop(acc, ks[KS_STOP_LEN], ks[KS_STOP_MIN], ks[KS_STOP_DRIFT])
    acc[ac.A_DISTANCE_M] = ks[KS_X]
    v = ks[KS_V]
    acc[ac.A_KE_END] = 0.5 * ks[KS_M_EFF_PREV] * v * v if ks[KS_M_EFF_PREV] > 0.0 else 0.0
