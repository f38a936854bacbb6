"""Calibration of uncertain parameters against the measured figures of the car (the calibration set,
read from the measured-figures file beside the presets: :mod:`phevsim.vehicle.measured`).

Every tuned value in the presets comes from a function here, which prints the figure, the value
found and the residual; ``phevsim calibrate performance|eec`` runs them. The tuned values are then
written into the preset data by hand (with the residual in docs/calibration.md), so a run never
depends on an optimiser.
"""
from __future__ import annotations

from scipy.optimize import brentq

from ..vehicle import measured
from ..errors import InputError
from ..events.performance import run_performance
from ..core.simulate import load_vehicle
from ..units import WH_PER_KWH, radps_to_rpm

MEASURED_0_60_MOTOR_S = measured.value("accel_0_60_motor_s")
MEASURED_0_60_HYBRID_S = measured.value("accel_0_60_hybrid_s")
MOTOR_POWER_KW = 115.0
ENVELOPE_PEAK_TORQUE_NM = 335.0 * 115.0 / 90.0   # HVH250 90 mm stack scaled to the 115 mm stack


def motor_curve_overrides(peak_torque_nm: float) -> dict:
    """The calibrated curve's shape: constant torque to base speed = P_max / T_peak, then constant
    115 kW (the inverter limit)."""
    return {"motor.peak_torque_nm": peak_torque_nm,
            "motor.base_speed_rpm": radps_to_rpm(MOTOR_POWER_KW * 1e3 / peak_torque_nm),
            "motor.torque_falloff_exponent": 1.0}


def zero_to_sixty(mode: str, overrides: dict, vehicle="thesis") -> float:
    figs, _ = run_performance(vehicle, mode, overrides)
    return figs["accel_0_60_mph_s"]


def calibrate_motor_curve(vehicle="thesis", lo=300.0, hi=ENVELOPE_PEAK_TORQUE_NM):
    f = lambda tq: zero_to_sixty("motor", motor_curve_overrides(tq), vehicle) - MEASURED_0_60_MOTOR_S  # noqa
    tq = brentq(f, lo, hi, xtol=0.05)
    t = zero_to_sixty("motor", motor_curve_overrides(tq), vehicle)
    return {"peak_torque_nm": tq, **motor_curve_overrides(tq), "accel_0_60_motor_s": t,
            "residual_s": t - MEASURED_0_60_MOTOR_S}


def calibrate_performance(vehicle="thesis"):
    """Tune the motor peak torque (base speed follows at 115 kW) to the motor-only 0-60 mph, then
    report the hybrid 0-60 mph that the engine side gives with the shift execution and launch speed
    of the preset (shift torque cut and launch speed were set by hand at the ends of their plausible
    ranges, see docs/calibration.md, because no launch speed reaches 6.4 s)."""
    veh = load_vehicle(vehicle)
    if not veh.controller.motor_enabled:
        raise InputError(f"calibrate performance: vehicle {veh.name!r} has no motor (controller.motor_enabled "
                         "false): the calibration tunes the motor's torque curve")
    m = calibrate_motor_curve(vehicle)
    ov = {k: v for k, v in m.items() if k.startswith("motor.")}
    t_h = zero_to_sixty("hybrid", ov, vehicle)
    return {"motor": m, "hybrid": {"accel_0_60_hybrid_s": t_h, "measured_s": MEASURED_0_60_HYBRID_S,
                                   "residual_s": t_h - MEASURED_0_60_HYBRID_S,
                                   "residual_pct": 100 * (t_h / MEASURED_0_60_HYBRID_S - 1)}}


# ---- E&EC -----------------------------------------------------------------------------------------
MEASURED_CD_WH_PER_MI_TRAILER = measured.value("cd_battery_wh_per_mi")
PROJECTED_CD_WH_PER_MI_NO_TRAILER = measured.value("cd_battery_wh_per_mi_no_trailer")
MEASURED_CD_RANGE_KM = measured.value("cd_range_km")
MEASURED_CD_BATTERY_KWH = measured.value("cd_battery_energy_kwh")
MEASURED_SOC_USED_PCT = (measured.value("soc_used_period_1_pct"), measured.value("soc_used_period_2_pct"))


def cd_drive():
    """The CD part of the event as driven: to-track + city/highway periods 1 and 2."""
    from ..cycles import concatenate, load_cycle
    c = load_cycle("eec")
    end = c.segments[2][2]
    return concatenate("eec_cd_part", [c.slice(0, end, "eec_cd_part")])


def cd_wh_per_mi(vehicle="thesis", overrides=None, trailer=True):
    """Battery Wh/mi over the CD driving, driven as on the event (its driver; trailer if asked)."""
    from ..events.eec import eec_vehicle
    from ..core.simulate import simulate
    from ..units import km_to_mi
    veh = load_vehicle(eec_vehicle(vehicle, overrides, trailer), {"controller.mode": "cd"})
    r = simulate(veh, cd_drive(), soc0=1.0)
    return r.summary["battery_net_kwh"] * WH_PER_KWH / km_to_mi(r.summary["distance_km"])


