"""Rear traction motor (docs/spec.md §7): permanent-magnet machine, inverter-limited.

Peak torque curve: constant ``peak_torque_nm`` up to ``base_speed_rpm``, then falling as
``peak_torque (base/omega)^k`` (k = 1 is constant power), never above ``max_power_kw / omega``;
zero above ``max_speed_rpm``. The same curve bounds motoring and generating torque.

Electrical power from a 2-D efficiency map f(speed, |torque|) (same map both ways):
motoring ``P_elec = P_mech / eta``, generating ``P_elec = P_mech * eta``. The map is built from a
loss model (copper ``k_cu T^2`` + iron ``k_fe omega^1.5`` + windage ``k_w omega^2`` + constant ``p0``)
and then multiplied by ``efficiency_scale`` (the thesis scaled the map by 0.92). An efficiency map
cannot represent zero speed; with ``use_loss_map`` (docs/spec.md §7, complete model; off in thesis and original) the loss
model is used directly, ``P_elec = P_mech + P_loss``, which needs current at stall. ``efficiency_scale``
does not apply to it.

Peak and continuous ratings (``rating_limit``, docs/spec.md §7, complete model; off in thesis and original): the inverter
allows the peak curve for ``peak_duration_s`` from cold, then derates toward the continuous curve
``min(continuous_torque_nm, continuous_power_kw / omega)`` (never above the peak curve) with the
budget of :mod:`.rating`, the torque relative to the continuous curve being the rated quantity.
"""
import math
from typing import NamedTuple

import numpy as np
from pydantic import Field, model_validator

from . import rating
from ..core import layout
from ..core.interp import cell, lookup2
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, AuditRow, Channel
from ..core.schema import Section
from ..units import KW_PER_W, RPM_TO_RADPS


class MotorConfig(Section):
    peak_torque_nm: float = Field(gt=0, lt=2000,
                                  description="peak torque, constant up to base_speed_rpm (the peak curve)")
    base_speed_rpm: float = Field(gt=100, lt=20000,
                                  description="speed up to which the peak torque holds")
    torque_falloff_exponent: float = Field(1.0, ge=0.5, le=3.0, description="T ~ (base/w)^k above base")
    max_power_kw: float = Field(gt=0, description="inverter-limited peak mechanical power")
    continuous_torque_nm: float = Field(gt=0,
                                        description="continuous torque rating (the curve rating_limit derates toward)")
    continuous_power_kw: float = Field(gt=0,
                                       description="continuous power rating (the curve rating_limit derates toward)")
    max_speed_rpm: float = Field(gt=1000,
                                 description="no torque above this speed")
    inertia_kgm2: float = Field(ge=0, lt=2,
                                description="rotor inertia")
    efficiency_scale: float = Field(1.0, gt=0.3, le=1.0,
                                    description="the efficiency map is multiplied by this (not the loss model)")
    min_efficiency: float = Field(gt=0, lt=0.5, description="floor of the efficiency map")
    copper_loss_w_per_nm2: float = Field(ge=0,
                                         description="loss model: copper losses k_cu T^2")
    iron_loss_coefficient: float = Field(ge=0, description="loss model: iron losses k_fe omega^1.5",
                                         json_schema_extra={"unit": "W/(rad/s)^1.5"})
    windage_loss_coefficient: float = Field(ge=0, description="loss model: windage losses k_w omega^2",
                                            json_schema_extra={"unit": "W/(rad/s)²"})
    constant_loss_w: float = Field(0.0, ge=0,
                                   description="loss model: constant loss p0 at any speed and torque")
    use_loss_map: bool = Field(False, description="the loss model instead of the efficiency map ("
                                                  "efficiency_scale does not apply)")
    regen_cut_off_rpm: float = Field(ge=0, description="regeneration off below")
    regen_resume_rpm: float = Field(ge=0, description="regeneration back on above")
    rating_limit: bool = Field(False, description="derate from the peak to the continuous curve after "
                                                  "peak_duration_s at peak")
    peak_duration_s: float = Field(gt=0, le=3600, description="time at peak torque from cold before "
                                                                   "the rating limit starts to derate")

    @model_validator(mode="after")
    def _ratings(self):
        if self.rating_limit and not (rating.MIN_CONTINUOUS_SHARE * self.peak_torque_nm
                                      <= self.continuous_torque_nm < self.peak_torque_nm):
            raise ValueError(f"continuous_torque_nm ({self.continuous_torque_nm:g}) must be below peak_torque_nm "
                             f"({self.peak_torque_nm:g}) and at least {rating.MIN_CONTINUOUS_SHARE:g} of it when "
                             "rating_limit is on")
        if self.rating_limit and self.continuous_power_kw < rating.MIN_CONTINUOUS_SHARE * self.max_power_kw:
            raise ValueError(f"continuous_power_kw ({self.continuous_power_kw:g}) must be at least "
                             f"{rating.MIN_CONTINUOUS_SHARE:g} of max_power_kw ({self.max_power_kw:g}) when "
                             "rating_limit is on")
        if self.rating_limit and self.continuous_power_kw > self.max_power_kw:
            raise ValueError(f"continuous_power_kw ({self.continuous_power_kw:g}) must not exceed max_power_kw "
                             f"({self.max_power_kw:g}) when rating_limit is on")
        return self


