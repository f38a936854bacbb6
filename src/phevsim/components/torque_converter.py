"""Torque converter with lock-up clutch (docs/spec.md §6, complete model; off in thesis and original, as in the
reference model, which had none and used a slipping launch clutch instead).

Between the engine (pump) and the automatic's input (turbine), unlocked:

    SR  = w_turbine / w_pump                       speed ratio, 0 (stall) .. 1 (coupling)
    T_p = (N_pump / K(SR))^2                       pump torque, N in rpm, K the capacity factor
    T_t = TR(SR) T_p                               turbine torque, TR the torque ratio (>= 1)
    loss = T_p w_p - T_t w_t = T_p w_p (1 - SR TR) >= 0   (SR TR, the efficiency, is at most 1)

The pump speed is a state: the engine's inertia J follows ``J dw_p/dt = T_engine(w_p) - T_p(w_p, w_t)``,
integrated implicitly each step (:func:`solve`: Newton's method on the end speed, warm-started at the
start speed and kept inside a bracket that bisection narrows when a Newton step would leave it). The pump never turns slower than idle: there the
idle governor gives whatever torque holds it (this is the creep in Drive and the extra idle fuel in
Drive). When the turbine turns faster than the pump (overrun: after a downshift, or coasting), the
converter passes torque the other way as a coupling, ``T = -c_coast (N_t / K(w_p / w_t))^2``, and drags
the pump up; ``coast_capacity_factor`` c_coast (0.5, assumed) is the coast capacity's share of the
drive capacity at the mirrored speed ratio: with the stator freewheeling and the flow through the torus
reversed, blades shaped for the drive direction pass less torque at the same slip. The engine's own torque (which also spins up its inertia) sets the fuel; the audit's
``clutch`` row takes what enters the pump, and the rotor's energy is a stored term of its own.

Lock-up: the clutch locks in ``lockup_min_gear`` or above once the speed ratio is between
``lockup_speed_ratio`` and 1 (the pump no slower than the turbine), with the accelerator at most
``lockup_max_pedal`` - ``lockup_pedal_band``, and not before it has been open ``lockup_min_open_s``.
It opens again below that gear, above ``lockup_max_pedal``, when the locked engine would fall
below ``unlock_speed_factor`` x idle, or in a hard stop: with the brake pedal at or above
``unlock_brake_pedal`` (so that the engine leaves the wheels and its inertia does not brake with the car,
as a lock-up schedule releases the clutch on a hard brake application). With engine braking
(``engine.engine_braking``) the fuel is cut also while the open converter's turbine drags the pump above
the engine's resume speed with the throttle closed. Locked, the engine turns with the turbine (the rigid coupling
of the launch-clutch model).
"""
from typing import Annotated, NamedTuple

import numpy as np
from pydantic import Field, model_validator

from ..core.interp import lookup1, lookup1_slope
from ..core.jit import kernel, kernel_inline
from ..core.layout import Channel
from ..core.schema import Section
from ..units import RPM_TO_RADPS
from . import engine

N_GRID = 101   # the curves are resampled on a uniform speed-ratio grid for the kernel
BISECTION_STEPS = 40   # (solve_within's search on the request)
NEWTON_STEPS = 60      # at most; a warm start converges in 2-4
NEWTON_TOL = 1e-10     # relative end-speed tolerance