def calibrate_trailer_drag(vehicle="thesis", overrides=None):
    """Size the trailer's added drag area so that (with trailer) / (without) on the same CD driving
    equals the measured 523.1 / 434.7 Wh/mi."""
    target = MEASURED_CD_WH_PER_MI_TRAILER / PROJECTED_CD_WH_PER_MI_NO_TRAILER
    base = cd_wh_per_mi(vehicle, overrides, trailer=False)

    def f(cda):
        return cd_wh_per_mi(vehicle, {**(overrides or {}), "trailer.delta_cda_m2": cda}, True) / base - target
    cda = brentq(f, 0.0, 3.0, xtol=1e-3)
    ratio = f(cda) + target
    return {"trailer.delta_cda_m2": cda, "ratio": ratio, "target_ratio": target,
            "no_trailer_wh_per_mi": base, "with_trailer_wh_per_mi": base * ratio}


def calibrate_motor_efficiency_scale(vehicle="thesis", overrides=None, lo=0.70, hi=0.95):
    """Motor efficiency-map scale that gives the measured 523.1 Wh/mi over the CD driving with the
    trailer (the reference tuned this scale too)."""
    def f(sc):
        return cd_wh_per_mi(vehicle, {**(overrides or {}), "motor.efficiency_scale": sc}) - MEASURED_CD_WH_PER_MI_TRAILER
    sc = brentq(f, lo, hi, xtol=2e-4)
    return {"motor.efficiency_scale": sc, "cd_wh_per_mi": f(sc) + MEASURED_CD_WH_PER_MI_TRAILER}


MEASURED_DYNO_COMBINED_EFFICIENCY = measured.value("dyno_combined_efficiency")   # motor + inverter (lowest, highest)
DYNO_SPEEDS_RPM = measured.value("dyno_speeds_rpm")
DYNO_TORQUES_NM = measured.value("dyno_torques_nm")


def dyno_point_efficiencies(vehicle="thesis", overrides=None) -> dict:
    """Combined motor + inverter efficiency at the dyno's operating points (1000 and 2000 rpm, 10-70 N m,
    motoring; the maps are the same both ways), against the measured 80-97 %. It is the
    chain the simulation uses (motor.electrical_power, then inverter.dc_power: the interpolated map,
    or the loss model with ``motor.use_loss_map``)."""
    from ..components import inverter, motor
    from ..units import RPM_TO_RADPS
    from ..vehicle.pack import build
    veh = build(load_vehicle(vehicle, overrides))

    def eff(w, t):
        return t * w / inverter.dc_power(veh.inverter, motor.electrical_power(veh.motor, w, t))
    pts = {f"{rpm:.0f}rpm_{t:.0f}Nm": float(eff(rpm * RPM_TO_RADPS, t))
           for rpm in DYNO_SPEEDS_RPM for t in DYNO_TORQUES_NM}
    return {"points": pts, "min": min(pts.values()), "max": max(pts.values()),
            "measured_range": MEASURED_DYNO_COMBINED_EFFICIENCY}


# ---- where the CD energy goes (`phevsim calibrate energy`, docs/calibration.md) -------------------
# each a change from the vehicle's own data, on the CD driving with the trailer
ENERGY_CANDIDATES = (
    ("motor map unscaled (efficiency_scale 1.0)", {"motor.efficiency_scale": 1.0}),
    ("regeneration capped at 50 % of the generating torque", {"controller.regen_torque_fraction": 0.5}),
    ("regeneration capped at 30 %", {"controller.regen_torque_fraction": 0.3}),
    ("no regeneration", {"controller.regen_torque_fraction": 0.0}),
    ("regeneration cut below 1000 rpm (on above 1500)", {"motor.regen_cut_off_rpm": 1000.0,
                                                        "motor.regen_resume_rpm": 1500.0}),
    ("rolling coefficient 0.011 (+0.001)", {"chassis.rolling_coefficient": 0.011}),
    ("parasitic drag 50 N", {"chassis.parasitic_drag_n": 50.0}),
    ("accessories 1400 W (+250 W)", {"accessories.load_w": 1400.0}),
    ("DC-DC efficiency 0.85", {"dcdc.efficiency": 0.85}),
    ("cell resistance doubled", {"battery.cell_resistance_discharge_ohm": 0.005,
                                 "battery.cell_resistance_charge_ohm": 0.0056}),
    ("HV wiring 0.05 ohm", {"battery.bus_resistance_ohm": 0.05}),
    ("inverter 90 %", {"inverter.efficiency": 0.90}),
    ("reducer and rear differential 95 % each", {"reducer.efficiency": 0.95, "rear_differential.efficiency": 0.95}),
    ("drag coefficient 0.32", {"chassis.drag_coefficient": 0.32}),
    ("mass +100 kg", {"chassis.mass_kg": 2350.0}),
)
# the dyno-consistent calibration: the complete model (presets/pttr.yaml, docs/calibration.md)
DYNO_CONSISTENT_PRESET = "pttr"


