"""The GUI's interactive figures (plotly), built from a run's time series, audit and vehicle.

Long runs stay fluid: every line is reduced for the view by min-max decimation (each of
:data:`VIEW_BUCKETS` buckets of the visible time range keeps its lowest and highest sample, so peaks
are never lost) and drawn with WebGL (``Scattergl``); zooming asks the server for the samples of the
new range. Operating points are shown as a density (seconds spent per speed-torque cell) over the
engine's fuel map and the motor's efficiency map with their limit curves.
"""
from __future__ import annotations

import math

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ..components import engine as engine_mod
from ..components import motor as motor_mod
from ..units import MPH_TO_MPS, RPM_TO_RADPS

VIEW_BUCKETS = 1500          # min-max buckets per line for the visible range (3000 points at most)
TRACE_MISS_MPH = 2.0         # the summary's trace-miss band
COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf")
EVENT_COLORS = ("rgba(44,160,44,0.25)", "rgba(255,127,14,0.25)", "rgba(148,103,189,0.28)")
FONT = dict(family="Helvetica, Arial, sans-serif", size=12)

# channel -> (label, unit) for the axes; the rest show their column name
CHANNEL_LABELS = {
    "speed_mph": ("speed", "mph"), "target_speed_mph": ("target speed", "mph"), "speed_mps": ("speed", "m/s"),
    "soc": ("SOC", "-"), "accel_pedal": ("accelerator", "-"), "brake_pedal": ("brake", "-"),
    "engine_power_kw": ("engine power", "kW"), "motor_mech_power_kw": ("motor power", "kW"),
    "battery_power_kw": ("battery power", "kW"), "engine_speed_rpm": ("engine speed", "rpm"),
    "motor_speed_rpm": ("motor speed", "rpm"), "engine_torque_nm": ("engine torque", "N m"),
    "motor_torque_nm": ("motor torque", "N m"), "gear": ("gear", "-"), "mode": ("mode (0 CD, 1 CS)", "-"),
}


def _layout(fig, height=None, title=None, **kw):
    fig.update_layout(template="plotly_white", font=FONT, margin=dict(l=60, r=20, t=72 if title else 36, b=40),
                      legend=dict(orientation="h", yanchor="bottom", y=1.0, xanchor="right", x=1),
                      title=dict(text=title, x=0.01, y=0.995, yanchor="top", font=dict(size=14)) if title else None,
                      **kw)
    if height:
        fig.update_layout(height=height)
    return fig


def empty(message: str, height=300) -> go.Figure:
    fig = go.Figure()
    fig.add_annotation(text=message, showarrow=False, x=0.5, y=0.5, xref="paper", yref="paper",
                       font=dict(size=14, color="#666"))
    fig.update_xaxes(visible=False)
    fig.update_yaxes(visible=False)
    return _layout(fig, height)


# ------------------------------------------------------------------------------------------ decimation

def minmax_decimate(x: np.ndarray, y: np.ndarray, n_buckets: int = VIEW_BUCKETS, x_range=None):
    """The samples of (x, y) to draw: inside ``x_range`` (sorted x; with one sample beyond each end so
    the line reaches the edges), and when more than ``2 n_buckets`` remain, the lowest and the highest
    sample of each of ``n_buckets`` equal buckets, in time order (NaN samples are kept out of the
    extremes). Returns (x, y) views or copies; at most ``2 n_buckets + 2`` points."""
    x = np.asarray(x)
    y = np.asarray(y)
    if x_range is not None and len(x):
        lo, hi = x_range
        i0 = max(int(np.searchsorted(x, lo, side="left")) - 1, 0)
        i1 = min(int(np.searchsorted(x, hi, side="right")) + 1, len(x))
        x, y = x[i0:i1], y[i0:i1]
    n = len(x)
    if n <= 2 * n_buckets + 2:
        return x, y
    k = n // n_buckets
    m = k * n_buckets
    yy = y[:m].astype(float).reshape(n_buckets, k)
    nan = np.isnan(yy)
    imin = np.argmin(np.where(nan, np.inf, yy), axis=1)
    imax = np.argmax(np.where(nan, -np.inf, yy), axis=1)
    base = np.arange(n_buckets) * k
    idx = np.concatenate([base + np.minimum(imin, imax), base + np.maximum(imin, imax)])
    idx = np.unique(np.concatenate([[0], idx, [n - 1]]))
    return x[idx], y[idx]


