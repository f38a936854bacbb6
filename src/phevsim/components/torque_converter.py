"""Torque converter with lock-up clutch (SPEC §3, §11 future work; off in every preset, as in the
reference model, which had none and used a slipping launch clutch instead).

Between the engine (pump) and the automatic's input (turbine), unlocked:

    SR  = w_turbine / w_pump                       speed ratio, 0 (stall) .. 1 (coupling)
    T_p = (N_pump / K(SR))^2                       pump torque, N in rpm, K the capacity factor
    T_t = TR(SR) T_p                               turbine torque, TR the torque ratio (>= 1)
    loss = T_p w_p - T_t w_t = T_p w_p (1 - SR TR) >= 0   (SR TR, the efficiency, is at most 1)

Quasi-static, as in ADVISOR-type models: the pump speed is the one at which the converter absorbs
the engine's torque, ``T_engine(w_p) = T_p(w_p, w_t)`` (found by bisection); the engine's inertia is
not coupled while unlocked. The pump never turns slower than the turbine or than idle: at the floor
the idle governor gives whatever torque the converter takes there (this is the creep in Drive and
the extra idle fuel in Drive).

Lock-up: the clutch locks in ``lockup_min_gear`` or above once the speed ratio reaches
``lockup_speed_ratio`` with the accelerator at most ``lockup_max_pedal``; it opens again below that
gear, above that pedal, or when the locked engine would fall below ``unlock_speed_factor`` x idle.
Locked, the engine turns with the turbine (the rigid coupling of the launch-clutch model).
"""
from typing import NamedTuple

import numpy as np
from pydantic import Field, model_validator

from ..interp import lookup1
from ..jit import kernel
from ..schema import Section
from ..units import RPM_TO_RADPS
from . import engine

N_GRID = 101   # the curves are resampled on a uniform speed-ratio grid for the kernel
BISECTION_STEPS = 40


class TorqueConverterConfig(Section):
    enabled: bool = Field(False, description="a torque converter instead of the launch clutch (future work)")
    speed_ratio: list[float] = [0.0, 0.2, 0.4, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0]
    torque_ratio: list[float] = [2.0, 1.82, 1.63, 1.43, 1.32, 1.2, 1.12, 1.05, 1.0, 1.0]
    k_factor_rpm_per_sqrt_nm: list[float] = [150, 150, 152, 158, 165, 180, 195, 225, 300, 2000]
    lockup_min_gear: int = Field(3, ge=1, le=6)
    lockup_speed_ratio: float = Field(0.85, gt=0.0, lt=1.0)
    lockup_max_pedal: float = Field(0.9, gt=0.0, le=1.0)
    unlock_speed_factor: float = Field(1.1, ge=1.0, lt=3.0,
                                       description="the clutch opens when the locked engine would turn slower than this x idle")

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
        return self


class TorqueConverter(NamedTuple):
    enabled: bool
    d_sr: float
    tr: np.ndarray          # torque ratio on the uniform speed-ratio grid
    k_radps: np.ndarray     # capacity factor [rad/s per sqrt(N m)] on the grid
    lockup_min_gear: int
    lockup_sr: float
    lockup_max_pedal: float
    unlock_factor: float


def pack(cfg: TorqueConverterConfig) -> TorqueConverter:
    g = np.linspace(0.0, 1.0, N_GRID)
    tr = np.interp(g, cfg.speed_ratio, cfg.torque_ratio)
    tr = np.minimum(tr, np.where(g > 0, 1.0 / np.maximum(g, 1e-12), tr))   # keep SR x TR <= 1 between the points
    k = np.interp(g, cfg.speed_ratio, cfg.k_factor_rpm_per_sqrt_nm) * RPM_TO_RADPS
    return TorqueConverter(cfg.enabled, g[1] - g[0], np.ascontiguousarray(tr), np.ascontiguousarray(k),
                           cfg.lockup_min_gear, cfg.lockup_speed_ratio, cfg.lockup_max_pedal, cfg.unlock_speed_factor)


@kernel
def pump_torque(cv, w_pump, w_turbine):
    """(pump torque [N m], torque ratio) at pump and turbine speeds [rad/s], w_pump >= w_turbine >= 0."""
    sr = w_turbine / w_pump if w_pump > 0.0 else 0.0
    if sr > 1.0:
        sr = 1.0
    k = lookup1(0.0, cv.d_sr, cv.k_radps, sr)
    q = w_pump / k
    return q * q, lookup1(0.0, cv.d_sr, cv.tr, sr)


@kernel
def update_lockup(cv, locked, gear, w_turbine, w_pump_prev, accel, idle_radps):
    """The lock-up clutch's state for this step."""
    if gear < cv.lockup_min_gear or accel > cv.lockup_max_pedal or w_turbine < cv.unlock_factor * idle_radps:
        return False
    if locked:
        return True
    return w_pump_prev > 0.0 and w_turbine >= cv.lockup_sr * w_pump_prev


@kernel
def solve(cv, en, w_turbine, t_request, t_alt):
    """Unlocked converter: (pump speed [rad/s], pump torque [N m], turbine torque [N m]) for an engine
    asked for ``t_request`` (>= 0) at the crank, with ``t_alt`` of alternator load on top."""
    lo = max(w_turbine, en.idle_radps)
    hi = en.max_radps
    t_avail = max(engine.max_torque(en, lo) - t_alt, 0.0)
    t_e = min(t_request, t_avail)
    t_p, tr = pump_torque(cv, lo, w_turbine)
    if t_p >= t_e:   # the floor: the governor holds idle (or the turbine's speed) against the converter
        t = min(t_p, t_avail)
        return lo, t, tr * t
    for _ in range(BISECTION_STEPS):   # T_engine(w) - T_pump(w) > 0 at lo, < 0 at hi (no torque past red line)
        mid = 0.5 * (lo + hi)
        t_e = min(t_request, max(engine.max_torque(en, mid) - t_alt, 0.0))
        t_p, tr = pump_torque(cv, mid, w_turbine)
        if t_e > t_p:
            lo = mid
        else:
            hi = mid
    t_p, tr = pump_torque(cv, lo, w_turbine)
    t = min(t_p, max(engine.max_torque(en, lo) - t_alt, 0.0))
    return lo, t, tr * t