def cd_energy_breakdown(vehicle="thesis", overrides=None, trailer=True) -> dict:
    """Where the battery energy of the CD driving goes, in Wh per mile driven: the wheels' positive and
    negative work, friction braking, regeneration back to the pack, each component's loss, the
    accessories; the combined motor + inverter efficiency each way."""
    from ..events.eec import eec_vehicle
    from ..core.simulate import simulate
    from ..units import km_to_mi
    veh = load_vehicle(eec_vehicle(vehicle, overrides, trailer), {"controller.mode": "cd"})
    r = simulate(veh, cd_drive(), soc0=1.0)
    mi = km_to_mi(r.summary["distance_km"])
    rows = {x.component: x for x in r.audit.rows}
    road = r.audit.road

    def wh(kwh):
        return WH_PER_KWH * kwh / mi
    mot, inv = rows["motor"], rows["inverter"]
    return {
        "wh_per_mi": wh(r.summary["battery_net_kwh"]), "distance_mi": mi,
        "wheel_positive_wh_per_mi": wh(road["required_pos_kwh"]),
        "positive_tractive_wh_per_km": r.summary["positive_tractive_wh_per_km"],
        "aero_wh_per_mi": wh(road["aero_kwh"]), "rolling_wh_per_mi": wh(road["rolling_kwh"]),
        "parasitic_wh_per_mi": wh(road["parasitic_kwh"]),
        "friction_brakes_wh_per_mi": wh(road["brake_front_kwh"] + road["brake_rear_kwh"]),
        "regen_at_wheels_wh_per_mi": -wh(rows["rear_differential"].out_neg_kwh),
        "motor_bus_wh_per_mi": wh(inv.in_pos_kwh),   # what the inverter drew from the bus to drive
        "regen_to_bus_wh_per_mi": -wh(inv.in_neg_kwh),
        "motor_loss_wh_per_mi": wh(mot.loss_kwh), "inverter_loss_wh_per_mi": wh(inv.loss_kwh),
        "rear_gears_loss_wh_per_mi": wh(rows["reducer"].loss_kwh + rows["rear_differential"].loss_kwh),
        "accessories_wh_per_mi": wh(road["accessories_kwh"]), "dcdc_loss_wh_per_mi": wh(rows["dcdc"].loss_kwh),
        "hv_wiring_loss_wh_per_mi": wh(rows["hv_wiring"].loss_kwh),
        "battery_internal_loss_wh_per_mi": wh(r.audit.battery_loss_kwh),
        "motor_inverter_efficiency_motoring": mot.out_pos_kwh / inv.in_pos_kwh if inv.in_pos_kwh > 0 else None,
        "motor_inverter_efficiency_regenerating": (inv.in_neg_kwh / mot.out_neg_kwh
                                                   if mot.out_neg_kwh < 0 else None),
        "audit_residual_pct": r.audit.residual_pct,
    }


def energy_gap(vehicle="thesis") -> dict:
    """`phevsim calibrate energy`: the CD driving's energy breakdown, how much each candidate change
    moves its Wh/mi, and the dyno-consistent calibration (the complete model, pttr) with its residuals."""
    if not load_vehicle(vehicle).controller.motor_enabled:
        raise InputError(f"calibrate energy: vehicle {str(vehicle)!r} has no motor (the CD driving is electric)")
    base = cd_energy_breakdown(vehicle)
    sens = []
    for label, ov in ENERGY_CANDIDATES:
        w = cd_wh_per_mi(vehicle, ov)
        sens.append({"change": label, "overrides": ov, "wh_per_mi": w, "delta_wh_per_mi": w - base["wh_per_mi"],
                     "dyno_min": dyno_point_efficiencies(vehicle, ov)["min"]})
    alt_v = DYNO_CONSISTENT_PRESET
    alt = cd_energy_breakdown(alt_v)
    alt_dyno = dyno_point_efficiencies(alt_v)
    return {
        "vehicle": str(vehicle), "cd_drive": base,
        "no_trailer_wh_per_mi": cd_wh_per_mi(vehicle, trailer=False),
        "dyno": dyno_point_efficiencies(vehicle),
        "sensitivity": sens,
        "dyno_consistent_set": {
            "vehicle": alt_v, "cd_drive": alt,
            "no_trailer_wh_per_mi": cd_wh_per_mi(alt_v, trailer=False),
            "dyno_min": alt_dyno["min"], "dyno_max": alt_dyno["max"]},
        "measured": {"cd_wh_per_mi_trailer": MEASURED_CD_WH_PER_MI_TRAILER,
                     "cd_wh_per_mi_no_trailer": PROJECTED_CD_WH_PER_MI_NO_TRAILER,
                     "dyno_combined_efficiency": MEASURED_DYNO_COMBINED_EFFICIENCY},
    }


def calibrate_cell_capacity(vehicle="thesis", overrides=None, lo=19.0, hi=23.0):
    """Cell capacity [Ah] that gives the measured 15.85 kWh of battery energy over the event's CD
    phase (100 % SOC down to the CS switch)."""
    from ..events.eec import run_eec

    def f(ah):
        return run_eec(vehicle, {**(overrides or {}), "battery.cell_capacity_ah": ah})[0]["cd_battery_energy_kwh"] \
            - MEASURED_CD_BATTERY_KWH
    ah = brentq(f, lo, hi, xtol=0.005)
    return {"battery.cell_capacity_ah": ah, "cd_battery_energy_kwh": f(ah) + MEASURED_CD_BATTERY_KWH}


def eec_distance_ratio(vehicle="thesis", overrides=None) -> float:
    """Distance driven / schedule distance on the whole E&EC event, as simulated."""
    from ..events.eec import run_eec
    m, r = run_eec(vehicle, overrides)
    return m["distance_km"] / r.summary["cycle_distance_km"]