def x_range_from_relayout(relayout) -> tuple[float, float] | None:
    """The x range a zoom or pan set (any of the linked x axes), or None for autorange / no change."""
    if not relayout:
        return None
    for key, val in relayout.items():
        if key.startswith("xaxis") and key.endswith(".autorange") and val:
            return None
    lo = hi = None
    for key, val in relayout.items():
        if key.startswith("xaxis") and key.endswith(".range[0]"):
            lo = val
        elif key.startswith("xaxis") and key.endswith(".range[1]"):
            hi = val
        elif key.startswith("xaxis") and key.endswith(".range") and isinstance(val, (list, tuple)) and len(val) == 2:
            lo, hi = val
    try:
        if lo is not None and hi is not None and float(hi) > float(lo):
            return float(lo), float(hi)
    except (TypeError, ValueError):
        pass
    return None


def _line(df, col, x_range, name, color, dash=None, width=1.2, showlegend=True, legendgroup=None):
    x, y = minmax_decimate(df["time_s"].to_numpy(), df[col].to_numpy(), x_range=x_range)
    return go.Scattergl(x=x, y=y, name=name, mode="lines", line=dict(color=color, width=width, dash=dash),
                        showlegend=showlegend, legendgroup=legendgroup)


def axis_title(col: str) -> str:
    label, unit = CHANNEL_LABELS.get(col, (col, None))
    if unit is None:
        from ..core.schema import unit_of
        unit = unit_of(col)
    return f"{label} [{unit}]" if unit and unit != "-" else label


# ------------------------------------------------------------------------------------------ time series

def timeseries(runs, channels, x_range=None, title=None) -> go.Figure:
    """One row per channel, one line per run (``runs``: [(label, DataFrame)]), linked time axes."""
    runs = [(lab, df) for lab, df in runs if df is not None]
    channels = [c for c in (channels or []) if any(c in df.columns for _, df in runs)]
    if not runs or not channels:
        return empty("pick one or more channels" if runs else "no time series in this run")
    fig = make_subplots(rows=len(channels), cols=1, shared_xaxes=True, vertical_spacing=0.03)
    for i, col in enumerate(channels, start=1):
        for j, (lab, df) in enumerate(runs):
            if col not in df.columns:
                continue
            color = COLORS[j % len(COLORS)] if len(runs) > 1 else COLORS[(i - 1) % len(COLORS)]
            fig.add_trace(_line(df, col, x_range, lab if len(runs) > 1 else col, color,
                                showlegend=(i == 1) or len(runs) == 1, legendgroup=lab), row=i, col=1)
        fig.update_yaxes(title_text=axis_title(col), row=i, col=1)
    fig.update_xaxes(title_text="time [s]", row=len(channels), col=1)
    if x_range:
        fig.update_xaxes(range=list(x_range))
    return _layout(fig, height=max(260, 170 * len(channels) + 60), title=title, uirevision="ts")


def miss_spans(df, tol_mph: float = TRACE_MISS_MPH) -> list[tuple[float, float]]:
    """[(start_s, end_s)] of the output samples with a target above zero and |v - target| > ``tol_mph``."""
    t = df["time_s"].to_numpy()
    v = df["speed_mps"].to_numpy()
    vt = df["target_speed_mps"].to_numpy()
    miss = (vt > 0) & (np.abs(v - vt) > tol_mph * MPH_TO_MPS)
    if not miss.any():
        return []
    d = np.diff(np.concatenate([[0], miss.astype(np.int8), [0]]))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return [(float(t[a]), float(t[b]) + dt) for a, b in zip(starts, ends)]


