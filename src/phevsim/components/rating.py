"""Peak and continuous ratings of a power device (docs/spec.md §7, §8: derating from peak to continuous).

A motor or a battery pack may run above its continuous rating, up to its peak rating, for a limited
time. Its controller protects it with an I²t-style budget. phevsim models that budget as a
normalised heating state ``h`` with first-order dynamics. Losses go as the square of the current,
and the current goes as the torque (motor) or is the current itself (pack):

    dh/dt = (r - h) / tau,      r = (x / x_continuous)^2

``h = 1`` is the steady state at the continuous rating. The limit the controller allows is the peak
rating while ``h <= KNEE``. It falls linearly to the continuous rating at ``h = 1``, and stays there
above it. The limit never drops below the continuous rating, so the device is never switched off by
this. Sustained demand settles at ``h = 1`` on the continuous rating.

``tau`` follows from the device's peak duration ``t_p``: from cold (``h = 0``) at the peak ratio
``r_p = (x_peak / x_continuous)^2`` the limit starts to fall after exactly ``t_p``:

    tau = t_p / ln(r_p / (r_p - KNEE))

The step is the exact solution for ``r`` held over the step. While the limit binds, though, ``r``
follows ``h`` (slope ``-2 (ratio - 1) / (1 - KNEE)`` at ``h = 1``), and a step too long for ``tau``
would overshoot and chatter: :func:`max_step_s` is the longest step for which the approach to the
continuous rating stays monotone, and the simulation refuses a longer one. The model is a budget, not
a temperature: the thermal model (thermal.py) derates on temperature as well, and the motor's two
factors multiply.
"""
import math

from ..core.jit import kernel_inline

KNEE = 0.9   # h at which the limit starts to fall from peak to continuous
MIN_CONTINUOUS_SHARE = 0.05   # a continuous rating below 5 % of the peak is refused


def time_constant_s(peak_duration_s: float, peak_ratio: float) -> float:
    """``tau`` [s] for a peak duration and a peak-to-continuous ratio (> 1) of the rated quantity."""
    r_p = peak_ratio * peak_ratio
    return peak_duration_s / -math.log1p(-KNEE / r_p)


def max_step_s(tau_s: float, peak_ratio: float) -> float:
    """Longest step [s] for which the state approaches the continuous rating without overshoot: the
    map h -> h' has a slope (1 - e) r' + e >= 0 at h = 1, e = exp(-dt / tau), r' = -2 (ratio - 1) / (1 - KNEE)."""
    slope = 2.0 * (peak_ratio - 1.0) / (1.0 - KNEE)
    return -tau_s * math.log1p(-1.0 / (1.0 + slope))


@kernel_inline
def step(h, x_ratio, tau_s, dt):
    """The heating state after dt [s] at ``x / x_continuous = x_ratio`` (exact for a constant ratio)."""
    r = x_ratio * x_ratio
    return r + (h - r) * math.exp(-dt / tau_s)


@kernel_inline
def peak_share(h):
    """Share (0-1) of the peak-over-continuous margin the device may use in state h."""
    if h <= KNEE:
        return 1.0
    if h >= 1.0:
        return 0.0
    return (1.0 - h) / (1.0 - KNEE)


@kernel_inline
def limit(h, x_continuous, x_peak):
    """The allowed limit in state h: between the continuous and the peak rating."""
    if x_peak <= x_continuous:
        return x_peak
    return x_continuous + (x_peak - x_continuous) * peak_share(h)