def calibrate_eec_driver_bias(vehicle="thesis", overrides=None, lo=-3.0, hi=1.0):
    """The on-road driver's speed bias such that the simulated vehicle drives the share of its
    schedule the measured vehicle drove of the event's (102.7 of 103.7 mi)."""
    from ..events.eec import EVENT_SCHEDULE_MI, MEASURED_DISTANCE_MI
    target = MEASURED_DISTANCE_MI / EVENT_SCHEDULE_MI

    def f(b):
        return eec_distance_ratio(vehicle, {**(overrides or {}), "driver.speed_bias_pct": b}) - target
    b = brentq(f, lo, hi, xtol=0.005)
    return {"driver.speed_bias_pct": b, "distance_ratio": f(b) + target, "target_ratio": target,
            "unbiased_distance_ratio": eec_distance_ratio(vehicle, {**(overrides or {}), "driver.speed_bias_pct": 0.0})}


def calibrate_eec(vehicle="thesis", iterations=2):
    """The on-road driver's speed bias from the measured driven/scheduled distance; jointly then the
    trailer's drag area from the with/without-trailer ratio, the motor efficiency scale from the
    measured CD energy per mile and the cell capacity from the measured CD battery energy
    (fixed-point iteration); then the event figures and their residuals."""
    from ..events.eec import run_eec
    if not load_vehicle(vehicle).controller.motor_enabled:
        raise InputError(f"calibrate eec: vehicle {vehicle!r} has no motor (controller.motor_enabled false): "
                         "the CD energy it calibrates is electric")
    drv = calibrate_eec_driver_bias(vehicle)
    ov = {"driver.speed_bias_pct": drv["driver.speed_bias_pct"]}
    for _ in range(iterations):
        tr = calibrate_trailer_drag(vehicle, ov)
        ov["trailer.delta_cda_m2"] = tr["trailer.delta_cda_m2"]
        sc = calibrate_motor_efficiency_scale(vehicle, ov)
        ov["motor.efficiency_scale"] = sc["motor.efficiency_scale"]
        cap = calibrate_cell_capacity(vehicle, ov)
        ov["battery.cell_capacity_ah"] = cap["battery.cell_capacity_ah"]
    tr = calibrate_trailer_drag(vehicle, ov)
    m, r = run_eec(vehicle, ov)
    rows = {x["component"]: x for x in r.audit.as_dict()["components"]}
    mot, inv = rows["motor"], rows["inverter"]
    return {"tuned": ov, "driver": drv, "trailer": tr, "eec": {
        "cd_range_km": m["cd_range_km"], "cd_range_residual_pct": 100 * (m["cd_range_km"] / MEASURED_CD_RANGE_KM - 1),
        "cd_battery_energy_kwh": m["cd_battery_energy_kwh"],
        "cd_battery_residual_pct": 100 * (m["cd_battery_energy_kwh"] / MEASURED_CD_BATTERY_KWH - 1),
        "cd_battery_wh_per_mi": m["cd_battery_wh_per_mi"], "cd_cs_switch_time_s": m["cd_cs_switch_time_s"],
        "distance_mi": m["distance_mi"],
        "soc_used_pct_periods_1_2": m["soc_used_pct"][:2], "measured_soc_used_pct": MEASURED_SOC_USED_PCT,
        "motor_inverter_motoring_efficiency": mot["out_pos_kwh"] / inv["in_pos_kwh"],
        "motor_inverter_regen_efficiency": inv["in_neg_kwh"] / mot["out_neg_kwh"] if mot["out_neg_kwh"] < 0 else None,
        "reference_model_motoring_regen": (0.760, 0.795),
        "dyno_points_combined_efficiency": dyno_point_efficiencies(vehicle, ov),
        "positive_tractive_wh_per_km": r.audit.as_dict()["positive_tractive_wh_per_km"],
        "reference_positive_tractive_wh_per_km": 227.6}}


# ---- driver / pedal map ---------------------------------------------------------------------------
REFERENCE_ORIGINAL_MISS_PCT = (7.6, 9.5)   # the reference's original model, E&EC periods 1 and 7


def original_period_miss(pedal_exponent: float, period: int = 1) -> float:
    """Trace miss [%] of the original preset in one E&EC city/highway period driven alone (with the
    trailer, held in CD from 95 % SOC; every period is the same trace, so only period 1 is tuned)."""
    from ..cycles import load_cycle
    from ..core.simulate import simulate
    c = load_cycle("eec")
    name, a, b = [s for s in c.segments if s[0] == f"city_highway_{period}"][0]
    veh = load_vehicle("original", {"controller.pedal_exponent": pedal_exponent, "trailer.enabled": True,
                                    "controller.mode": "cd"})
    return simulate(veh, c.slice(a, b, name), soc0=0.95).summary["trace_miss_pct"]


def calibrate_pedal_map(lo=1.0, hi=2.0):
    """Progressive accelerator map exponent k (torque demand = pedal^k x available) such that the
    original driver misses the trace 7.6 % of period 1, as the reference reports for its original
    model. (The thesis driver is insensitive to k.)"""
    f = lambda k: original_period_miss(k) - REFERENCE_ORIGINAL_MISS_PCT[0]  # noqa: E731
    k = brentq(f, lo, hi, xtol=0.01)
    from ..events.eec import run_eec
    # the whole event (every period from where the last left it; period 7 in CS), schedule followed
    m, _ = run_eec("original", {"controller.pedal_exponent": k, "driver.speed_bias_pct": 0.0})
    per = m["trace_miss_pct_per_period"]
    return {"controller.pedal_exponent": k, "original_period_1_miss_pct": f(k) + REFERENCE_ORIGINAL_MISS_PCT[0],
            "original_event_period_1_miss_pct": per[0], "original_event_period_7_miss_pct": per[6],
            "reference_original_miss_pct": REFERENCE_ORIGINAL_MISS_PCT}


