"""Plots of a simulation result (matplotlib, no screen needed).

Every figure is written atomically (phevsim.reporting.atomic). Integer channels (gear, mode, motor available) get
integer axes with their meanings as tick labels; the performance events are shaded and labelled; the
engine's operating points lie over its brake-efficiency contours (the fuel map) and the motor's over its
efficiency contours; a vehicle without a motor gets no motor panel or line, and a run in which the
gearbox never engages (motor only) no gear panel.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..components import engine as engine_mod  # noqa: E402
from ..components import motor as motor_mod  # noqa: E402
from ..units import RPM_TO_RADPS  # noqa: E402

ENGINE_EFF_LEVELS = (0.10, 0.15, 0.20, 0.25, 0.28, 0.31, 0.33, 0.35)
MOTOR_EFF_LEVELS = (0.50, 0.60, 0.70, 0.80, 0.85, 0.90, 0.93, 0.95)
EVENT_BANDS = (("accel_0_60", "C2", "0-60 mph"), ("accel_50_70", "C1", "50-70 mph"), ("braking", "C3", "60-0 mph"))


def _save(fig, path, dpi=110):
    """Write the figure atomically (phevsim.reporting.atomic): an interrupted save leaves an earlier file whole."""
    from .atomic import atomic_path
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".").lower() or "png")
    finally:
        plt.close(fig)
    return path


def has_motor(cfg) -> bool:
    return bool(cfg.controller.motor_enabled)


def integer_axis(ax, values, labels: dict | None = None):
    """Whole-number ticks over the values' range, with their meanings as labels where given."""
    v = np.asarray(values)
    lo, hi = (int(np.nanmin(v)), int(np.nanmax(v))) if v.size else (0, 1)
    ticks = list(range(lo, max(hi, lo + 1) + 1))
    ax.set_yticks(ticks)
    if labels:
        ax.set_yticklabels([labels.get(k, str(k)) for k in ticks])
    ax.yaxis.set_major_locator(matplotlib.ticker.FixedLocator(ticks))
    ax.set_ylim(lo - 0.4, max(hi, lo + 1) + 0.4)


def engine_map_axes(ax, cfg, df=None):
    """The engine's full-load curve over its brake-efficiency contours (power / fuel power of the fuel
    map), and the operating points of ``df`` while the engine runs."""
    e = cfg.engine
    rpm = np.linspace(e.idle_speed_rpm, e.max_speed_rpm, 120)
    wot = engine_mod.wot_torque_curve_nm(e, rpm)
    tq = np.linspace(1.0, float(np.max(wot)), 100)
    R, T = np.meshgrid(rpm, tq)
    fuel_w = engine_mod.fuel_map_model(e, R, T) * e.fuel.lower_heating_value_j_per_kg
    with np.errstate(invalid="ignore", divide="ignore"):
        eff = np.where(fuel_w > 0, T * R * RPM_TO_RADPS / fuel_w, np.nan)
    eff[T > np.interp(R, rpm, wot)] = np.nan
    cs = ax.contour(R, T, eff, levels=ENGINE_EFF_LEVELS, colors="0.6", linewidths=0.6)
    ax.clabel(cs, fmt=lambda x: f"{100 * x:.0f} %", fontsize=7)
    ax.plot(rpm, wot, "k", lw=1, label="full load")
    if df is not None:
        on = df.engine_on > 0
        ax.scatter(df.engine_speed_rpm[on], df.engine_torque_nm[on], s=2, alpha=0.4, c="C1", zorder=3)
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("engine torque [N m]")