class TorqueConverterConfig(Section):
    enabled: bool = Field(False, description="a torque converter instead of the launch clutch (future work)")
    speed_ratio: list[Annotated[float, Field(ge=0, le=1)]] = Field(
                                     description="turbine / pump speed ratios of the converter's characteristic, rising from 0 to 1", min_length=2)
    torque_ratio: list[Annotated[float, Field(gt=0)]] = Field(
                                      description="torque multiplication (turbine / pump torque) at each speed_ratio", min_length=2)
    k_factor_rpm_per_sqrt_nm: list[Annotated[float, Field(gt=0)]] = Field(
                                                  description="capacity factor K = pump speed / sqrt(pump torque) at each speed_ratio", min_length=2)
    lockup_min_gear: int = Field(ge=1, le=6,
                                 description="the lock-up clutch closes only in this gear or above", json_schema_extra={"unit": "-"})
    lockup_speed_ratio: float = Field(gt=0.0, lt=1.0,
                                      description="the lock-up clutch closes once the speed ratio is between this and 1")
    lockup_max_pedal: float = Field(gt=0.0, le=1.0, description="the clutch opens above this accelerator")
    lockup_pedal_band: float = Field(ge=0.0, lt=1.0,
                                     description="it closes again only below lockup_max_pedal minus this")
    lockup_min_open_s: float = Field(ge=0.0, lt=30.0,
                                     description="once open, the clutch stays open at least this long")
    unlock_speed_factor: float = Field(ge=1.0, lt=3.0,
                                       description="the clutch opens when the locked engine would turn slower than this x idle")
    unlock_brake_pedal: float = Field(gt=0.0, le=1.0,
                                      description="the clutch opens with the brake pedal at or above this (a hard stop)")
    coast_capacity_factor: float = Field(gt=0.0, le=1.0,
                                         description="overrun (turbine faster than pump): the coast capacity's share "
                                                     "of the drive capacity at the mirrored speed ratio (assumed)")

    @model_validator(mode="after")
    def _curves(self):
        sr, tr, kf = self.speed_ratio, self.torque_ratio, self.k_factor_rpm_per_sqrt_nm
        if not (len(sr) == len(tr) == len(kf)) or len(sr) < 2:
            raise ValueError("speed_ratio, torque_ratio and k_factor_rpm_per_sqrt_nm must be lists of the same length (>= 2)")
        if sr[0] != 0.0 or sr[-1] != 1.0 or any(b <= a for a, b in zip(sr, sr[1:])):
            raise ValueError("speed_ratio must increase from 0 to 1")
        if any(t < 1.0 for t in tr) or any(s * t > 1.0 + 1e-12 for s, t in zip(sr, tr)):
            raise ValueError("torque_ratio must be at least 1, with speed_ratio x torque_ratio (the efficiency) "
                             "at most 1 at every point")
        if any(k <= 0 for k in kf) or any(b < a for a, b in zip(kf, kf[1:])):
            raise ValueError("k_factor_rpm_per_sqrt_nm must be positive and must not fall as the speed ratio rises")
        if self.lockup_pedal_band >= self.lockup_max_pedal:
            raise ValueError(f"lockup_pedal_band ({self.lockup_pedal_band:g}) must be below lockup_max_pedal "
                             f"({self.lockup_max_pedal:g}), or the clutch could never lock")
        return self


class TorqueConverter(NamedTuple):
    enabled: bool
    d_sr: float
    tr: np.ndarray          # torque ratio on the uniform speed-ratio grid
    cap: np.ndarray         # capacity coefficient 1 / K^2 [N m / (rad/s)^2] on the grid, 0 at SR = 1
    lockup_min_gear: int
    lockup_sr: float
    lockup_max_pedal: float
    lockup_pedal_band: float
    lockup_min_open_s: float
    unlock_factor: float
    unlock_brake_pedal: float
    coast_factor: float


def pack(cfg: TorqueConverterConfig) -> TorqueConverter:
    g = np.linspace(0.0, 1.0, N_GRID)
    tr = np.interp(g, cfg.speed_ratio, cfg.torque_ratio)
    tr = np.minimum(tr, np.where(g > 0, 1.0 / np.maximum(g, 1e-12), tr))   # keep SR x TR <= 1 between the points
    k = np.interp(g, cfg.speed_ratio, cfg.k_factor_rpm_per_sqrt_nm) * RPM_TO_RADPS
    cap = 1.0 / (k * k)
    cap[-1] = 0.0   # no torque at SR = 1 (pump and turbine together), from either side: the law is continuous
    return TorqueConverter(cfg.enabled, g[1] - g[0], np.ascontiguousarray(tr), np.ascontiguousarray(cap),
                           cfg.lockup_min_gear, cfg.lockup_speed_ratio, cfg.lockup_max_pedal, cfg.lockup_pedal_band,
                           cfg.lockup_min_open_s, cfg.unlock_speed_factor, cfg.unlock_brake_pedal,
                           cfg.coast_capacity_factor)


@kernel_inline
def pump_torque(cv, w_pump, w_turbine, overrun=True):
    """(pump torque [N m], torque ratio) at pump and turbine speeds [rad/s]. Driving (pump faster than the
    turbine, SR <= 1): T_p = (N_p / K(SR))^2 > 0. Overrun (the turbine faster, after a downshift or when
    coasting): the converter works as a coupling the other way at ``coast_capacity_factor`` of the drive
    capacity, T_p = -c_coast (N_t / K(1 / SR))^2 < 0, torque ratio 1, so the turbine drags the pump up (and
    the loss T (w_p - w_t) stays >= 0). The last capacity point is taken as infinite (no torque at SR = 1),
    so the torque is continuous. ``overrun`` false (a power-on downshift, whose on-coming clutch waits for
    the engine to flare): nothing passes while the turbine is the faster."""
    t_p, tr, _ = pump_torque_slope(cv, w_pump, w_turbine, overrun)
    return t_p, tr


