"""The model advancements as named switches, in two tiers.

* ``reference``: the reference work's advancements, from its first model (``original``) to its own
  (``thesis``);
* ``complete``: the physics the reference named as missing, from ``thesis`` to the complete model of
  the real car (``pttr``).

Each tier has a preset without its advancements and a preset with them (``TIERS``): reference:
``original`` -> ``thesis``; complete: ``thesis`` -> ``pttr``. Each advancement names the parameters it
governs. A value is written once:

* the value WITH an advancement is its tier's with-preset's own: ``thesis.yaml`` for the reference tier,
  ``pttr.yaml`` for the complete tier;
* the value WITHOUT it is, for the reference tier, this table's (``original`` writes no values of its
  own: it is ``thesis`` with the tier off); for the complete tier, the tier's without-preset's own
  (``thesis.yaml``: the thesis vehicle is the complete model without its advancements), so the
  complete tier's entries here list only the parameters they govern.

A vehicle file says which advancements are on (``advancements:`` map): ``all`` is the default of the
reference tier (true if not given), ``complete_model`` the default of the complete tier (false if not
given), and an advancement's own name overrides its tier's default.

The loading rule (phevsim.vehicle.config.resolve), for each parameter an advancement governs:

1. a value given by ``--set``, or by a file that is neither of the tier's two presets (a user's file, or
   a preset above the tier such as ``pttr`` and ``stock`` for the reference tier), is explicit: it wins
   whatever the switch;
2. else, with the advancement on, the parameter takes the tier's with-preset's own value (also when that
   preset is not in the file's ``base:`` chain: ``thesis`` with ``--set advancements.torque_converter=true``
   takes ``pttr.yaml``'s converter);
3. else (off), the value without it (above).

So ``original`` is ``thesis`` with the reference tier off, ``pttr`` is ``thesis`` with the complete tier
on plus its calibration, and turning an advancement off on any of them (``--set
advancements.NAME=false``, a file with ``advancements: {all: false}``) gives the vehicle without it.
"""
from dataclasses import dataclass

from . import preset_files

# tier -> (the preset without its advancements, the preset with them, the flag of the tier's default)
TIERS = {"reference": ("original", "thesis", "all"), "complete": ("thesis", "pttr", "complete_model")}
TIER_DEFAULTS = {"all": True, "complete_model": False}
GROUP_FLAGS = tuple(TIER_DEFAULTS)


@dataclass(frozen=True)
class Advancement:
    title: str
    governs: dict | tuple  # reference tier: {dotted path: value without}; complete tier: (dotted path, ...)
    tier: str = "reference"

    @property
    def flag(self) -> str:
        """The group flag whose value is this advancement's default."""
        return TIERS[self.tier][2]

    @property
    def paths(self) -> tuple:
        return tuple(self.governs)

    def without(self, path: str):
        """The value of ``path`` without this advancement: the table's, or the tier's without-preset's own."""
        if isinstance(self.governs, dict):
            return self.governs[path]
        return preset_files.own_value(TIERS[self.tier][0], path)

    def with_(self, path: str):
        """The value of ``path`` with this advancement: the tier's with-preset's own."""
        return preset_files.own_value(TIERS[self.tier][1], path)

    @property
    def params(self) -> dict:
        """{dotted path: (value without, value with)}."""
        return {p: (self.without(p), self.with_(p)) for p in self.paths}