def _spans_trace(spans, y_top, name, color, x_range=None):
    if x_range is not None:
        spans = [(a, b) for a, b in spans if b >= x_range[0] and a <= x_range[1]]
    xs, ys = [], []
    for a, b in spans:
        xs += [a, a, b, b, None]
        ys += [0, y_top, y_top, 0, None]
    return go.Scatter(x=xs, y=ys, fill="toself", mode="none", fillcolor=color, name=name, hoverinfo="skip")


def speed(df, x_range=None, title=None, events=None) -> go.Figure:
    """Target and simulated speed (mph), the trace-miss spans shaded, pedals below; ``events``:
    [(start_s, end_s, name)] marked as bands (the performance events)."""
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, row_heights=[0.68, 0.32], vertical_spacing=0.04)
    spans = miss_spans(df)
    top = float(np.nanmax(df["target_speed_mph"].to_numpy())) * 1.08 + 1.0 if len(df) else 1.0
    if spans:
        fig.add_trace(_spans_trace(spans, top, f"trace miss (|v − target| > {TRACE_MISS_MPH:g} mph): "
                                               f"{len(spans)} spans", "rgba(214,39,40,0.18)", x_range), row=1, col=1)
    for k, (a, b, name) in enumerate(events or []):
        if a is None or b is None:
            continue
        fig.add_trace(_spans_trace([(a, b)], top, name, EVENT_COLORS[k % len(EVENT_COLORS)]), row=1, col=1)
    fig.add_trace(_line(df, "target_speed_mph", x_range, "target", "#222", dash="dash"), row=1, col=1)
    fig.add_trace(_line(df, "speed_mph", x_range, "simulated", COLORS[0], width=1.5), row=1, col=1)
    fig.add_trace(_line(df, "accel_pedal", x_range, "accelerator", COLORS[2]), row=2, col=1)
    fig.add_trace(_line(df, "brake_pedal", x_range, "brake", COLORS[1]), row=2, col=1)
    fig.update_yaxes(title_text="speed [mph]", row=1, col=1, rangemode="tozero")
    fig.update_yaxes(title_text="pedal [-]", row=2, col=1, range=[-0.02, 1.05])
    fig.update_xaxes(title_text="time [s]", row=2, col=1)
    if x_range:
        fig.update_xaxes(range=list(x_range))
    return _layout(fig, height=560, title=title, uirevision="speed")


def soc_mode(df, x_range=None, title=None, segments=None) -> go.Figure:
    """SOC [%] over time with the controller's mode (CD/CS), the engine on/off and the gear below."""
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, row_heights=[0.6, 0.4], vertical_spacing=0.05)
    t = df["time_s"].to_numpy()
    x, y = minmax_decimate(t, 100.0 * df["soc"].to_numpy(), x_range=x_range)
    fig.add_trace(go.Scattergl(x=x, y=y, name="SOC", mode="lines", line=dict(color=COLORS[4], width=1.6)),
                  row=1, col=1)
    for col, name, color, off in (("mode", "mode (0 CD, 1 CS)", "#222", 0.0),
                                  ("engine_on", "engine on", COLORS[3], 0.02)):
        x, y = minmax_decimate(t, df[col].to_numpy() + off, x_range=x_range)
        fig.add_trace(go.Scattergl(x=x, y=y, name=name, mode="lines", line=dict(color=color, width=1.2, shape="hv")),
                      row=2, col=1)
    for name, a, b in segments or []:
        fig.add_vline(x=a, line=dict(color="#bbb", width=1), row=1, col=1)
    fig.update_yaxes(title_text="SOC [%]", row=1, col=1)
    fig.update_yaxes(title_text="state", row=2, col=1, tickvals=[0, 1], ticktext=["CD / off", "CS / on"],
                     range=[-0.1, 1.15])
    fig.update_xaxes(title_text="time [s]", row=2, col=1)
    if x_range:
        fig.update_xaxes(range=list(x_range))
    return _layout(fig, height=480, title=title, uirevision="soc")