@kernel_inline
def pump_torque_slope(cv, w_pump, w_turbine, overrun=True):
    """:func:`pump_torque` and its derivative with respect to the pump speed, d T_p / d w_p [N m s/rad]
    (for Newton's method in :func:`solve`)."""
    if w_turbine <= w_pump:
        if w_pump <= 0.0:
            return 0.0, lookup1(0.0, cv.d_sr, cv.tr, 0.0), 0.0
        sr = w_turbine / w_pump
        cap, dcap = lookup1_slope(0.0, cv.d_sr, cv.cap, sr)
        return cap * w_pump * w_pump, lookup1(0.0, cv.d_sr, cv.tr, sr), 2.0 * cap * w_pump - dcap * w_turbine
    if not overrun:
        return 0.0, 1.0, 0.0
    cap, dcap = lookup1_slope(0.0, cv.d_sr, cv.cap, w_pump / w_turbine)
    return -cv.coast_factor * cap * w_turbine * w_turbine, 1.0, -cv.coast_factor * dcap * w_turbine


@kernel_inline
def torque_ratio(cv, w_pump, w_turbine):
    """The torque ratio (>= 1) at these pump and turbine speeds; 1 in overrun or with the pump at rest."""
    if w_pump <= 0.0 or w_turbine >= w_pump:
        return 1.0
    return lookup1(0.0, cv.d_sr, cv.tr, w_turbine / w_pump)


@kernel_inline
def update_lockup(cv, locked, gear, w_turbine, w_pump_prev, accel, idle_radps, open_s=1e9, brake=0.0):
    """The lock-up clutch's state for this step; ``open_s``: how long it has been open; ``brake``: the brake
    pedal (a hard stop, at or above ``unlock_brake_pedal``, opens it)."""
    if (gear < cv.lockup_min_gear or accel > cv.lockup_max_pedal or w_turbine < cv.unlock_factor * idle_radps
            or brake >= cv.unlock_brake_pedal):
        return False
    if locked:
        return True
    return (open_s >= cv.lockup_min_open_s and accel <= cv.lockup_max_pedal - cv.lockup_pedal_band
            and w_pump_prev > 0.0 and cv.lockup_sr * w_pump_prev <= w_turbine <= w_pump_prev)


@kernel
def solve(cv, en, w_turbine, w_pump0, t_request, t_alt, dt, overrun=True):
    """Unlocked converter over one step: (pump speed at the step's end [rad/s], the engine's own brake
    torque [N m], pump torque [N m], turbine torque [N m], both < 0 in overrun) for an engine asked for
    ``t_request`` (>= 0) at the crank with ``t_alt`` of alternator load on top, the pump starting at
    ``w_pump0``; ``overrun`` as in :func:`pump_torque`.

    The engine and pump inertia J (``engine.inertia_kgm2``) follows J dw/dt = T_engine(w) - T_pump(w),
    integrated implicitly (backward Euler, stable at any step): the end speed w solves
    g(w) = J (w - w0) / dt + T_pump(w) - T_engine(w) = 0, g increasing in w. Newton's method from the
    start speed (the pump's speed changes little in a step: 1-3 evaluations of g in 98 % of the solves on
    a town cycle), inside the bracket [idle, red line] that every iterate narrows; it stops once Newton's
    step is below the tolerance. A step below idle first tries idle (is the root below it?), any other
    step that would leave the bracket bisects it. Below the floor (idle) the idle governor gives the
    torque that holds it. With engine braking and the throttle closed the fuel is cut above the resume
    speed (the engine's torque is minus its motoring torque there, a jump up in g); a root in that jump
    leaves the engine's mean speed over the step at the resume speed, with the torque that balances the
    pump there, between the motoring torque and 0."""
    w0 = max(w_pump0, en.idle_radps)
    j_dt = en.inertia_kgm2 / dt
    lo = en.idle_radps
    hi = max(en.max_radps, w0)   # the engine's red line bounds the pump, even dragged in overrun
    x = w0
    g, dg, t_e, t_p, tr = _balance(cv, en, x, w0, w_turbine, t_request, t_alt, j_dt, overrun)
    idle_checked = g < 0.0 or x <= lo   # whether g at idle is known (g increases with w)
    if g < 0.0:
        lo = x
    else:
        hi = x
    for _ in range(NEWTON_STEPS):
        if x <= lo and g >= 0.0:   # idle: the governor holds it against the converter
            t_max = max(engine.max_torque(en, 0.5 * (w0 + lo)) - t_alt, 0.0)
            return lo, min(t_p + j_dt * (lo - w0), t_max), t_p, tr * t_p
        xn = x - g / dg if dg > 0.0 else 0.5 * (lo + hi)
        if abs(xn - x) < NEWTON_TOL * (1.0 + x):
            break   # converged: Newton's step is below the tolerance
        if xn <= lo and not idle_checked:
            xn = lo   # the step leaves the bracket below: is the root below idle?
            idle_checked = True
        elif not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if hi - lo < NEWTON_TOL * (1.0 + x):
            break
        x = xn
        g, dg, t_e, t_p, tr = _balance(cv, en, x, w0, w_turbine, t_request, t_alt, j_dt, overrun)
        if g == 0.0:
            return x, t_e, t_p, tr * t_p
        if g < 0.0:
            lo = x
        else:
            hi = x
    if x >= en.max_radps and g < 0.0:   # (not reached in practice: past the red line)
        return x, t_e, t_p, tr * t_p
    if abs(g) <= 1e-6 * j_dt * (1.0 + x):
        # converged: the end speed takes Newton's last residual (1e-6 of a rad/s at most), so that
        # J (w - w0) / dt = T_engine - T_pump holds exactly with the torques at the iterate, and the rotor's books close
        return w0 + (t_e - t_p) / j_dt, t_e, t_p, tr * t_p
    x_cut = 2.0 * en.resume_radps - w0   # the end speed that puts the step's mean speed at the resume speed
    if (en.engine_braking and t_request <= 0.0 and lo <= x_cut <= hi
            and abs(g) > 1e-6 * j_dt * (1.0 + x)):
        # the root lies in the fuel cut-off's jump: hold the mean speed at the resume speed, the engine
        # giving the torque that balances the pump there
        t_p, tr = pump_torque(cv, x_cut, w_turbine, overrun)
        return x_cut, j_dt * (x_cut - w0) + t_p, t_p, tr * t_p
    return x, t_e, t_p, tr * t_p