# ---- the complete model (pttr): its tuned parameters, reproduced and tabulated ------------------
# `phevsim calibrate pttr` re-runs every tuning below and prints the values found beside the preset's;
# `phevsim calibrate table` prints the table docs/calibration.md carries (tests/calibration/test_calibration.py
# checks the two agree).
CALIBRATED = "pttr"
CD_ENERGY_PARAMETER = "controller.regen_torque_fraction"


def calibrate_launch(vehicle=CALIBRATED, overrides=None):
    """The launches of the complete model: the motor's peak torque (its curve's shape as
    motor_curve_overrides: base speed at 115 kW) to the motor-only 0-60 mph, with the engine off; then the
    engine's torque response time (the lag of its torque's rise, which only the engine's side of the hybrid
    launch has) to the hybrid 0-60 mph."""
    base = dict(overrides or {})
    veh = load_vehicle(vehicle, base)
    if not veh.controller.motor_enabled:
        raise InputError(f"calibrate: vehicle {veh.name!r} has no motor (controller.motor_enabled false)")

    def f_motor(x):
        return zero_to_sixty("motor", {**base, **motor_curve_overrides(x)}, vehicle) - MEASURED_0_60_MOTOR_S
    tq = brentq(f_motor, 300.0, ENVELOPE_PEAK_TORQUE_NM, xtol=0.02)
    curve = motor_curve_overrides(tq)

    def f_hybrid(x):
        return (zero_to_sixty("hybrid", {**base, **curve, "engine.torque_response_s": x}, vehicle)
                - MEASURED_0_60_HYBRID_S)
    tau = brentq(f_hybrid, 0.0, 1.5, xtol=1e-3)
    ov = {**curve, "engine.torque_response_s": tau}
    t_m = zero_to_sixty("motor", {**base, **ov}, vehicle)
    t_h = zero_to_sixty("hybrid", {**base, **ov}, vehicle)
    return {"tuned": ov, "accel_0_60_motor_s": t_m, "accel_0_60_hybrid_s": t_h,
            "motor_residual_pct": 100 * (t_m / MEASURED_0_60_MOTOR_S - 1),
            "hybrid_residual_pct": 100 * (t_h / MEASURED_0_60_HYBRID_S - 1)}


def calibrate_motor_losses(vehicle=CALIBRATED, overrides=None):
    """The motor loss model's iron-loss coefficient that puts the lowest of the dyno's points at the
    measured lower bound of the combined motor + inverter efficiency (80 %), the other loss terms at
    their values; every point must then lie within the measured 80-97 %."""
    lo_eff = MEASURED_DYNO_COMBINED_EFFICIENCY[0]

    def f(k):
        return dyno_point_efficiencies(vehicle, {**(overrides or {}), "motor.iron_loss_coefficient": k})["min"] - lo_eff
    k = brentq(f, 0.0, 0.5, xtol=1e-6)
    d = dyno_point_efficiencies(vehicle, {**(overrides or {}), "motor.iron_loss_coefficient": k})
    return {"motor.iron_loss_coefficient": k, "dyno_min": d["min"], "dyno_max": d["max"]}


def calibrate_cd_energy(vehicle=CALIBRATED, overrides=None, param=CD_ENERGY_PARAMETER, lo=0.0, hi=1.0):
    """``param`` (by default the regeneration's share of the motor's generating torque) that gives the
    measured 523.1 Wh/mi over the CD driving with the trailer."""
    def f(x):
        return cd_wh_per_mi(vehicle, {**(overrides or {}), param: x}) - MEASURED_CD_WH_PER_MI_TRAILER
    f_lo, f_hi = f(lo), f(hi)
    if f_lo * f_hi > 0:   # the figure lies beyond the parameter's range: its nearer bound, the residual shows
        x = lo if abs(f_lo) < abs(f_hi) else hi
    else:
        x = brentq(f, lo, hi, xtol=2e-4)
    return {param: x, "cd_wh_per_mi": f(x) + MEASURED_CD_WH_PER_MI_TRAILER}


# the calibration-set figures the cell capacity moves (the CD energy per mile is their ratio, the range in
# miles the range in km: left out, so that no figure counts twice)
CAPACITY_FIGURES = ("cd_range_km", "cd_cs_switch_time_s", "cd_battery_energy_kwh", "soc_used_period_1_pct",
                    "soc_used_period_2_pct")


def _capacity_figures(m: dict) -> dict:
    """{figure: simulated value or None} of CAPACITY_FIGURES from the E&EC's metrics."""
    soc = list(m.get("soc_used_pct") or []) + [None, None]
    return {"cd_range_km": m["cd_range_km"], "cd_cs_switch_time_s": m["cd_cs_switch_time_s"],
            "cd_battery_energy_kwh": m["cd_battery_energy_kwh"], "soc_used_period_1_pct": soc[0],
            "soc_used_period_2_pct": soc[1]}