# ------------------------------------------------------------------------------------------ maps

def _density(x, y, xbins, ybins, dt_s):
    h, _, _ = np.histogram2d(x, y, bins=[xbins, ybins])
    h = h.T * dt_s
    return np.where(h > 0, h, np.nan)


def engine_map(df, cfg, output_dt_s: float, title=None) -> go.Figure:
    """The engine's brake efficiency from its fuel map (contours), its wide-open-throttle curve and the
    time spent at each operating point while it runs."""
    e = cfg.engine
    rpm = np.linspace(e.idle_speed_rpm, e.max_speed_rpm, 120)
    t_max = max(e.wot_torque_nm) * 1.05
    tq = np.linspace(1.0, t_max, 90)
    R, T = np.meshgrid(rpm, tq)
    fuel_w = engine_mod.fuel_map_model(e, R, T) * e.fuel.lower_heating_value_j_per_kg
    eff = 100.0 * T * R * RPM_TO_RADPS / fuel_w
    wot = engine_mod.wot_torque_curve_nm(e, rpm)
    eff = np.where(T <= wot[None, :], eff, np.nan)
    fig = go.Figure()
    fig.add_trace(go.Contour(x=rpm, y=tq, z=eff, name="brake efficiency [%]", showscale=False,
                             contours=dict(coloring="lines", showlabels=True, start=10, end=40, size=2.5,
                                           labelfont=dict(size=10, color="#555")),
                             line=dict(width=1), colorscale=[[0, "#999"], [1, "#444"]], hoverinfo="skip"))
    on = df["engine_on"].to_numpy() > 0
    n_on = int(on.sum())
    if n_on:
        xb = np.linspace(e.idle_speed_rpm * 0.9, e.max_speed_rpm, 61)
        yb = np.linspace(min(0.0, float(df["engine_torque_nm"][on].min())), t_max, 46)
        z = _density(df["engine_speed_rpm"].to_numpy()[on], df["engine_torque_nm"].to_numpy()[on], xb, yb, output_dt_s)
        fig.add_trace(go.Heatmap(x=0.5 * (xb[1:] + xb[:-1]), y=0.5 * (yb[1:] + yb[:-1]), z=z, colorscale="YlOrRd",
                                 name="time at the point", colorbar=dict(title="time [s]", thickness=12),
                                 hovertemplate="%{x:.0f} rpm, %{y:.0f} N m: %{z:.1f} s<extra></extra>", opacity=0.85))
    fig.add_trace(go.Scatter(x=rpm, y=wot, name="wide-open throttle", mode="lines", line=dict(color="#000", width=2)))
    fig.update_xaxes(title_text="engine speed [rpm]")
    fig.update_yaxes(title_text="engine torque [N m]")
    note = "" if n_on else " (the engine never ran)"
    return _layout(fig, height=460, title=(title or "engine: operating points over the fuel map "
                                                    "(brake efficiency contours [%])") + note)