N_SPEED = 97
N_TORQUE = 61


class Motor(NamedTuple):
    peak_torque_nm: float
    base_radps: float
    falloff: float
    max_power_w: float
    max_radps: float
    inertia_kgm2: float
    use_loss_map: bool
    regen_off_radps: float
    regen_on_radps: float
    w0: float
    dw: float
    t0: float
    dt_nm: float
    eff: np.ndarray    # [speed, |torque|], scaled
    loss_w: np.ndarray  # [speed, |torque|]
    rating_limit: bool
    cont_torque_nm: float
    cont_power_w: float
    rating_tau_s: float


def loss_model_w(cfg: MotorConfig, w, t):
    """Motor losses [W] at speed w [rad/s] and torque t [N m] (vectorised)."""
    w = np.abs(np.asarray(w, float))
    t = np.abs(np.asarray(t, float))
    return (cfg.copper_loss_w_per_nm2 * t * t + cfg.iron_loss_coefficient * w ** 1.5
            + cfg.windage_loss_coefficient * w * w + cfg.constant_loss_w)


def efficiency_map(cfg: MotorConfig, w, t):
    """Scaled efficiency map of the loss model, floored at ``min_efficiency``."""
    p = np.abs(np.asarray(w, float) * np.asarray(t, float))
    with np.errstate(invalid="ignore", divide="ignore"):
        eta = np.where(p > 0, p / (p + loss_model_w(cfg, w, t)), 0.0)
    return np.maximum(eta * cfg.efficiency_scale, cfg.min_efficiency)


def peak_torque_curve_nm(cfg: MotorConfig, speed_rpm):
    w = np.maximum(np.asarray(speed_rpm, float) * RPM_TO_RADPS, 1e-9)
    wb = cfg.base_speed_rpm * RPM_TO_RADPS
    t = np.where(w <= wb, cfg.peak_torque_nm, cfg.peak_torque_nm * (wb / w) ** cfg.torque_falloff_exponent)
    t = np.minimum(t, cfg.max_power_kw * 1e3 / w)
    return np.where(w > cfg.max_speed_rpm * RPM_TO_RADPS, 0.0, t)


def rating_peak_ratio(cfg: MotorConfig) -> float:
    """Peak over continuous torque below base speed, the ratio the peak duration is set by."""
    return cfg.peak_torque_nm / cfg.continuous_torque_nm


def pack(cfg: MotorConfig) -> Motor:
    w_max = cfg.max_speed_rpm * RPM_TO_RADPS
    w = np.linspace(0.0, w_max, N_SPEED)
    t = np.linspace(0.0, cfg.peak_torque_nm * 1.05, N_TORQUE)
    eff = efficiency_map(cfg, w[:, None], t[None, :])
    loss = loss_model_w(cfg, w[:, None], t[None, :])
    tau = rating.time_constant_s(cfg.peak_duration_s, rating_peak_ratio(cfg)) if cfg.rating_limit else 0.0
    return Motor(cfg.peak_torque_nm, cfg.base_speed_rpm * RPM_TO_RADPS, cfg.torque_falloff_exponent,
                 cfg.max_power_kw * 1e3, w_max, cfg.inertia_kgm2, cfg.use_loss_map,
                 cfg.regen_cut_off_rpm * RPM_TO_RADPS, cfg.regen_resume_rpm * RPM_TO_RADPS,
                 0.0, w[1] - w[0], 0.0, t[1] - t[0], np.ascontiguousarray(eff), np.ascontiguousarray(loss),
                 cfg.rating_limit, cfg.continuous_torque_nm, cfg.continuous_power_kw * 1e3, tau)