def motor_map_axes(ax, cfg, df=None):
    """The motor's peak torque curve (both quadrants) over its efficiency contours, and the operating points."""
    m = cfg.motor
    rpm = np.linspace(1.0, m.max_speed_rpm, 150)
    tmax = motor_mod.peak_torque_curve_nm(m, rpm)
    tq = np.linspace(-float(tmax.max()), float(tmax.max()), 120)
    R, T = np.meshgrid(rpm, tq)
    eff = motor_mod.efficiency_map(m, R * RPM_TO_RADPS, T)
    eff = np.where(np.abs(T) <= np.interp(R, rpm, tmax), eff, np.nan)
    cs = ax.contour(R, T, eff, levels=MOTOR_EFF_LEVELS, colors="0.6", linewidths=0.6)
    ax.clabel(cs, fmt=lambda x: f"{100 * x:.0f} %", fontsize=7)
    ax.plot(rpm, tmax, "k", lw=1)
    ax.plot(rpm, -tmax, "k", lw=1)
    if df is not None:
        ax.scatter(df.motor_speed_rpm, df.motor_torque_nm, s=2, alpha=0.4, zorder=3)
    ax.set_xlabel("motor speed [rpm]")
    ax.set_ylabel("motor torque [N m]")


def plot_run(result, path: str | Path):
    """Speed vs target, pedals, SOC, gear and mode, and the engine and motor operating points over their
    limit curves and efficiency contours."""
    df = result.timeseries
    cfg = result.vehicle
    motor = has_motor(cfg)
    fig = plt.figure(figsize=(13, 12), constrained_layout=True)
    gs = fig.add_gridspec(5, 2)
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
    ax = fig.add_subplot(gs[3, 0])
    ax.step(df.time_s, df.gear, "k", where="post", lw=0.8)
    integer_axis(ax, df.gear, {0: "N"})
    ax.set_ylabel("gear")
    ax.set_xlabel("time [s]")
    ax = fig.add_subplot(gs[3, 1])
    ax.step(df.time_s, df["mode"], "k", where="post", lw=0.8)
    integer_axis(ax, [0, 1], {0: "CD", 1: "CS"})
    ax.set_ylabel("mode")
    ax.set_xlabel("time [s]")
    if motor:
        motor_map_axes(fig.add_subplot(gs[4, 0]), cfg, df)
        fig.axes[-1].set_title("motor operating points and efficiency")
        ax = fig.add_subplot(gs[4, 1])
    else:
        ax = fig.add_subplot(gs[4, :])
    engine_map_axes(ax, cfg, df)
    on = df.engine_on > 0
    ax.set_title("engine operating points and brake efficiency" + ("" if on.any() else " (engine off: CD)"))
    return _save(fig, path)


def plot_performance(result, figs: dict, path: str | Path):
    """Target and simulated speed with the events shaded and labelled, both pedals, engine (and motor)
    torque and speed, and the gear (left out when the gearbox never engages, as motor only)."""
    df = result.timeseries
    motor = has_motor(result.vehicle) and float(np.abs(df.motor_torque_nm).max()) > 0
    geared = bool((df.gear > 0).any())
    n = 5 if geared else 4
    fig, axs = plt.subplots(n, 1, figsize=(12, 2.6 * n + 0.5), sharex=True, constrained_layout=True)
    axs[0].plot(df.time_s, df.target_speed_mph, "k--", lw=1, label="target")
    axs[0].plot(df.time_s, df.speed_mph, "C0", lw=1.2, label="simulated")
    top = float(max(df.speed_mph.max(), df.target_speed_mph.max()))
    for key, c, label in EVENT_BANDS:
        a, b = figs.get(f"{key}_start_s"), figs.get(f"{key}_end_s")
        if a is not None and b is not None:
            axs[0].axvspan(a, b, color=c, alpha=0.15, label=label)
            axs[0].text(0.5 * (a + b), 1.02 * top, label, ha="center", va="bottom", fontsize=8, color=c)

    def shown(key, nd, unit):
        v = figs.get(key)
        return "not reached" if v is None else f"{v:.{nd}f} {unit}"
    title = (f"{result.vehicle.name}, {figs.get('mode')}: 0-60 {shown('accel_0_60_mph_s', 2, 's')}, "
             f"50-70 {shown('accel_50_70_mph_s', 2, 's')}, 60-0 {shown('braking_60_0_mph_m', 1, 'm')}")
    axs[0].set_title(title)
    axs[0].set_ylabel("speed [mph]")
    axs[0].set_ylim(top=1.12 * top)
    axs[0].legend(loc="upper right", fontsize=8)
    axs[1].plot(df.time_s, df.accel_pedal, "C2", label="accelerator")
    axs[1].plot(df.time_s, df.brake_pedal, "C3", label="brake")
    axs[1].set_ylabel("pedal [-]")
    axs[1].legend(loc="upper right")
    engine_used = bool((df.engine_on > 0).any())
    for ax, col, unit in ((axs[2], "torque_nm", "torque [N m]"), (axs[3], "speed_rpm", "speed [rpm]")):
        if engine_used:
            ax.plot(df.time_s, df[f"engine_{col}"], "C1", label="engine")
        if motor:
            ax.plot(df.time_s, df[f"motor_{col}"], "C0", label="motor")
        ax.set_ylabel(unit)
        ax.legend(loc="upper right")
    if geared:
        axs[4].step(df.time_s, df.gear, "k", where="post")
        integer_axis(axs[4], df.gear, {0: "N"})
        axs[4].set_ylabel("gear")
    axs[-1].set_xlabel("time [s]")
    return _save(fig, path)