def motor_map(df, cfg, output_dt_s: float, title=None) -> go.Figure:
    """The motor's efficiency map (contours, both quadrants), its peak torque curves and the time spent
    at each operating point with a torque."""
    m = cfg.motor
    rpm = np.linspace(1.0, m.max_speed_rpm, 140)
    t_pk = m.peak_torque_nm * 1.05
    tq = np.linspace(-t_pk, t_pk, 121)
    R, T = np.meshgrid(rpm, tq)
    eff = 100.0 * motor_mod.efficiency_map(m, R * RPM_TO_RADPS, np.abs(T))
    peak = motor_mod.peak_torque_curve_nm(m, rpm)
    eff = np.where(np.abs(T) <= peak[None, :], eff, np.nan)
    fig = go.Figure()
    fig.add_trace(go.Contour(x=rpm, y=tq, z=eff, showscale=False, name="efficiency [%]",
                             contours=dict(coloring="lines", showlabels=True, start=50, end=96, size=4,
                                           labelfont=dict(size=10, color="#555")),
                             line=dict(width=1), colorscale=[[0, "#999"], [1, "#444"]], hoverinfo="skip"))
    mt = df["motor_torque_nm"].to_numpy()
    active = np.abs(mt) > 0.5
    if active.any():
        xb = np.linspace(0.0, m.max_speed_rpm, 61)
        yb = np.linspace(-t_pk, t_pk, 61)
        z = _density(df["motor_speed_rpm"].to_numpy()[active], mt[active], xb, yb, output_dt_s)
        fig.add_trace(go.Heatmap(x=0.5 * (xb[1:] + xb[:-1]), y=0.5 * (yb[1:] + yb[:-1]), z=z, colorscale="Blues",
                                 name="time at the point", colorbar=dict(title="time [s]", thickness=12),
                                 hovertemplate="%{x:.0f} rpm, %{y:.0f} N m: %{z:.1f} s<extra></extra>", opacity=0.85))
    fig.add_trace(go.Scatter(x=rpm, y=peak, name="peak torque", mode="lines", line=dict(color="#000", width=2)))
    fig.add_trace(go.Scatter(x=rpm, y=-peak, name="peak torque (generating)", mode="lines",
                             line=dict(color="#000", width=2, dash="dot")))
    fig.update_xaxes(title_text="motor speed [rpm]")
    fig.update_yaxes(title_text="motor torque [N m]")
    note = "" if active.any() else " (the motor gave no torque)"
    return _layout(fig, height=460, title=(title or "motor: operating points over the efficiency map "
                                                    "(contours [%])") + note)


# ------------------------------------------------------------------------------------------ energy audit

def _road_links(add, road: dict):
    """The road load at the wheels and the net change of the car's kinetic and potential energy."""
    for key, name in (("aero_kwh", "aerodynamic drag"), ("rolling_kwh", "rolling resistance"),
                      ("parasitic_kwh", "parasitic drag")):
        add("wheels", name, road.get(key, 0.0), "sink")
    add("wheels", "friction brakes", road.get("brake_front_kwh", 0.0) + road.get("brake_rear_kwh", 0.0), "sink")
    add("wheels", "losses", road.get("shift_inertia_exchange_kwh", 0.0), "loss")
    pot = road.get("grade_pos_kwh", 0.0) + road.get("grade_neg_kwh", 0.0)
    kin = road.get("kinetic_change_kwh", 0.0)
    add("wheels", "potential energy gained", pot, "sink")
    add("potential energy released", "wheels", -pot, "source")
    add("wheels", "kinetic energy gained", kin, "sink")
    add("kinetic energy released", "wheels", -kin, "source")


