"""The model advancements as named switches, in two tiers.

* ``reference``: the reference work's advancements, from its first model (``original``) to its own
  (``thesis``);
* ``complete``: the physics the reference named as missing, from ``thesis`` to the complete model of
  the real car (``pttr``).

Each advancement names the parameters it governs and their value without it and with it. A vehicle
file says which advancements are on (``advancements:`` map): ``all`` is the default of the reference
tier (true if not given), ``complete_model`` the default of the complete tier (false if not given), and
an advancement's own name overrides its tier's default. The loader writes the governed parameters from
this table unless the file (or an override) sets them explicitly. ``original`` is ``thesis`` with the
reference tier off and ``pttr`` is ``thesis`` with the complete tier on: presets differ only by data.
"""
from dataclasses import dataclass

# tier -> (the preset without its advancements, the preset with them, the flag of the tier's default)
TIERS = {"reference": ("original", "thesis", "all"), "complete": ("thesis", "pttr", "complete_model")}
TIER_DEFAULTS = {"all": True, "complete_model": False}
GROUP_FLAGS = tuple(TIER_DEFAULTS)


@dataclass(frozen=True)
class Advancement:
    title: str
    params: dict  # dotted path -> (value without, value with)
    tier: str = "reference"

    @property
    def flag(self) -> str:
        """The group flag whose value is this advancement's default."""
        return TIERS[self.tier][2]


