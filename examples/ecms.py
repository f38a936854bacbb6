"""An equivalent-consumption minimisation strategy (ECMS): a plug-in supervisory controller.

    phevsim run --controller examples/ecms.py --cycle udds --set controller.mode=cs --soc0 0.385

Each step the driver's demand at the wheels (the force the shipped controller's requests give) is
shared between the engine and the rear motor. While the engine is locked to the wheels in charge
sustaining, the share is the one of least equivalent fuel power among a set of candidate motor
torques within the limits the loop gives:

    P_eq = P_fuel(engine speed, engine torque) + s * P_bus(motor speed, motor torque)

where P_bus is the inverter's DC power (negative when the motor charges the pack) and s the
equivalence factor: the fuel power a watt taken from the pack costs when it is put back later. s is
corrected by the distance of the SOC from the charge-sustaining target, so the pack is kept there:
s = S0 * (1 + K_SOC * (target - SOC)). Elsewhere (charge depleting, the open converter, a shift in
progress, braking) the motor gives what the demand leaves to it and the brakes are the shipped
controller's. The interface (what ``inp`` holds and ``out`` takes) is docs/controllers.md.

S0 and K_SOC are this example's assumptions (S0 about 1 / (mean engine efficiency x the pack's
round trip), K_SOC so that one SOC point moves s by a tenth); they are not calibrated.
"""
from phevsim.components import controller, engine, inverter, motor

S0 = 2.5            # equivalence factor at the target SOC [W of fuel per W from the pack]
K_SOC = 10.0        # its correction per unit of SOC below the target
N_CANDIDATES = 25   # motor torques tried between the generating and the motoring limit


def wheel_force_demand(veh, inp):
    """The driver's demand at the wheels [N]: the force of the shipped controller's requests."""
    f = controller.motor_wheel_force(veh.rear_differential, veh.reducer, veh.wheels.rear_radius_m,
                                     inp.rule_motor_torque_nm)
    if inp.gear > 0 and inp.engine_on == 1:
        f += controller.engine_wheel_force(veh.transmission, veh.front_differential, veh.wheels.front_radius_m,
                                           inp.gear, inp.rule_engine_torque_nm * inp.converter_torque_ratio)
    return f


def motor_torque_for(veh, inp, f_wheel):
    """The motor torque [N m] that gives f_wheel at the rear wheels, within the loop's limits."""
    t = controller.motor_torque_for_force(veh.rear_differential, veh.reducer, veh.wheels.rear_radius_m, f_wheel)
    if t > inp.motor_max_torque_nm:
        t = inp.motor_max_torque_nm
    if t < inp.motor_min_torque_nm:
        t = inp.motor_min_torque_nm
    return t


def equivalent_power(veh, inp, s, t_engine, t_motor):
    """P_fuel + s * P_bus [W] of one candidate split."""
    p_fuel = engine.fuel_rate(veh.engine, inp.engine_speed_radps, t_engine) * veh.engine.lhv_j_per_kg
    p_bus = inverter.dc_power(veh.inverter, motor.electrical_power(veh.motor, inp.motor_speed_radps, t_motor))
    return p_fuel + s * p_bus


def control(veh, inp, out, mem):
    f_dem = wheel_force_demand(veh, inp)
    braking = inp.brake_pedal > 0.0 or inp.rule_friction_brake_n > 0.0
    if braking or inp.motor_available == 0:
        return   # the shipped controller's requests stand (out holds them)
    optimise = (inp.mode == 1 and inp.engine_coupled == 1 and inp.gear > 0 and f_dem > 0.0
                and inp.shift_torque_factor >= 1.0)
    if not optimise:
        # the engine's request stands; the motor gives what the demand leaves to it
        f_engine = 0.0
        if inp.gear > 0 and inp.engine_on == 1:
            f_engine = controller.engine_wheel_force(veh.transmission, veh.front_differential,
                                                     veh.wheels.front_radius_m, inp.gear,
                                                     inp.rule_engine_torque_nm * inp.converter_torque_ratio)
        out.motor_torque_nm = motor_torque_for(veh, inp, f_dem - f_engine)
        return
    s = S0 * (1.0 + K_SOC * (inp.cs_target_soc - inp.soc))
    if s < 0.0:
        s = 0.0
    best = 1e300
    best_e = inp.rule_engine_torque_nm
    best_m = inp.rule_motor_torque_nm
    span = inp.motor_max_torque_nm - inp.motor_min_torque_nm
    for j in range(N_CANDIDATES):
        t_m = inp.motor_min_torque_nm + span * j / (N_CANDIDATES - 1)
        f_m = controller.motor_wheel_force(veh.rear_differential, veh.reducer, veh.wheels.rear_radius_m, t_m)
        t_e = controller.engine_torque_for_force(veh.transmission, veh.front_differential,
                                                 veh.wheels.front_radius_m, inp.gear, f_dem - f_m)
        if t_e > inp.engine_max_torque_nm or t_e < 0.0:
            continue   # the engine cannot give it (or would brake while the motor drives)
        p = equivalent_power(veh, inp, s, t_e, t_m)
        if p < best:
            best, best_e, best_m = p, t_e, t_m
    out.engine_torque_nm = best_e
    out.motor_torque_nm = best_m