def sankey_links(audit: dict, floor_kwh: float = 1e-6) -> list[tuple[str, str, float, str]]:
    """The energy audit as flows [(from node, to node, kWh, kind)] over the whole run, ``kind`` one of
    source, driving, back-driven, loss, sink. Driving flows go from fuel and the pack's released
    energy through each component (its energy in and out while it drives the wheels) to the wheels;
    back-driven flows go from the wheels through each component back to the pack (regeneration) or
    into the engine (dragged); every component sends its loss (in − out, each way) to "losses"; the
    wheels send the road load (aero, rolling, parasitic, friction brakes) and the net change of
    kinetic and potential energy. The DC bus and the wheels balance; links below ``floor_kwh`` are
    left out."""
    rows = {r["component"]: r for r in audit["components"]}
    road = audit["road"]
    links = []

    def add(a, b, v, kind):
        if v is not None and v > floor_kwh:
            links.append((a, b, float(v), kind))

    def r(name):
        return rows.get(name, {"in_pos_kwh": 0.0, "in_neg_kwh": 0.0, "out_pos_kwh": 0.0, "out_neg_kwh": 0.0})

    eng, clu, tra, fd = r("engine"), r("clutch"), r("transmission"), r("front_differential")
    bat, hv, inv, mot = r("battery"), r("hv_wiring"), r("inverter"), r("motor")
    red, rd, dc, alt = r("reducer"), r("rear_differential"), r("dcdc"), r("alternator")
    gen = r("generator")
    # driving: front path
    add("fuel", "engine", eng["in_pos_kwh"], "source")
    add("engine", "losses", eng["in_pos_kwh"] - eng["out_pos_kwh"], "loss")
    add("engine", "clutch", clu["in_pos_kwh"], "driving")
    add("engine", "alternator", alt["in_pos_kwh"], "driving")
    add("clutch", "losses", clu["in_pos_kwh"] - clu["out_pos_kwh"], "loss")
    add("clutch", "transmission", tra["in_pos_kwh"], "driving")
    add("transmission", "losses", tra["in_pos_kwh"] - tra["out_pos_kwh"], "loss")
    add("transmission", "front differential", fd["in_pos_kwh"], "driving")
    add("front differential", "losses", fd["in_pos_kwh"] - fd["out_pos_kwh"], "loss")
    add("front differential", "wheels", fd["out_pos_kwh"], "driving")
    # driving: electric path
    add("battery: energy released", "battery", bat["in_pos_kwh"], "source")
    add("battery", "losses", bat["in_pos_kwh"] - bat["out_pos_kwh"], "loss")
    add("battery", "HV wiring", hv["in_pos_kwh"], "driving")
    add("HV wiring", "losses", hv["in_pos_kwh"] - hv["out_pos_kwh"], "loss")
    add("HV wiring", "DC bus", hv["out_pos_kwh"], "driving")
    add("DC bus", "inverter", inv["in_pos_kwh"], "driving")
    add("inverter", "losses", inv["in_pos_kwh"] - inv["out_pos_kwh"], "loss")
    add("inverter", "motor", mot["in_pos_kwh"], "driving")
    add("motor", "losses", mot["in_pos_kwh"] - mot["out_pos_kwh"], "loss")
    add("motor", "reducer", red["in_pos_kwh"], "driving")
    add("reducer", "losses", red["in_pos_kwh"] - red["out_pos_kwh"], "loss")
    add("reducer", "rear differential", rd["in_pos_kwh"], "driving")
    add("rear differential", "losses", rd["in_pos_kwh"] - rd["out_pos_kwh"], "loss")
    add("rear differential", "wheels", rd["out_pos_kwh"], "driving")
    # 12 V side
    add("DC bus", "DC-DC", dc["in_pos_kwh"], "driving")
    add("DC-DC", "losses", dc["in_pos_kwh"] - dc["out_pos_kwh"], "loss")
    add("DC-DC", "accessories", dc["out_pos_kwh"], "sink")
    add("alternator", "losses", alt["in_pos_kwh"] - alt["out_pos_kwh"], "loss")
    add("alternator", "accessories", alt["out_pos_kwh"], "sink")
    # a series hybrid: the engine drives the generator onto the bus
    add("engine", "generator", gen["in_pos_kwh"], "driving")
    add("generator", "losses", gen["in_pos_kwh"] - gen["out_pos_kwh"], "loss")
    add("generator", "DC bus", gen["out_pos_kwh"], "driving")
    # the driven tyres' slip (with the traction limit): from the wheels' driving work
    ty = rows.get("tyres")
    if ty is not None:
        add("wheels", "tyres", ty["in_pos_kwh"] - ty["out_pos_kwh"], "driving")
        add("tyres", "losses", ty["in_pos_kwh"] - ty["out_pos_kwh"], "loss")
    _road_links(add, road)
    # back-driven: regeneration through the rear axle into the pack
    neg = lambda v: -v  # noqa: E731  (back-driven energies are booked negative)
    add("wheels", "rear differential (back-driven)", neg(rd["out_neg_kwh"]), "back-driven")
    add("rear differential (back-driven)", "losses", neg(rd["out_neg_kwh"]) - neg(rd["in_neg_kwh"]), "loss")
    add("rear differential (back-driven)", "reducer (back-driven)", neg(red["out_neg_kwh"]), "back-driven")
    add("reducer (back-driven)", "losses", neg(red["out_neg_kwh"]) - neg(red["in_neg_kwh"]), "loss")
    add("reducer (back-driven)", "motor (generating)", neg(mot["out_neg_kwh"]), "back-driven")
    add("motor (generating)", "losses", neg(mot["out_neg_kwh"]) - neg(mot["in_neg_kwh"]), "loss")
    add("motor (generating)", "inverter (back-driven)", neg(inv["out_neg_kwh"]), "back-driven")
    add("inverter (back-driven)", "losses", neg(inv["out_neg_kwh"]) - neg(inv["in_neg_kwh"]), "loss")
    add("inverter (back-driven)", "DC bus", neg(inv["in_neg_kwh"]), "back-driven")
    add("DC bus", "HV wiring (charging)", neg(hv["out_neg_kwh"]), "back-driven")
    add("HV wiring (charging)", "losses", neg(hv["out_neg_kwh"]) - neg(hv["in_neg_kwh"]), "loss")
    add("HV wiring (charging)", "battery (charging)", neg(bat["out_neg_kwh"]), "back-driven")
    add("battery (charging)", "losses", neg(bat["out_neg_kwh"]) - neg(bat["in_neg_kwh"]), "loss")
    add("battery (charging)", "battery: energy stored", neg(bat["in_neg_kwh"]), "sink")
    # back-driven: the front path drags the engine
    add("wheels", "front differential (back-driven)", neg(fd["out_neg_kwh"]), "back-driven")
    add("front differential (back-driven)", "losses", neg(fd["out_neg_kwh"]) - neg(fd["in_neg_kwh"]), "loss")
    add("front differential (back-driven)", "transmission (back-driven)", neg(tra["out_neg_kwh"]), "back-driven")
    add("transmission (back-driven)", "losses", neg(tra["out_neg_kwh"]) - neg(tra["in_neg_kwh"]), "loss")
    add("transmission (back-driven)", "clutch (back-driven)", neg(clu["out_neg_kwh"]), "back-driven")
    add("clutch (back-driven)", "losses", neg(clu["out_neg_kwh"]) - neg(clu["in_neg_kwh"]), "loss")
    add("clutch (back-driven)", "engine (dragged)", neg(clu["in_neg_kwh"]), "back-driven")
    add("engine (dragged)", "losses", neg(eng["out_neg_kwh"]), "loss")
    return links