def _capacity_residuals(sim: dict) -> dict:
    """{figure: relative residual [%], None where not simulated} of CAPACITY_FIGURES."""
    return {k: (100.0 * (sim[k] / measured.value(k) - 1.0) if sim[k] is not None else None) for k in CAPACITY_FIGURES}


def capacity_figure_residuals(vehicle=CALIBRATED, overrides=None) -> dict:
    """{figure: relative residual [%]} of the E&EC figures the cell capacity moves (CAPACITY_FIGURES)."""
    from ..events.eec import run_eec
    res = _capacity_residuals(_capacity_figures(run_eec(vehicle, overrides)[0]))
    for k, x in res.items():
        if x is None:
            raise InputError(f"calibrate: the E&EC of {str(vehicle)!r} did not reach {measured.figure(k).label} "
                             "(the cell capacity's figures need the CD -> CS switch)")
    return res


def fit_cell_capacity(vehicle=CALIBRATED, overrides=None):
    """The cell capacity [Ah] of the complete model: least squares over the relative residuals of the five
    figures it moves (CAPACITY_FIGURES: the CD range, the switch time, the CD battery energy and the SOC
    used in periods 1 and 2), inside its plausible range. One figure alone would put its whole residual
    on the others: the measured car used 5 % more SOC in period 2 than in period 1 on the same trace, the
    model 1.5 %, and matching the CD energy alone leaves period 2 at -3.7 %."""
    from scipy.optimize import minimize_scalar
    lo, hi = PLAUSIBLE["battery.cell_capacity_ah"]
    seen = {}

    def f(ah):
        r = capacity_figure_residuals(vehicle, {**(overrides or {}), "battery.cell_capacity_ah": ah})
        seen[ah] = r
        return sum(x * x for x in r.values())
    opt = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 0.002})
    ah = float(opt.x)
    res = seen.get(ah) or capacity_figure_residuals(vehicle, {**(overrides or {}), "battery.cell_capacity_ah": ah})
    return {"battery.cell_capacity_ah": ah, "residuals_pct": res}


def calibrate_energy_event(vehicle=CALIBRATED, iterations=2, overrides=None):
    """The CD energy of the event: jointly the trailer's drag area (with/without-trailer ratio), the CD
    energy parameter (523.1 Wh/mi) and the cell capacity (least squares over the five figures it moves:
    fit_cell_capacity), by
    fixed-point iteration, with the event's driver (its speed bias, tuned on thesis:
    `phevsim calibrate eec --vehicle thesis`)."""
    base = dict(overrides or {})
    ov = {}
    for _ in range(iterations):
        ov["trailer.delta_cda_m2"] = calibrate_trailer_drag(vehicle, {**base, **ov})["trailer.delta_cda_m2"]
        ov[CD_ENERGY_PARAMETER] = calibrate_cd_energy(vehicle, {**base, **ov})[CD_ENERGY_PARAMETER]
        ov["battery.cell_capacity_ah"] = fit_cell_capacity(vehicle, {**base, **ov})["battery.cell_capacity_ah"]
    both = {**base, **ov}
    tr = calibrate_trailer_drag(vehicle, both)
    return {"tuned": ov, "trailer_ratio": tr["ratio"], "target_ratio": tr["target_ratio"],
            "cd_wh_per_mi": cd_wh_per_mi(vehicle, both), "no_trailer_wh_per_mi": cd_wh_per_mi(vehicle, both, trailer=False)}


def calibrate_complete(vehicle=CALIBRATED) -> dict:
    """`phevsim calibrate pttr`: every tuning of the complete model, in order (the motor's losses from the
    dyno; the launch; the CD energy of the event), with the values found beside the vehicle's own."""
    veh = load_vehicle(vehicle)
    losses = calibrate_motor_losses(vehicle)
    found = {"motor.iron_loss_coefficient": losses["motor.iron_loss_coefficient"]}
    launch = calibrate_launch(vehicle, found)
    found.update(launch["tuned"])
    energy = calibrate_energy_event(vehicle, overrides=found)
    found.update(energy["tuned"])
    losses = calibrate_motor_losses(vehicle, {k: v for k, v in found.items() if k != "motor.iron_loss_coefficient"})
    found["motor.iron_loss_coefficient"] = losses["motor.iron_loss_coefficient"]   # (its grid follows the curve)
    from ..vehicle.config import _get_path
    shipped = {k: _get_path(veh, k) for k in found}
    return {"vehicle": veh.name, "found": found, "shipped": shipped,
            "difference": {k: found[k] - shipped[k] for k in found},
            "motor_losses": losses, "launch": launch, "energy": energy}


