"""The parallel through-the-road powertrain: the engine drives the front axle through the torque converter
and the automatic, the rear motor the rear axle, the road couples them (docs/spec.md §2). Its subsystem
steps, each a short inlined function with its inputs and outputs named, in the order the loop
(:func:`phevsim.core.kernel.run`) composes them:

supervisor -> gear_selection -> engine_coupling -> controller_requests -> (a plug-in controller) ->
engine_response -> engine_path -> motor_torque -> traction_and_brakes -> chassis_step -> mean_speed_powers
-> (a series hybrid's genset, :mod:`phevsim.powertrains.series`) -> electrical.

Each books its accounts and writes the time-series channels it finalises into the output row (``row >= 0``);
the physics lives in the components they call. A series hybrid runs the same steps with the engine never
driving the wheels.
"""
from ..core import accounts as ac
from ..components import alternator, battery, brakes, chassis, controller, dcdc, engine, gearing, inverter, motor
from ..components import thermal, torque_converter, traction, transmission
from ..core.jit import kernel_inline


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
    if ks.controller_engine_request >= 0:   # a plug-in's request of the last step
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
    if ks.controller_gear_request > 0 and engine_on and shifter == controller.SHIFT_DRIVE:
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
def controller_requests(veh, tr, cv, en, ks, ct_s, ci, co, t, dt, mode, sport, accel, brake, key, shifter, gear,
                        engine_on, w_e, w_m, motor_ok, derate, w_m_mean, w_tri, locked, converting, sync):
    """The supervisory controller's step through its interface (controller.INPUTS, OUTPUTS): the input
    record ``ci[0]`` filled with what the engine's path passes and the motor's limits, the shipped
    controller (controller.control, its memory the controller's state ``ct_s``) writing its requests
    into ``co[0]``. Returns (engine torque, motor torque, friction brake force, the motor's motoring and
    generating limits they are held within, the engine's full-load torque at its speed (0 off))."""
    i = ci[0]
    shifting, shift_up = ks.transmission_shifting, ks.transmission_shift_up
    t_in_gear = ks.transmission_t_in_gear_s
    # what the controller knows of the engine's path: the open converter's torque ratio at its last speed
    # ratio, the share a shift in progress passes, whether the converter creeps the car
    w_pump = ks.torque_converter_pump_radps
    cv_tr = torque_converter.torque_ratio(cv, w_pump, w_tri) if converting else 1.0
    k_shift = transmission.shift_torque_factor(tr, t_in_gear, shifting, ks.transmission_shift_cut)
    if converting and shifting and not shift_up:
        k_shift = 1.0   # (a downshift through the open converter flares the engine uncut)
    soc = ks.battery_soc
    t_mot_max, t_gen_max = controller.limits(veh, soc, key, w_m, w_m_mean, motor_ok, derate, ks.battery_rating,
                                             ks.chassis_speed_mps, ks.chassis_accel_mps2, ks.chassis_m_eff_kg, dt)
    t_max_e = engine.max_torque(en, w_e) if engine_on else 0.0
    i.time_s = t
    i.dt_s = dt
    i.accel_pedal = accel
    i.brake_pedal = brake
    i.speed_mps = ks.chassis_speed_mps
    i.soc = soc
    i.cs_target_soc = veh.controller.cs_target_soc
    i.mode = mode
    i.sport = 1 if sport else 0
    i.key = key
    i.shifter = shifter
    i.gear = gear
    i.engine_on = 1 if engine_on else 0
    i.engine_coupled = 1 if locked else 0
    i.engine_dragged = 1 if (locked or (sync and not shift_up)) else 0
    i.converting = 1 if converting else 0
    i.motor_available = 1 if motor_ok else 0
    i.engine_speed_radps = w_e
    i.motor_speed_radps = w_m
    i.engine_max_torque_nm = t_max_e
    i.engine_min_torque_nm = engine.min_torque(en, w_e) if engine_on else 0.0
    i.motor_max_torque_nm = t_mot_max
    i.motor_min_torque_nm = -t_gen_max
    i.brake_force_demand_n = brakes.demand_force(veh.brakes, brake)
    i.shift_torque_factor = k_shift
    i.converter_torque_ratio = cv_tr
    o = co[0]
    controller.control(veh, i, o, ct_s)
    return o.engine_torque_nm, o.motor_torque_nm, o.friction_brake_n, t_mot_max, t_gen_max, t_max_e


@kernel_inline
def engine_response(en, dc, al, ks, key_on, engine_on, t_e_req, w_e, t_max_e, dt):
    """The engine's torque after its air path's response to the request, the alternator's load on it and
    the accessories' power: (engine torque, alternator torque, accessories' power). ``t_max_e``: the
    engine's full-load torque at its speed ``w_e``."""
    t_e_req = engine.torque_response(en, t_e_req, ks.engine_torque_nm if engine_on else 0.0, dt)
    ks.engine_torque_nm = max(t_e_req, 0.0) if engine_on else 0.0   # the air path's torque (spark cuts act on top)
    # the alternator's load (a conventional vehicle's 12 V supply) on the running engine
    p_acc = dcdc.accessory_power(dc, key_on)
    t_alt = 0.0
    if engine_on:
        t_alt = alternator.load_torque(al, p_acc, w_e, t_max_e)
    return t_e_req, t_alt, p_acc