@kernel_inline
def _engine_torque(en, w_mean, t_request, t_alt):
    """(the engine's brake torque at the crank [N m], its derivative with respect to the step's end speed)
    in the converter's balance at the step's mean speed ``w_mean``: the request within the full load (less
    the alternator's torque); with engine braking and the throttle closed (no request) above the resume
    speed, minus the motoring torque (the fuel is cut; the alternator's torque then comes off the pump)."""
    if en.engine_braking and t_request <= 0.0 and en.resume_radps <= w_mean <= en.max_radps:
        t_mot, d_mot = lookup1_slope(en.w0, en.dw, en.motoring_nm, w_mean)
        return -t_mot - t_alt, -0.5 * d_mot
    if w_mean > en.max_radps:
        return min(t_request, 0.0), 0.0
    wot, d_wot = lookup1_slope(en.w0, en.dw, en.wot_nm, w_mean)
    if wot - t_alt <= 0.0:
        return min(t_request, 0.0), 0.0
    if t_request < wot - t_alt:
        return t_request, 0.0
    return wot - t_alt, 0.5 * d_wot


@kernel_inline
def _balance(cv, en, w, w0, w_turbine, t_request, t_alt, j_dt, overrun):
    """(g, dg/dw, engine torque, pump torque, torque ratio) at an end speed w:
    g = J (w - w0)/dt + T_p - T_engine, the engine's torque taken at the step's mean speed (where its
    power and fuel are booked)."""
    t_e, dt_e = _engine_torque(en, 0.5 * (w0 + w), t_request, t_alt)
    t_p, tr, dt_p = pump_torque_slope(cv, w, w_turbine, overrun)
    return j_dt * (w - w0) + t_p - t_e, j_dt + dt_p - dt_e, t_e, t_p, tr


@kernel
def solve_within(cv, en, w_turbine, w_pump0, t_request, t_alt, dt, overrun, t_turbine_max):
    """:func:`solve` with the engine's request cut (traction control) so that the turbine torque stays
    within ``t_turbine_max``: the largest request in [0, t_request] that keeps it there, by bisection (the
    turbine torque rises with the request, through the pump's speed). If even no request does (the idling
    pump's own drag), the solution at no request. The pump's speed and the rotor's books stay those of
    the converter's law, which scaling the torques after the solve would break."""
    res = solve(cv, en, w_turbine, w_pump0, t_request, t_alt, dt, overrun)
    if res[3] <= t_turbine_max:
        return res
    res = solve(cv, en, w_turbine, w_pump0, 0.0, t_alt, dt, overrun)
    if res[3] >= t_turbine_max:
        return res
    lo, hi = 0.0, t_request
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        if solve(cv, en, w_turbine, w_pump0, mid, t_alt, dt, overrun)[3] <= t_turbine_max:
            lo = mid
        else:
            hi = mid
    return solve(cv, en, w_turbine, w_pump0, lo, t_alt, dt, overrun)

# the converter's state between steps (layout.state_dtype)
STATE = (
    ("locked", np.bool_, False, "lock-up clutch closed"),
    ("pump_radps", np.float64, 0.0, "the pump's (engine's) speed at the last step's end"),
    ("open_s", np.float64, 0.0, "time since the lock-up clutch last opened"),
)


# the converter's record channel (layout.book_layout; its energy is the transmission's clutch row)
CHANNELS = (
    Channel("converter_locked", "-", "int", "held", "1: the lock-up clutch is closed (always 0 with the converter off)"),
)