def plot_eec(result, metrics: dict, path: str | Path):
    """Speed (segments marked), SOC, mode and motor availability (integer axes), engine and motor power,
    temperatures over the whole event; a vehicle without a motor has no motor lines."""
    df = result.timeseries
    motor = has_motor(result.vehicle)
    fig, axs = plt.subplots(5, 1, figsize=(14, 13), sharex=True, constrained_layout=True)
    axs[0].plot(df.time_s, df.target_speed_mph, "k", lw=0.5, label="target")
    axs[0].plot(df.time_s, df.speed_mph, "C0", lw=0.5, label="simulated")
    axs[0].set_ylabel("speed [mph]")
    cs = metrics.get("cs_fuel_lge_per_100km")
    axs[0].set_title(f"E&EC: {result.vehicle.name}, CD range {metrics['cd_range_km']:.1f} km, "
                     f"CS fuel {'-' if cs is None else f'{cs:.2f}'} Lge/100 km")
    axs[0].legend(loc="upper right")
    top = float(df.target_speed_mph.max())
    for name, a, b in result.cycle.segments:
        axs[0].axvline(a, color="0.7", lw=0.5)
        axs[0].text(0.5 * (a + b), 1.01 * top, name.replace("city_highway_", "period "), ha="center",
                    va="bottom", fontsize=7, color="0.4")
    axs[0].set_ylim(top=1.1 * top)
    axs[1].plot(df.time_s, 100 * df.soc, "C4")
    axs[1].set_ylabel("SOC [%]")
    axs[2].step(df.time_s, df["mode"], "k", where="post", label="mode")
    if motor:
        axs[2].step(df.time_s, df.motor_available + 2, "C3", where="post", label="motor")
        integer_axis(axs[2], [0, 3], {0: "CD", 1: "CS", 2: "motor off", 3: "motor on"})
    else:
        integer_axis(axs[2], [0, 1], {0: "CD", 1: "CS"})
    axs[2].set_ylabel("mode")
    axs[3].plot(df.time_s, df.engine_power_kw, "C1", lw=0.5, label="engine")
    if motor:
        axs[3].plot(df.time_s, df.motor_mech_power_kw, "C0", lw=0.5, label="motor")
    axs[3].set_ylabel("power [kW]")
    axs[3].legend(loc="upper right")
    if motor:
        axs[4].plot(df.time_s, df.motor_temp_c, "C3", label="motor")
        axs[4].plot(df.time_s, df.inverter_temp_c, "C1", label="inverter")
    axs[4].plot(df.time_s, df.coolant_temp_c, "C0", label="coolant")
    axs[4].set_ylabel("temperature [°C]")
    axs[4].set_xlabel("time [s]")
    axs[4].legend(loc="upper right")
    return _save(fig, path, dpi=100)