@kernel_inline
def motor_torque(mo, motor_ok, w_m, derate, t_m_req):
    """The motor's torque: the request within its torque curve at its speed, derated; 0 when unavailable."""
    t_m = 0.0
    if motor_ok:
        t_lim = motor.max_torque(mo, w_m) * derate
        t_m = min(max(t_m_req, -t_lim), t_lim)
    return t_m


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
        f_slip = (f_front * traction.slip_loss_share(tc, f_front, lim_f)
                  + f_rear * traction.slip_loss_share(tc, f_rear, lim_r))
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
    chassis.book_mass_change(acc, ac.A0_CHASSIS, ks.chassis_m_eff_kg, m_eff, v)
    ks.chassis_m_eff_kg = m_eff
    f_roll, f_aero, f_grade = chassis.road_load(ch, v, grade)
    f_drive = f_front + f_rear - f_slip - f_aero - f_grade
    f_par = ch.parasitic_n
    v_new, share = chassis.step(m_eff, v, f_drive, f_roll + f_par + f_bf + f_br, dt)
    v_avg = 0.5 * (v + v_new)
    ks.chassis_accel_mps2 = (v_new - v) / dt
    p_req = chassis.required_power(m_eff, v, v_new, dt, f_aero, f_grade, share * (f_roll + f_par))
    chassis.book(acc, ac.A0_CHASSIS, out, row, ac.C0_CHASSIS, m_eff, v, v_new, share, f_roll, f_aero, f_grade, f_par,
                 f_front, f_rear, p_req, dt)
    traction.book(acc, ac.A0_TRACTION, f_slip, v_avg, dt)
    brakes.book(acc, ac.A0_BRAKES, out, row, ac.C0_BRAKES, share, f_bf, f_br, v_avg, dt)
    if row >= 0:
        out[row, ac.C_GRADE] = grade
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
    if rotor_free:
        e_rot = 0.0
        if not ks.engine_rotor_free:   # the rotor's energy leaves the vehicle's effective mass (or the idling engine)
            e_rot = engine.rotor_energy(en, w_e0)
            chassis.book_exchange(acc, ac.A0_CHASSIS, -e_rot)
        engine.book_rotor(acc, ac.A0_ENGINE, (t_e_own - t_e) * w_e_a * dt, e_rot)
    elif ks.engine_rotor_free:   # lock-up (or neutral, or engine off): the rotor's energy goes back
        e_rot = engine.rotor_energy(en, w_pump_prev)
        engine.book_rotor(acc, ac.A0_ENGINE, 0.0, -e_rot)
        chassis.book_exchange(acc, ac.A0_CHASSIS, e_rot)
    ks.engine_rotor_free = rotor_free
    p_alt_in = t_alt * w_e_a
    p_fd = t_fd_out * wf_a
    p_m = t_m * w_m_a
    p_rd = t_rd_out * wr_a
    mdot = engine.fuel_rate(en, w_e_a, t_e_own + t_alt) if engine_on else 0.0
    p_fuel = mdot * en.lhv_j_per_kg
    # the engine's own work (unlocked, part of it spins up its rotor), what it passes on, and the driveline
    engine.book(en, acc, ac.A0_ENGINE, out, row, ac.C0_ENGINE, w_e_a, t_e_own, t_alt, mdot, p_fuel, dt)
    engine.book_pump_in(acc, ac.A0_ENGINE, t_e * w_e_a, dt)
    transmission.book(acc, ac.A0_TRANSMISSION, t_tri * w_tri_a, t_tr_out * w_tro_a, dt)
    motor.book_mechanical(acc, ac.A0_MOTOR, out, row, ac.C0_MOTOR, w_m_a, t_m, dt)
    gearing.book(acc, ac.A0_GEARING, p_fd, t_red_out * wr_a * rd.ratio, p_rd, dt)
    chassis.book_tractive(acc, ac.A0_CHASSIS, p_fd + p_rd, dt)
    return w_m_a, p_m, p_fuel, p_alt_in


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
    ks.battery_rating = battery.rating_step(ba, h_b, i_b, dt)
    ks.motor_rating = motor.rating_step(mo, ks.motor_rating, w_m_a, t_m, dt)
    q_rej = thermal.step(th, th_s, max(p_elec - p_m, 0.0), max(p_dc - p_elec, 0.0), key_on, dt)
    # each component books its own accounts and writes its own channels, from its group's first index
    motor.book_electrical(mo, acc, ac.A0_MOTOR, out, row, ac.C0_MOTOR, p_elec, rating_m, ks.motor_rating, dt)
    inverter.book(inv, acc, ac.A0_INVERTER, out, row, ac.C0_INVERTER, p_dc, dt)
    battery.book(ba, acc, ac.A0_BATTERY, out, row, ac.C0_BATTERY, i_b, v_b, p_b, loss_b, loss_w, stored, soc, h_b,
                 ks.battery_rating, clipped, p_dc + p_dcdc - p_gen - (p_b - loss_w), dt)
    dcdc.book(dc, acc, ac.A0_DCDC, out, row, ac.C0_DCDC, key_on, p_dcdc, p_acc, dt)
    alternator.book(al, acc, ac.A0_ALTERNATOR, p_alt_in, p_acc, dt)
    thermal.book(th, acc, ac.A0_THERMAL, out, row, ac.C0_THERMAL, th_s, q_rej, dt)
    return p_elec, p_b, i_b
