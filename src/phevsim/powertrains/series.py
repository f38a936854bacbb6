"""The series hybrid's own step: the engine drives the generator onto the high-voltage bus and never the
wheels; the rear motor drives (docs/spec.md §2). The rest of the car runs the through-the-road
powertrain's steps (:mod:`phevsim.powertrains.through_the_road`) with the engine decoupled from the front
axle and the controller in charge depletion; :func:`genset` runs between the axles' books and the bus.
"""
from ..core import accounts as ac
from ..components import battery, chassis, dcdc, engine, generator, inverter, motor
from ..core.jit import kernel_inline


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
            engine.book_rotor(acc, ac.A0_ENGINE, 0.0, -e_rot)
            chassis.book_exchange(acc, ac.A0_CHASSIS, e_rot)
        ks.generator_speed_radps = 0.0
        generator.book(acc, ac.A0_GENERATOR, out, row, ac.C0_GENERATOR, 0.0, 0.0, dt)
        return 0.0, 0.0
    if w0 <= 0.0:   # started: the rotor turns at idle (as the parallel car's starts)
        w0 = en.idle_radps
        e_rot = engine.rotor_energy(en, w0)
        engine.book_rotor(acc, ac.A0_ENGINE, 0.0, e_rot)
        chassis.book_exchange(acc, ac.A0_CHASSIS, -e_rot)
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
    engine.book(en, acc, ac.A0_ENGINE, out, row, ac.C0_ENGINE, w_a, t_own, 0.0, mdot, p_fuel, dt)
    engine.book_rotor(acc, ac.A0_ENGINE, t_acc * w_a * dt, 0.0)
    generator.book(acc, ac.A0_GENERATOR, out, row, ac.C0_GENERATOR, p_gen_sh, p_gen, dt)
    ks.generator_speed_radps = w1
    return p_gen, p_fuel