@kernel_inline
def max_torque(mo, w):
    """Peak torque [N m] at speed w [rad/s] (w >= 0)."""
    if w > mo.max_radps:
        return 0.0
    t = mo.peak_torque_nm
    if w > mo.base_radps:
        if mo.falloff == 1.0:
            t = mo.peak_torque_nm * mo.base_radps / w
        else:
            t = mo.peak_torque_nm * math.pow(mo.base_radps / w, mo.falloff)
    if w > 0.0 and t * w > mo.max_power_w:
        t = mo.max_power_w / w
    return t


@kernel
def electrical_power(mo, w, t):
    """Electrical (AC side) power [W] for torque t at speed w; > 0 motoring, < 0 generating."""
    p_mech = t * w
    at = abs(t)
    if mo.use_loss_map:
        return p_mech + lookup2(mo.w0, mo.dw, mo.t0, mo.dt_nm, mo.loss_w, w, at)
    eta = lookup2(mo.w0, mo.dw, mo.t0, mo.dt_nm, mo.eff, w, at)
    if p_mech >= 0.0:
        return p_mech / eta
    return p_mech * eta


@kernel_inline
def generating_peak_torque(mo, w, t_max):
    """The generating torque in [0, t_max] at which the motor gives its AC side the most at speed w [rad/s],
    with the loss model (``use_loss_map``). The loss table is convex in the torque at every speed (copper
    k_cu T^2), and its bilinear interpolation is, at a given speed, linear between the torque nodes with
    slopes that rise node by node; the generated power T w less the loss is then largest at the first node
    whose segment's loss slope reaches w (beyond it the loss grows faster than the generation): found by
    bisection over the segments' slopes, a handful of table reads. t_max if no segment below it does
    (past the table's last node the loss is held, its slope zero)."""
    ny = mo.loss_w.shape[1]
    i, wx = cell(mo.w0, mo.dw, mo.loss_w.shape[0], w)   # the speed's cell, as lookup2 reads the table
    # the segment t_max lies in first: if its slope is below w, so are all before it (the slopes rise), and
    # the answer is t_max (at speed, where the generation outgrows the loss up to full torque, the usual case)
    j = min(max(int((t_max - mo.t0) / mo.dt_nm), 0), ny - 2)
    d = ((1.0 - wx) * (mo.loss_w[i, j + 1] - mo.loss_w[i, j]) + wx * (mo.loss_w[i + 1, j + 1] - mo.loss_w[i + 1, j]))
    if d < w * mo.dt_nm:
        return t_max
    lo = 0
    hi = ny - 1          # ny - 1: no segment's slope reaches w
    while lo < hi:
        mid = (lo + hi) // 2
        d = ((1.0 - wx) * (mo.loss_w[i, mid + 1] - mo.loss_w[i, mid])
             + wx * (mo.loss_w[i + 1, mid + 1] - mo.loss_w[i + 1, mid]))
        if d >= w * mo.dt_nm:
            hi = mid
        else:
            lo = mid + 1
    if lo >= ny - 1:
        return t_max
    return min(mo.t0 + lo * mo.dt_nm, t_max)


@kernel_inline
def continuous_torque(mo, w):
    """Continuous torque [N m] at speed w [rad/s]: min(T_cont, P_cont / w), never above the peak curve."""
    t = mo.cont_torque_nm
    if w > 0.0 and t * w > mo.cont_power_w:
        t = mo.cont_power_w / w
    return min(t, max_torque(mo, w))


@kernel_inline
def rating_factor(mo, w, h):
    """Available / peak torque (0-1] at speed w in rating state h; 1 without ``rating_limit``."""
    if not mo.rating_limit:
        return 1.0
    t_pk = max_torque(mo, w)
    if t_pk <= 0.0:
        return 1.0
    return rating.limit(h, continuous_torque(mo, w), t_pk) / t_pk


@kernel_inline
def rating_step(mo, h, w, t, dt):
    """The rating state after dt at torque t [N m] and speed w [rad/s] (stays 0 without ``rating_limit``)."""
    if not mo.rating_limit:
        return h
    t_c = continuous_torque(mo, w)
    x = abs(t) / t_c if t_c > 0.0 else 0.0
    return rating.step(h, x, mo.rating_tau_s, dt)

