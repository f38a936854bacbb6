"""Calibration of uncertain parameters against the measured figures of SPEC §12.

Every tuned value in the presets comes from a function here, which prints the figure, the value
found and the residual; ``phevsim calibrate performance|eec`` runs them. The tuned values are then
written into the preset data by hand (with the residual in docs/calibration.md), so a run never
depends on an optimiser.
"""
from __future__ import annotations

from scipy.optimize import brentq

from .performance import run_performance

MEASURED_0_60_MOTOR_S = 11.3
MEASURED_0_60_HYBRID_S = 6.4
MOTOR_POWER_KW = 115.0
ENVELOPE_PEAK_TORQUE_NM = 335.0 * 115.0 / 90.0   # HVH250 90 mm stack scaled to the 115 mm stack


def motor_curve_overrides(peak_torque_nm: float) -> dict:
    """The calibrated curve's shape: constant torque to base speed = P_max / T_peak, then constant
    115 kW (the inverter limit)."""
    return {"motor.peak_torque_nm": peak_torque_nm,
            "motor.base_speed_rpm": MOTOR_POWER_KW * 1e3 / peak_torque_nm * 60 / (2 * 3.141592653589793),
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


def calibrate_launch_speed(motor_overrides: dict, vehicle="thesis", lo=800.0, hi=3000.0):
    def f(rpm):
        return zero_to_sixty("hybrid", {**motor_overrides, "engine.launch_speed_rpm": rpm}, vehicle) \
            - MEASURED_0_60_HYBRID_S
    if f(lo) * f(hi) > 0:
        return {"launch_speed_rpm": None, "note": "no launch speed in range reaches the measured figure",
                "at_lo": f(lo) + MEASURED_0_60_HYBRID_S, "at_hi": f(hi) + MEASURED_0_60_HYBRID_S}
    rpm = brentq(f, lo, hi, xtol=5.0)
    t = zero_to_sixty("hybrid", {**motor_overrides, "engine.launch_speed_rpm": rpm}, vehicle)
    return {"launch_speed_rpm": rpm, "accel_0_60_hybrid_s": t, "residual_s": t - MEASURED_0_60_HYBRID_S}


def calibrate_performance(vehicle="thesis"):
    """Tune the motor peak torque (base speed follows at 115 kW) to the motor-only 0-60 mph, then
    report the hybrid 0-60 mph that the engine side gives with the shift execution and launch speed
    of the preset (shift torque cut and launch speed were set by hand at the ends of their plausible
    ranges, see docs/calibration.md, because no launch speed reaches 6.4 s)."""
    m = calibrate_motor_curve(vehicle)
    ov = {k: v for k, v in m.items() if k.startswith("motor.")}
    t_h = zero_to_sixty("hybrid", ov, vehicle)
    return {"motor": m, "hybrid": {"accel_0_60_hybrid_s": t_h, "measured_s": MEASURED_0_60_HYBRID_S,
                                   "residual_s": t_h - MEASURED_0_60_HYBRID_S,
                                   "residual_pct": 100 * (t_h / MEASURED_0_60_HYBRID_S - 1)}}