# The tuned-parameter table of the complete model: every parameter tuned against a measured figure (or
# the dyno's range), its value in the preset, its plausible range, the figure, and the result now.
# Ranges are quoted only with their source; otherwise "assumed" with the reasoning.
_DYNO_LO, _DYNO_HI = (100 * x for x in MEASURED_DYNO_COMBINED_EFFICIENCY)
TUNED_TABLE = (
    # (parameter, unit, plausible range, tuned to)  (the range's numbers: PLAUSIBLE below)
    ("motor.iron_loss_coefficient", "W/(rad/s)^1.5",
     "assumed 0.05-0.15: the loss model's iron term, with the copper, windage and (zero) standstill terms at "
     "their values",
     f"the motor dyno: combined motor + inverter efficiency {_DYNO_LO:g}-{_DYNO_HI:g} % at "
     f"{' and '.join(f'{x:g}' for x in DYNO_SPEEDS_RPM)} rpm, {min(DYNO_TORQUES_NM):g}-{max(DYNO_TORQUES_NM):g} N m; "
     f"the lowest point on {_DYNO_LO:g} %"),
    ("motor.peak_torque_nm", "N m",
     "at most 428 N m: the motor family's 335 N m (90 mm stack) in proportion to the 115 mm stack; base speed "
     "follows at the inverter's 115 kW",
     f"0-60 mph, motor only: {MEASURED_0_60_MOTOR_S:g} s"),
    ("engine.torque_response_s", "s",
     "assumed 0.05-0.5 s: intake filling over a few engine cycles, the throttle's travel and a production "
     "calibration's tip-in torque ramp",
     f"0-60 mph, hybrid (sport mode): {MEASURED_0_60_HYBRID_S:g} s"),
    ("controller.regen_torque_fraction", "-",
     "0-1 (0: no regenerative braking; 1: the motor's whole generating curve first)",
     f"battery energy over the CD driving with the trailer: {MEASURED_CD_WH_PER_MI_TRAILER:g} Wh/mi"),
    ("trailer.delta_cda_m2", "m²",
     "assumed 0.1-0.6 m²: a small enclosed trailer behind a sedan",
     f"CD energy with / without the trailer on the same driving: {MEASURED_CD_WH_PER_MI_TRAILER:g} / "
     f"{PROJECTED_CD_WH_PER_MI_NO_TRAILER:g} = {MEASURED_CD_WH_PER_MI_TRAILER / PROJECTED_CD_WH_PER_MI_NO_TRAILER:.4f}"),
    ("battery.cell_capacity_ah", "Ah",
     "assumed 20.0-21.0 Ah: the cells' nominal 20 Ah, fresh cells up to 5 % above it",
     "least squares over the five E&EC figures it moves: the CD range, the CD -> CS switch time, the battery "
     "energy over the CD phase and the SOC used in periods 1 and 2 (residuals in this order in the result)"),
)
PLAUSIBLE = {"motor.iron_loss_coefficient": (0.05, 0.15), "motor.peak_torque_nm": (300.0, 428.0),
             "engine.torque_response_s": (0.05, 0.5), "controller.regen_torque_fraction": (0.0, 1.0),
             "trailer.delta_cda_m2": (0.1, 0.6), "battery.cell_capacity_ah": (20.0, 21.0)}
# what the complete model assumes instead of tuning (value from the preset, the reasoning)
ASSUMED_TABLE = (
    ("chassis.parasitic_drag_n", "N",
     "brake pads' residual drag (4 x 2-4 N m), wheel bearings (4 x 0.3-0.5 N m), the idle front transmission's "
     "spin (1-3 N m at its output) and the rear reducer's and differential's churning (1-2 N m): 35-85 N at the "
     "tyres, its upper end (the data fix only its sum with the regeneration; docs: the energy gap)"),
    ("traction.slip_stiffness", "-", "brush-model tyres at their peak force at 10-20 % slip: 3 mu / s_peak = 13-27"),
    ("torque_converter.coast_capacity_factor", "-", "a coast coupling passes less than the drive direction at the "
     "same slip (stator freewheeling, flow reversed)"),
    ("battery.ocv_step_v", "V", "the step between LFP/graphite's plateaus, 20-50 mV"),
    ("battery.bus_resistance_ohm", "ohm", "2 x 2.5 m of 50 mm² copper (1.7 milliohm), two contactors, the fuse "
     "and the connectors (about 2 milliohm)"),
    ("traction.pitch_gradient_deg_per_g", "deg/g", "a mid-size sedan's body pitch, 1.5-3 deg/g"),
    ("motor.constant_loss_w", "W", "a permanent-magnet machine at standstill without current loses nothing"),
)
# tuned on thesis (the reference model) and kept by the complete model
INHERITED_TABLE = (
    ("transmission.shift_torque_cut", "-", "thesis's hybrid 0-60 mph (at the top of the 30-90 % range)"),
    ("controller.pedal_exponent", "-", "the reference's original model's 7.6 % trace miss (a model figure, not the car's)"),
    ("brakes.pedal_free_travel", "-", "the reference's original model's 0.7 mph creep (a model figure)"),
    ("thermal.scavenge_pump_duty", "-", "the pump's minimum PWM, 10 %"),
)


def _fmt(x, nd=4):
    if x is None:
        return "-"
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return str(x)
    return f"{x:.{nd}g}"


def _capacity_result(m: dict):
    """The cell capacity's row: its five figures' residuals, and the largest of them as the residual."""
    sim = _capacity_figures(m)
    res = _capacity_residuals(sim)
    worst = max((x for x in res.values() if x is not None), key=abs, default=None)   # signed, the largest in size
    shown = " / ".join("n/a" if x is None else f"{x:+.1f} %" for x in res.values())
    return ({k: measured.value(k) for k in CAPACITY_FIGURES}, sim, shown, worst, "% (largest)")