_KIND_COLOR = {"source": "rgba(44,160,44,0.45)", "driving": "rgba(31,119,180,0.40)",
               "back-driven": "rgba(148,103,189,0.45)", "loss": "rgba(214,39,40,0.40)", "sink": "rgba(120,120,120,0.40)"}


def sankey(audit: dict, title=None) -> go.Figure:
    links = sankey_links(audit)
    if not links:
        return empty("no energy flowed in this run")
    nodes = []
    for a, b, _, _ in links:
        for n in (a, b):
            if n not in nodes:
                nodes.append(n)
    ix = {n: i for i, n in enumerate(nodes)}

    def node_color(n):
        if n == "losses":
            return "#d62728"
        if n in ("fuel", "battery: energy released", "potential energy released", "kinetic energy released"):
            return "#2ca02c"
        if "back-driven" in n or "generating" in n or "charging" in n or "dragged" in n:
            return "#9467bd"
        return "#1f77b4"
    fig = go.Figure(go.Sankey(
        arrangement="snap", valueformat=".3f", valuesuffix=" kWh",
        node=dict(label=nodes, pad=14, thickness=14, color=[node_color(n) for n in nodes],
                  line=dict(color="#fff", width=0.5)),
        link=dict(source=[ix[a] for a, _, _, _ in links], target=[ix[b] for _, b, _, _ in links],
                  value=[v for _, _, v, _ in links], color=[_KIND_COLOR[k] for _, _, _, k in links],
                  customdata=[k for _, _, _, k in links],
                  hovertemplate="%{source.label} → %{target.label}: %{value} (%{customdata})<extra></extra>")))
    return _layout(fig, height=620, title=title or "energy flow over the run [kWh]: sources → components → "
                                                   "sinks, with every component's loss")