ADVANCEMENTS: dict[str, Advancement] = {
    # driver (docs/spec.md, 10. Driver model)
    "driver_integral_reset": Advancement(
        "Driver fix 1: reset the integral when the vehicle is stopped, not when the target is zero",
        {"driver.reset_integral_when_stopped": (False, True)}),
    "driver_hold": Advancement(
        "Driver fix 2: hold full brake at stops (target zero 0.35 s ahead)",
        {"driver.hold_at_stop": (False, True)}),
    "driver_gains": Advancement(
        "Driver fix 3: proportional gain 65 -> 50 (+ look-ahead), integral gain 1 -> 0.3",
        {"driver.kp_pct_per_mps": (65.0, 50.0), "driver.ki_pct_per_m": (1.0, 0.3)}),
    "driver_pedal_rate": Advancement(
        "Driver fix 4: full pedal travel in 0.3 s (measured), not 0.1 s",
        {"driver.pedal_full_travel_s": (0.1, 0.3)}),
    "driver_lookahead": Advancement(
        "Driver fix 5: proportional term on the error 0.35 s ahead",
        {"driver.kp_lookahead_pct_per_mps": (0.0, 100.0)}),
    "driver_dead_zone": Advancement(
        "Driver fix 6: +-1 % dead zone on the pedal command",
        {"driver.dead_zone_pct": (0.0, 1.0)}),
    "driver_speed_feedforward": Advancement(
        "Driver fix 7: speed feed-forward 1.1 %/(m/s), integral limit 100 % -> 15 %",
        {"driver.speed_feedforward_pct_per_mps": (0.0, 1.1), "driver.integral_limit_pct": (100.0, 15.0)}),
    # chassis, trailer (docs/spec.md, 4. Chassis and road load)
    "vehicle_mass": Advancement("Vehicle mass 2240 -> 2250 kg", {"chassis.mass_kg": (2240.0, 2250.0)}),
    "trailer_mass": Advancement("Emissions trailer mass 334 -> 344 kg", {"trailer.mass_kg": (334.0, 344.0)}),
    "trailer_inertia": Advancement("Trailer mass included in the inertia term",
                                   {"trailer.include_in_inertia": (False, True)}),
    # wheels, brakes (docs/spec.md, 5. Wheels, tyres and brakes)
    "wheel_radius": Advancement("Effective rolling radii 0.343 m -> 0.3281 m front / 0.3262 m rear",
                                {"wheels.front_radius_m": (0.343, 0.3281), "wheels.rear_radius_m": (0.343, 0.3262)}),
    "wheel_inertia": Advancement("Wheel assembly inertia 1.2 -> 1.6 kg m^2",
                                 {"wheels.inertia_per_wheel_kgm2": (1.2, 1.6)}),
    "brake_force_to_torque": Advancement("Brake force converted to wheel torque (x r_wheel) before it is applied",
                                         {"brakes.force_to_torque": (False, True)}),
    "brake_force": Advancement("Maximum brake force 15 600 -> 20 115 N", {"brakes.max_force_n": (15600.0, 20115.0)}),
    "brake_split": Advancement("Brake split 100/0 -> 60/40 front/rear", {"brakes.front_share": (1.0, 0.6)}),
    # engine (docs/spec.md, 6. Front powertrain)
    "engine_efficiency_bound": Advancement("Reported engine efficiency bounded to [0, 1]",
                                           {"engine.efficiency_bound": (False, True)}),
    "engine_inertia": Advancement("Engine inertia 0.10 -> 0.25 kg m^2", {"engine.inertia_kgm2": (0.10, 0.25)}),
    "front_differential_efficiency": Advancement("Front differential efficiency 99 % -> 97 %",
                                                 {"front_differential.efficiency": (0.99, 0.97)}),
    "reverse_flow_efficiency": Advancement(
        "Gear-stage losses also when back-driven (T_out = ratio T_in / eff)",
        {"transmission.reverse_flow_loss": (False, True), "front_differential.reverse_flow_loss": (False, True),
         "reducer.reverse_flow_loss": (False, True), "rear_differential.reverse_flow_loss": (False, True)}),
    # rear powertrain (docs/spec.md, 7. Rear powertrain)
    "motor_torque_curve": Advancement(
        "Motor peak torque curve: corrected base speed (tuned to the measured 11.3 s motor-only 0-60 mph, "
        "see docs/calibration.md)",
        {"motor.peak_torque_nm": (335.0, 343.4), "motor.base_speed_rpm": (3278.0, 3198.0),
         "motor.torque_falloff_exponent": (1.0, 1.0)}),
    "motor_efficiency_scale": Advancement(
        "Motor efficiency map scaled down (reference: 0.92 of its map; phevsim: 0.8254 of its own map, tuned to "
        "the measured 523.1 Wh/mi, see docs/calibration.md)",
        {"motor.efficiency_scale": (1.0, 0.8254)}),
    "motor_inertia": Advancement("Motor rotor inertia: manufacturer value (original 38 % lower)",
                                 {"motor.inertia_kgm2": (0.0428, 0.069)}),
    "inverter_efficiency": Advancement("Inverter efficiency 97 % -> 92 %", {"inverter.efficiency": (0.97, 0.92)}),
    "inverter_loss_accumulation": Advancement("Inverter losses added for motoring and regeneration alike",
                                              {"inverter.loss_always_positive": (False, True)}),
    "reducer": Advancement("Rear reducer: 2.57 belt at 100 % -> 2.474 gear at 97 %",
                           {"reducer.ratio": (2.57, 2.474), "reducer.efficiency": (1.0, 0.97)}),
    "rear_differential_efficiency": Advancement("Rear differential efficiency 99 % -> 97 %",
                                                {"rear_differential.efficiency": (0.99, 0.97)}),
    "motor_cooling_feed_pump": Advancement("Motor cooled by the oil feed pump (the original used the scavenge pump)",
                                           {"thermal.motor_cooled_by": ("scavenge", "feed")}),
    # electrical (docs/spec.md, 8. Electrical system)
    "coulombic_efficiency": Advancement("Coulombic efficiency 100 % -> 99 %",
                                        {"battery.coulombic_efficiency": (1.0, 0.99)}),
    "accessory_load": Advancement("Accessory load 900 -> 1150 W (night, headlights)",
                                  {"accessories.load_w": (900.0, 1150.0)}),
    "charger_efficiency": Advancement("AC charging efficiency 87 % -> 73 % (measured)",
                                      {"charger.efficiency": (0.87, 0.73)}),
    # ---- the complete model (thesis -> pttr): the physics the reference named as missing
    "torque_converter": Advancement(
        "Torque converter with lock-up in place of the launch clutch: torque multiplication and slip losses, a "
        "coast coupling at half the drive capacity, the lock-up released in a hard stop, the creep and the idle "
        "load in Drive (idle fuel in Drive above Park); the controller counts its torque ratio",
        {"torque_converter.enabled": (False, True)}, "complete"),
    "shift_torque_fill": Advancement(
        "Shift execution seen by the controller: in charge sustaining the motor fills the engine torque a shift "
        "cuts", {"controller.cs_shift_torque_fill": (False, True)}, "complete"),
    "upshift_sync": Advancement(
        "Upshift inertia phase: the engine slows to the new gear's speed through the slipping clutch, its "
        "rotor's energy passed to the wheels", {"transmission.upshift_sync": (False, True)}, "complete"),
    "engine_braking": Advancement(
        "Engine braking with deceleration fuel cut-off (closed throttle in gear above 1100 rpm, and while the "
        "open converter drags the engine)", {"engine.engine_braking": (False, True)}, "complete"),
    "traction_limit": Advancement(
        "Tyre traction limit mu x dynamic axle load with traction control, ABS, EBD and regeneration blending",
        {"traction.enabled": (False, True)}, "complete"),
    "brake_split_from_load": Advancement(
        "Front/rear brake split from the dynamic axle loads (mass, centre-of-gravity height and position, body "
        "pitch) in place of the fixed 60/40",
        {"brakes.split_from_load": (False, True), "traction.pitch_gradient_deg_per_g": (0.0, 2.0)}, "complete"),
    "motor_loss_model": Advancement(
        "Motor loss model in place of a scaled efficiency map (current at stall): no loss at standstill without "
        "current, its iron losses fitted to the motor dyno's 80-97 % combined efficiency",
        {"motor.use_loss_map": (False, True), "motor.constant_loss_w": (200.0, 0.0),
         "motor.iron_loss_coefficient": (0.095, 0.0902)}, "complete"),
    "motor_rating": Advancement("Motor peak-to-continuous derating after the peak duration",
                                {"motor.rating_limit": (False, True)}, "complete"),
    "battery_rating": Advancement("Pack peak-to-continuous discharge derating after the peak duration",
                                  {"battery.rating_limit": (False, True)}, "complete"),
    "sport_mode_map": Advancement(
        "Sport mode as the car uses it: its shift map read at the accelerator (later shifts than the normal map at "
        "every pedal, braking downshifts at the light-pedal lines), not the full-load schedule",
        {"transmission.sport_follows_pedal": (False, True)}, "complete"),
    "lfp_ocv": Advancement(
        "The pack's open-circuit voltage with LFP/graphite's two plateaus: a 30 mV step near 65 % SOC, so the "
        "voltage falls further as the pack empties",
        {"battery.ocv_step_v": (0.0, 0.03)}, "complete"),
    "hv_wiring": Advancement("HV wiring resistance between the pack and the inverter, 4 milliohm (I^2 R losses)",
                             {"battery.bus_resistance_ohm": (0.0, 0.004)}, "complete"),
}


def names(tier: str | None = None):
    return [n for n, a in ADVANCEMENTS.items() if tier is None or a.tier == tier]


def is_on(name: str, flags: dict) -> bool:
    """Whether advancement ``name`` is on under a file's ``advancements:`` flags."""
    a = ADVANCEMENTS[name]
    return flags.get(name, flags.get(a.flag, TIER_DEFAULTS[a.flag]))


def governed_paths():
    out = {}
    for name, adv in ADVANCEMENTS.items():
        for path in adv.params:
            out[path] = name
    return out


def _check_table():
    seen = {}
    for name, a in ADVANCEMENTS.items():
        assert a.tier in TIERS, name
        for path in a.params:
            assert path not in seen, f"{path} is governed by both {seen[path]} and {name}"
            seen[path] = name


_check_table()