def tuned_parameter_rows(vehicle=CALIBRATED) -> list[dict]:
    """The tuned parameters of ``vehicle`` (the complete model): name, value, unit, plausible range, the
    figure tuned to, its measured target, the simulated result now and the residual."""
    from ..vehicle.config import _get_path
    from ..events.eec import EEC_DRIVER_SPEED_BIAS_PCT, EVENT_SCHEDULE_MI, MEASURED_DISTANCE_MI, run_eec
    veh = load_vehicle(vehicle)
    dyno = dyno_point_efficiencies(vehicle)
    t_m = zero_to_sixty("motor", {}, vehicle)
    t_h = zero_to_sixty("hybrid", {}, vehicle)
    w_t = cd_wh_per_mi(vehicle)
    w_nt = cd_wh_per_mi(vehicle, trailer=False)
    m, _ = run_eec(vehicle)
    results = {
        "motor.iron_loss_coefficient": (MEASURED_DYNO_COMBINED_EFFICIENCY[0], dyno["min"],
                                        f"{100 * dyno['min']:.1f} % lowest, {100 * dyno['max']:.1f} % highest",
                                        100 * (dyno["min"] - MEASURED_DYNO_COMBINED_EFFICIENCY[0]), "points"),
        "motor.peak_torque_nm": (MEASURED_0_60_MOTOR_S, t_m, f"{t_m:.2f} s", 100 * (t_m / MEASURED_0_60_MOTOR_S - 1), "%"),
        "engine.torque_response_s": (MEASURED_0_60_HYBRID_S, t_h, f"{t_h:.2f} s", 100 * (t_h / MEASURED_0_60_HYBRID_S - 1), "%"),
        "controller.regen_torque_fraction": (MEASURED_CD_WH_PER_MI_TRAILER, w_t, f"{w_t:.1f} Wh/mi",
                                             100 * (w_t / MEASURED_CD_WH_PER_MI_TRAILER - 1), "%"),
        "trailer.delta_cda_m2": (MEASURED_CD_WH_PER_MI_TRAILER / PROJECTED_CD_WH_PER_MI_NO_TRAILER, w_t / w_nt,
                                 f"{w_t / w_nt:.4f} ({w_nt:.1f} Wh/mi without)",
                                 100 * (w_t / w_nt / (MEASURED_CD_WH_PER_MI_TRAILER / PROJECTED_CD_WH_PER_MI_NO_TRAILER) - 1), "%"),
        "battery.cell_capacity_ah": _capacity_result(m),
    }
    rows = []
    for path, unit, plausible, figure in TUNED_TABLE:
        target, sim, shown, res, res_unit = results[path]
        rows.append({"parameter": path, "value": _get_path(veh, path), "unit": unit, "kind": "tuned",
                     "plausible_range": plausible, "tuned_to": figure, "target": target, "simulated": sim,
                     "result": shown, "residual": res, "residual_unit": res_unit})
    rows.append({"parameter": "driver.speed_bias_pct (the event's driver, eec.EEC_DRIVER_SPEED_BIAS_PCT)",
                 "value": EEC_DRIVER_SPEED_BIAS_PCT, "unit": "%", "kind": "tuned on thesis",
                 "plausible_range": "within the 2 mph trace band (at most -2.8 % at 70 mph)",
                 "tuned_to": f"distance driven on the event: {MEASURED_DISTANCE_MI:g} of its {EVENT_SCHEDULE_MI:g} "
                             "scheduled miles (on thesis)",
                 "target": MEASURED_DISTANCE_MI, "simulated": m["distance_mi"], "result": f"{m['distance_mi']:.2f} mi",
                 "residual": 100 * (m["distance_mi"] / MEASURED_DISTANCE_MI - 1), "residual_unit": "%"})
    for path, unit, why in ASSUMED_TABLE:
        rows.append({"parameter": path, "value": _get_path(veh, path), "unit": unit, "kind": "assumed",
                     "plausible_range": why, "tuned_to": None, "target": None, "simulated": None, "result": None,
                     "residual": None, "residual_unit": None})
    for path, unit, why in INHERITED_TABLE:
        rows.append({"parameter": path, "value": _get_path(veh, path), "unit": unit, "kind": "inherited",
                     "plausible_range": None, "tuned_to": why, "target": None, "simulated": None, "result": None,
                     "residual": None, "residual_unit": None})
    return rows


def tuned_parameter_table(vehicle=CALIBRATED) -> str:
    """The Markdown table of :func:`tuned_parameter_rows` (docs/calibration.md carries it as printed)."""
    rows = tuned_parameter_rows(vehicle)
    out = ["| parameter | value | plausible range | tuned to | result | residual |", "|---|---|---|---|---|---|"]
    for r in rows:
        if r["kind"] in ("tuned", "tuned on thesis"):
            res = f"{0.0 if abs(r['residual']) < 0.005 else r['residual']:+.2f} {r['residual_unit']}"
            out.append(f"| `{r['parameter']}` ({r['kind']}) | {_fmt(r['value'])} {r['unit']} | {r['plausible_range']} | "
                       f"{r['tuned_to']} | {r['result']} | {res} |")
    out += ["", "| assumed, not tuned | value | why |", "|---|---|---|"]
    for r in rows:
        if r["kind"] == "assumed":
            out.append(f"| `{r['parameter']}` | {_fmt(r['value'])} {r['unit']} | {r['plausible_range']} |")
    out += ["", "| inherited from thesis | value | tuned there to |", "|---|---|---|"]
    for r in rows:
        if r["kind"] == "inherited":
            out.append(f"| `{r['parameter']}` | {_fmt(r['value'])} {r['unit']} | {r['tuned_to']} |")
    return "\n".join(out) + "\n"