# ------------------------------------------------------------------------------------------ events

def performance_events(figs: dict) -> list:
    """The measured intervals of the performance figures: [(start_s, end_s, label)]."""
    out = []
    for key, name, fmt in (("accel_0_60", "0-60 mph", "accel_0_60_mph_s"), ("accel_50_70", "50-70 mph", "accel_50_70_mph_s"),
                           ("braking", "60-0 mph", "braking_60_0_mph_m")):
        a, b = figs.get(f"{key}_start_s"), figs.get(f"{key}_end_s")
        v = figs.get(fmt)
        if a is not None and b is not None:
            unit = "m" if key == "braking" else "s"
            val = f"{v:.2f} {unit}" if v is not None else "not reached"
            out.append((a, b, f"{name}: {val}"))
    return out


def performance_torques(df, title=None) -> go.Figure:
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.04)
    fig.add_trace(_line(df, "engine_torque_nm", None, "engine torque", COLORS[3]), row=1, col=1)
    fig.add_trace(_line(df, "motor_torque_nm", None, "motor torque", COLORS[0]), row=1, col=1)
    fig.add_trace(_line(df, "engine_speed_rpm", None, "engine speed", COLORS[3], dash="dot"), row=2, col=1)
    fig.add_trace(_line(df, "motor_speed_rpm", None, "motor speed", COLORS[0], dash="dot"), row=2, col=1)
    x, y = minmax_decimate(df["time_s"].to_numpy(), df["gear"].to_numpy())
    fig.add_trace(go.Scattergl(x=x, y=y, name="gear", mode="lines", line=dict(color="#222", shape="hv")), row=3, col=1)
    fig.update_yaxes(title_text="torque [N m]", row=1, col=1)
    fig.update_yaxes(title_text="speed [rpm]", row=2, col=1)
    fig.update_yaxes(title_text="gear", row=3, col=1)
    fig.update_xaxes(title_text="time [s]", row=3, col=1)
    return _layout(fig, height=520, title=title)


def measured_vs_simulated(sim, meas, signal: str, x_range=None, title=None) -> go.Figure:
    """A measured signal against the simulated one on the simulated clock, and their difference."""
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, row_heights=[0.68, 0.32], vertical_spacing=0.05)
    if signal in meas.columns:
        fig.add_trace(_line(meas, signal, x_range, "measured", "#222", width=1.2), row=1, col=1)
    if signal in sim.columns:
        fig.add_trace(_line(sim, signal, x_range, "simulated", COLORS[0], width=1.2), row=1, col=1)
    if signal in sim.columns and signal in meas.columns:
        ts = sim["time_s"].to_numpy()
        tm = meas["time_s"].to_numpy()
        ym = meas[signal].to_numpy(float)
        ok = np.isfinite(ym) & np.isfinite(tm)
        if ok.sum() >= 2:
            diff = sim[signal].to_numpy(float) - np.interp(ts, tm[ok], ym[ok], left=np.nan, right=np.nan)
            x, y = minmax_decimate(ts, diff, x_range=x_range)
            fig.add_trace(go.Scattergl(x=x, y=y, name="simulated − measured", mode="lines",
                                       line=dict(color=COLORS[1], width=1)), row=2, col=1)
    fig.update_yaxes(title_text=axis_title(signal), row=1, col=1)
    fig.update_yaxes(title_text="difference", row=2, col=1)
    fig.update_xaxes(title_text="time [s] (simulated clock)", row=2, col=1)
    if x_range:
        fig.update_xaxes(range=list(x_range))
    return _layout(fig, height=480, title=title, uirevision="val")


def finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