ADVANCEMENTS: dict[str, Advancement] = {
    # driver
    "driver_integral_reset": Advancement(
        "Driver fix 1: reset the integral when the vehicle is stopped, not when the target is zero",
        {"driver.reset_integral_when_stopped": False}),
    "driver_hold": Advancement(
        "Driver fix 2: hold full brake at stops (target zero 0.35 s ahead)",
        {"driver.hold_at_stop": False}),
    "driver_gains": Advancement(
        "Driver fix 3: proportional gain 65 -> 50 (+ look-ahead), integral gain 1 -> 0.3",
        {"driver.kp_pct_per_mps": 65.0, "driver.ki_pct_per_m": 1.0}),
    "driver_pedal_rate": Advancement(
        "Driver fix 4: full pedal travel in 0.3 s (measured), not 0.1 s",
        {"driver.pedal_full_travel_s": 0.1}),
    "driver_lookahead": Advancement(
        "Driver fix 5: proportional term on the error 0.35 s ahead",
        {"driver.kp_lookahead_pct_per_mps": 0.0}),
    "driver_dead_zone": Advancement(
        "Driver fix 6: +-1 % dead zone on the pedal command",
        {"driver.dead_zone_pct": 0.0}),
    "driver_speed_feedforward": Advancement(
        "Driver fix 7: speed feed-forward 1.1 %/(m/s), integral limit 100 % -> 15 %",
        {"driver.speed_feedforward_pct_per_mps": 0.0, "driver.integral_limit_pct": 100.0}),
    # chassis, trailer
    "vehicle_mass": Advancement("Vehicle mass 2240 -> 2250 kg", {"chassis.mass_kg": 2240.0}),
    "trailer_mass": Advancement("Emissions trailer mass 334 -> 344 kg", {"trailer.mass_kg": 334.0}),
    "trailer_inertia": Advancement("Trailer mass included in the inertia term",
                                   {"trailer.include_in_inertia": False}),
    # wheels, brakes
    "wheel_radius": Advancement("Effective rolling radii 0.343 m -> 0.3281 m front / 0.3262 m rear",
                                {"wheels.front_radius_m": 0.343, "wheels.rear_radius_m": 0.343}),
    "wheel_inertia": Advancement("Wheel assembly inertia 1.2 -> 1.6 kg m^2",
                                 {"wheels.inertia_per_wheel_kgm2": 1.2}),
    "brake_force_to_torque": Advancement("Brake force converted to wheel torque (x r_wheel) before it is applied",
                                         {"brakes.force_to_torque": False}),
    "brake_force": Advancement("Maximum brake force 15 600 -> 20 115 N", {"brakes.max_force_n": 15600.0}),
    "brake_split": Advancement("Brake split 100/0 -> 60/40 front/rear", {"brakes.front_share": 1.0}),
    # engine
    "engine_efficiency_bound": Advancement("Reported engine efficiency bounded to [0, 1]",
                                           {"engine.efficiency_bound": False}),
    "engine_inertia": Advancement("Engine inertia 0.10 -> 0.25 kg m^2", {"engine.inertia_kgm2": 0.10}),
    "front_differential_efficiency": Advancement("Front differential efficiency 99 % -> 97 %",
                                                 {"front_differential.efficiency": 0.99}),
    "reverse_flow_efficiency": Advancement(
        "Gear-stage losses also when back-driven (T_out = ratio T_in / eff)",
        {"transmission.reverse_flow_loss": False, "front_differential.reverse_flow_loss": False,
         "reducer.reverse_flow_loss": False, "rear_differential.reverse_flow_loss": False}),
    # rear powertrain
    "motor_torque_curve": Advancement(
        "Motor peak torque curve: corrected base speed (tuned to the measured 11.3 s motor-only 0-60 mph, "
        "see docs/calibration.md)",
        {"motor.peak_torque_nm": 335.0, "motor.base_speed_rpm": 3278.0,
         "motor.torque_falloff_exponent": 1.0}),
    "motor_efficiency_scale": Advancement(
        "Motor efficiency map scaled down (reference: 0.92 of its map; phevsim: 0.8254 of its own map, tuned to "
        "the measured 523.1 Wh/mi, see docs/calibration.md)",
        {"motor.efficiency_scale": 1.0}),
    "motor_inertia": Advancement("Motor rotor inertia: manufacturer value (original 38 % lower)",
                                 {"motor.inertia_kgm2": 0.0428}),
    "inverter_efficiency": Advancement("Inverter efficiency 97 % -> 92 %", {"inverter.efficiency": 0.97}),
    "inverter_loss_accumulation": Advancement("Inverter losses added for motoring and regeneration alike",
                                              {"inverter.loss_always_positive": False}),
    "reducer": Advancement("Rear reducer: 2.57 belt at 100 % -> 2.474 gear at 97 %",
                           {"reducer.ratio": 2.57, "reducer.efficiency": 1.0}),
    "rear_differential_efficiency": Advancement("Rear differential efficiency 99 % -> 97 %",
                                                {"rear_differential.efficiency": 0.99}),
    "motor_cooling_feed_pump": Advancement("Motor cooled by the oil feed pump (the original used the scavenge pump)",
                                           {"thermal.motor_cooled_by": "scavenge"}),
    # electrical
    "coulombic_efficiency": Advancement("Coulombic efficiency 100 % -> 99 %",
                                        {"battery.coulombic_efficiency": 1.0}),
    "accessory_load": Advancement("Accessory load 900 -> 1150 W (night, headlights)",
                                  {"accessories.load_w": 900.0}),
    "charger_efficiency": Advancement("AC charging efficiency 87 % -> 73 % (measured)",
                                      {"charger.efficiency": 0.87}),
    # ---- the complete model (thesis -> pttr): the physics the reference named as missing
    "torque_converter": Advancement(
        "Torque converter with lock-up in place of the launch clutch: torque multiplication and slip losses, a "
        "coast coupling at half the drive capacity, the lock-up released in a hard stop, the creep and the idle "
        "load in Drive (idle fuel in Drive above Park); the controller counts its torque ratio",
        ("torque_converter.enabled",), "complete"),
    "shift_torque_fill": Advancement(
        "Shift execution seen by the controller: in charge sustaining the motor fills the engine torque a shift "
        "cuts", ("controller.cs_shift_torque_fill",), "complete"),
    "upshift_sync": Advancement(
        "Upshift inertia phase: the engine slows to the new gear's speed through the slipping clutch, its "
        "rotor's energy passed to the wheels", ("transmission.upshift_sync",), "complete"),
    "engine_braking": Advancement(
        "Engine braking with deceleration fuel cut-off (closed throttle in gear above 1100 rpm, and while the "
        "open converter drags the engine)", ("engine.engine_braking",), "complete"),
    "traction_limit": Advancement(
        "Tyre traction limit mu x dynamic axle load with traction control, ABS, EBD and regeneration blending",
        ("traction.enabled",), "complete"),
    "brake_split_from_load": Advancement(
        "Front/rear brake split from the dynamic axle loads (mass, centre-of-gravity height and position, body "
        "pitch) in place of the fixed 60/40",
        ("brakes.split_from_load", "traction.pitch_gradient_deg_per_g"), "complete"),
    "motor_loss_model": Advancement(
        "Motor loss model in place of a scaled efficiency map (current at stall): no loss at standstill without "
        "current, its iron losses fitted to the motor dyno's 80-97 % combined efficiency",
        ("motor.use_loss_map", "motor.constant_loss_w", "motor.iron_loss_coefficient"), "complete"),
    "motor_rating": Advancement("Motor peak-to-continuous derating after the peak duration",
                                ("motor.rating_limit",), "complete"),
    "battery_rating": Advancement("Pack peak-to-continuous discharge derating after the peak duration",
                                  ("battery.rating_limit",), "complete"),
    "sport_mode_map": Advancement(
        "Sport mode as the car uses it: its shift map read at the accelerator (later shifts than the normal map at "
        "every pedal, braking downshifts at the light-pedal lines), not the full-load schedule",
        ("transmission.sport_follows_pedal",), "complete"),
    "lfp_ocv": Advancement(
        "The pack's open-circuit voltage with LFP/graphite's two plateaus: a 30 mV step near 65 % SOC, so the "
        "voltage falls further as the pack empties",
        ("battery.ocv_step_v",), "complete"),
    "hv_wiring": Advancement("HV wiring resistance between the pack and the inverter, 4 milliohm (I^2 R losses)",
                             ("battery.bus_resistance_ohm",), "complete"),
}


def names(tier: str | None = None):
    return [n for n, a in ADVANCEMENTS.items() if tier is None or a.tier == tier]


def is_on(name: str, flags: dict) -> bool:
    """Whether advancement ``name`` is on under a file's ``advancements:`` flags."""
    a = ADVANCEMENTS[name]
    return flags.get(name, flags.get(a.flag, TIER_DEFAULTS[a.flag]))


def governed_paths():
    """{dotted path: the advancement that governs it}."""
    out = {}
    for name, adv in ADVANCEMENTS.items():
        for path in adv.paths:
            out[path] = name
    return out


def _check_table():
    seen = {}
    for name, a in ADVANCEMENTS.items():
        assert a.tier in TIERS, name
        assert isinstance(a.governs, dict) == (a.tier == "reference"), name
        for path in a.paths:
            assert path not in seen, f"{path} is governed by both {seen[path]} and {name}"
            seen[path] = name


_check_table()
