"""Plots of a simulation result (matplotlib, no screen needed)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .components import engine as engine_mod  # noqa: E402
from .components import motor as motor_mod  # noqa: E402


def _save(fig, path, dpi=110):
    """Write the figure atomically (phevsim.atomic): an interrupted save leaves an earlier file whole."""
    from .atomic import atomic_path
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".").lower() or "png")
    finally:
        plt.close(fig)
    return path


def plot_run(result, path: str | Path):
    """Speed vs target, pedals, SOC, and engine/motor operating points over their limit curves."""
    df = result.timeseries
    cfg = result.vehicle
    fig = plt.figure(figsize=(13, 10), constrained_layout=True)
    gs = fig.add_gridspec(4, 2)
    ax = fig.add_subplot(gs[0, :])
    ax.plot(df.time_s, df.target_speed_mph, "k--", lw=1, label="target")
    ax.plot(df.time_s, df.speed_mph, "C0", lw=1, label="simulated")
    ax.set_ylabel("speed [mph]")
    ax.set_title(f"{cfg.name} on {result.cycle.name}: trace miss {result.summary['trace_miss_pct']:.2f} %")
    ax.legend(loc="upper right")
    ax = fig.add_subplot(gs[1, :])
    ax.plot(df.time_s, df.accel_pedal, "C2", lw=1, label="accelerator")
    ax.plot(df.time_s, -df.brake_pedal, "C3", lw=1, label="brake (negative)")
    ax.set_ylabel("pedal [-]")
    ax.legend(loc="upper right")
    ax = fig.add_subplot(gs[2, :])
    ax.plot(df.time_s, 100 * df.soc, "C4", lw=1)
    ax.set_ylabel("SOC [%]")
    ax.set_xlabel("time [s]")
    ax = fig.add_subplot(gs[3, 0])
    rpm = np.linspace(0, cfg.motor.max_speed_rpm, 300)
    tmax = motor_mod.peak_torque_curve_nm(cfg.motor, rpm)
    ax.plot(rpm, tmax, "k", lw=1)
    ax.plot(rpm, -tmax, "k", lw=1)
    ax.scatter(df.motor_speed_rpm, df.motor_torque_nm, s=2, alpha=0.4)
    ax.set_xlabel("motor speed [rpm]")
    ax.set_ylabel("motor torque [N m]")
    ax.set_title("motor operating points")
    ax = fig.add_subplot(gs[3, 1])
    rpm = np.linspace(cfg.engine.idle_speed_rpm, cfg.engine.max_speed_rpm, 200)
    ax.plot(rpm, engine_mod.wot_torque_curve_nm(cfg.engine, rpm), "k", lw=1)
    on = df.engine_on > 0
    ax.scatter(df.engine_speed_rpm[on], df.engine_torque_nm[on], s=2, alpha=0.4, c="C1")
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("engine torque [N m]")
    ax.set_title("engine operating points" + ("" if on.any() else " (engine off: CD)"))
    return _save(fig, path)


def plot_performance(result, figs: dict, path: str | Path):
    """Target and simulated speed, both pedals, engine and motor torque and speed, gear."""
    df = result.timeseries
    fig, axs = plt.subplots(5, 1, figsize=(12, 13), sharex=True, constrained_layout=True)
    axs[0].plot(df.time_s, df.target_speed_mph, "k--", lw=1, label="target")
    axs[0].plot(df.time_s, df.speed_mph, "C0", lw=1.2, label="simulated")
    for key, c in (("accel_0_60", "C2"), ("accel_50_70", "C1"), ("braking", "C3")):
        a, b = figs.get(f"{key}_start_s"), figs.get(f"{key}_end_s")
        if a is not None and b is not None:
            axs[0].axvspan(a, b, color=c, alpha=0.15)
    def shown(key, nd, unit):
        v = figs.get(key)
        return "not reached" if v is None else f"{v:.{nd}f} {unit}"
    title = (f"{result.vehicle.name}, {figs.get('mode')}: 0-60 {shown('accel_0_60_mph_s', 2, 's')}, "
             f"50-70 {shown('accel_50_70_mph_s', 2, 's')}, 60-0 {shown('braking_60_0_mph_m', 1, 'm')}")
    axs[0].set_title(title)
    axs[0].set_ylabel("speed [mph]")
    axs[0].legend(loc="upper right")
    axs[1].plot(df.time_s, df.accel_pedal, "C2", label="accelerator")
    axs[1].plot(df.time_s, df.brake_pedal, "C3", label="brake")
    axs[1].set_ylabel("pedal [-]")
    axs[1].legend(loc="upper right")
    axs[2].plot(df.time_s, df.engine_torque_nm, "C1", label="engine")
    axs[2].plot(df.time_s, df.motor_torque_nm, "C0", label="motor")
    axs[2].set_ylabel("torque [N m]")
    axs[2].legend(loc="upper right")
    axs[3].plot(df.time_s, df.engine_speed_rpm, "C1", label="engine")
    axs[3].plot(df.time_s, df.motor_speed_rpm, "C0", label="motor")
    axs[3].set_ylabel("speed [rpm]")
    axs[3].legend(loc="upper right")
    axs[4].step(df.time_s, df.gear, "k", where="post")
    axs[4].set_ylabel("gear")
    axs[4].set_xlabel("time [s]")
    return _save(fig, path)


def plot_eec(result, metrics: dict, path: str | Path):
    """Speed, SOC, mode, engine and motor power, temperatures over the whole event."""
    df = result.timeseries
    fig, axs = plt.subplots(5, 1, figsize=(14, 13), sharex=True, constrained_layout=True)
    axs[0].plot(df.time_s, df.target_speed_mph, "k", lw=0.5, label="target")
    axs[0].plot(df.time_s, df.speed_mph, "C0", lw=0.5, label="simulated")
    axs[0].set_ylabel("speed [mph]")
    axs[0].set_title(f"E&EC: {result.vehicle.name}, CD range {metrics['cd_range_km']:.1f} km, "
                     f"CS fuel {metrics['cs_fuel_lge_per_100km'] or float('nan'):.2f} Lge/100 km")
    axs[0].legend(loc="upper right")
    for name, a, b in result.cycle.segments:
        axs[0].axvline(a, color="0.7", lw=0.5)
    axs[1].plot(df.time_s, 100 * df.soc, "C4")
    axs[1].set_ylabel("SOC [%]")
    axs[2].step(df.time_s, df["mode"], "k", where="post", label="mode (0 CD, 1 CS)")
    axs[2].step(df.time_s, df.motor_available, "C3", where="post", label="motor available")
    axs[2].set_ylabel("mode")
    axs[2].legend(loc="upper right")
    axs[3].plot(df.time_s, df.engine_power_kw, "C1", lw=0.5, label="engine")
    axs[3].plot(df.time_s, df.motor_mech_power_kw, "C0", lw=0.5, label="motor")
    axs[3].set_ylabel("power [kW]")
    axs[3].legend(loc="upper right")
    axs[4].plot(df.time_s, df.motor_temp_c, "C3", label="motor")
    axs[4].plot(df.time_s, df.inverter_temp_c, "C1", label="inverter")
    axs[4].plot(df.time_s, df.coolant_temp_c, "C0", label="coolant")
    axs[4].set_ylabel("temperature [°C]")
    axs[4].set_xlabel("time [s]")
    axs[4].legend(loc="upper right")
    return _save(fig, path, dpi=100)