# the motor's state between steps (layout.state_dtype)
STATE = (
    ("rating", np.float64, 0.0, "peak/continuous rating state of the torque (rating.py)"),
)


# the motor's books (layout.book_layout)
ACCOUNTS = (
    Account("motor_elec_pos", "J", "flow", "AC power into the motor, motoring"),
    Account("motor_elec_neg", "J", "flow", "AC power out of the motor, generating (negative)"),
    Account("motor_mech_pos", "J", "flow", "the motor's shaft output, motoring"),
    Account("motor_mech_neg", "J", "flow", "the motor's shaft output, generating (negative)"),
    Account("motor_rating_limited_s", "s", "statistic", "time the motor's torque was held below peak by its rating"),
    Account("motor_off_fault_s", "s", "statistic", "time the motor was disabled by an injected fault"),
)
AUDIT_ROWS = (
    AuditRow("motor", {"motor_elec_pos": 1.0}, {"motor_elec_neg": 1.0}, {"motor_mech_pos": 1.0}, {"motor_mech_neg": 1.0}),
)
CHANNELS = (
    Channel("motor_speed_rpm", "rpm", "float", "held", "motor speed"),
    Channel("motor_torque_nm", "N m", "float", "zero", "motor shaft torque (< 0 generating)"),
    Channel("motor_mech_power_kw", "kW", "float", "zero", "motor shaft power"),
    Channel("motor_elec_power_kw", "kW", "float", "zero", "motor AC power"),
    Channel("motor_derate", "-", "float", "held", "available / peak torque, 0-1: the thermal derate times the rating limit"),
    Channel("motor_available", "-", "int", "held", "1: the motor is available (no fault)"),
    Channel("motor_overload", "-", "float", "held", "the motor's peak-duration budget h: 0 cold, 1 held to the continuous "
            "rating (always 0 with the rating limit off)"),
)


# where the motor books its electrical accounts and writes their channels, within its own declarations
ELEC_POS, ELEC_NEG = layout.offset(ACCOUNTS, "motor_elec_pos"), layout.offset(ACCOUNTS, "motor_elec_neg")
RATING_LIMITED = layout.offset(ACCOUNTS, "motor_rating_limited_s")
ELEC_POWER, OVERLOAD = layout.offset(CHANNELS, "motor_elec_power_kw"), layout.offset(CHANNELS, "motor_overload")
MECH_POS, MECH_NEG = layout.offset(ACCOUNTS, "motor_mech_pos"), layout.offset(ACCOUNTS, "motor_mech_neg")
SPEED, TORQUE, MECH_POWER = (layout.offset(CHANNELS, "motor_speed_rpm"), layout.offset(CHANNELS, "motor_torque_nm"),
                             layout.offset(CHANNELS, "motor_mech_power_kw"))


@kernel_inline
def book_mechanical(acc, a0, out, row, c0, w, t, dt):
    """Books the motor's shaft power at the speed ``w`` [rad/s] where it is booked (the step's mean) and
    torque ``t`` [N m] (> 0 motoring) into its accounts, from ``acc[a0]``, and writes its shaft channels in
    an output row (``row >= 0``), from ``out[row, c0]``."""
    p = t * w
    layout.book_signed(acc, a0 + MECH_POS, a0 + MECH_NEG, p, dt)
    if row >= 0:
        out[row, c0 + SPEED] = w / RPM_TO_RADPS
        out[row, c0 + TORQUE] = t
        out[row, c0 + MECH_POWER] = p * KW_PER_W


@kernel_inline
def book_electrical(mo, acc, a0, out, row, c0, p_elec, rating_factor, h_after, dt):
    """Books the motor's AC power ``p_elec`` [W] (> 0 motoring) and the time its rating held it below peak
    (``rating_factor`` < 1) into its accounts, from ``acc[a0]``, and writes their channels (with the rating
    state after the step, ``h_after``) in an output row (``row >= 0``), from ``out[row, c0]``."""
    layout.book_signed(acc, a0 + ELEC_POS, a0 + ELEC_NEG, p_elec, dt)
    if rating_factor < 1.0:
        acc[a0 + RATING_LIMITED] += dt
    if row >= 0:
        out[row, c0 + ELEC_POWER] = p_elec * KW_PER_W
        out[row, c0 + OVERLOAD] = h_after
