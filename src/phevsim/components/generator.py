"""Generator: the series hybrid's engine-driven machine on the high-voltage bus (the ``series`` preset).

With ``generator.enabled`` the car is a series hybrid: the engine no longer reaches the wheels (no gear
is ever engaged, the transmission and the front differential only turn with the front wheels) and
drives this generator, directly coupled, whose output feeds the bus beside the pack; the rear motor
alone drives the car. Off (every other preset) nothing of this module runs.

The machine and its inverter are one efficiency from shaft to bus (an assumption: the structure, not a
particular machine, is what the series preset shows):

    P_bus = efficiency * P_shaft,    loss = P_shaft - P_bus >= 0

The genset's supervisory strategy (charge sustaining by power following) is the controller's part of
the series car and lives here with the generator it commands:

* the genset runs when the vehicle's mode logic runs the engine (charge sustaining), else it is off;
* it is asked for the power the bus takes (motor and DC-DC) plus a correction toward the CS target SOC,
  ``(cs_target_soc - soc) * E_pack / soc_recovery_s`` (so a SOC error is worked off over about
  ``soc_recovery_s``), within [0, max_power_kw] and within what the pack can take on top;
* the engine runs at the speed of its best brake efficiency for that shaft power (the operating line,
  computed once from the engine's fuel map when the vehicle is packed), moving toward it at most
  ``speed_rate_rpm_per_s``; its torque is the generator's plus what accelerates its rotor (the rotor's
  energy is booked as stored, as the free rotor of the converter's is), within the full-load torque;
  slowing down, the rotor's energy goes into the generator, or into the engine's own friction with the
  fuel cut.
"""
from typing import ClassVar, NamedTuple

import numpy as np
from pydantic import Field
from scipy.interpolate import RegularGridInterpolator

from ..core.interp import lookup1
from ..core import layout
from ..core.jit import kernel, kernel_inline
from ..core.layout import Account, AuditRow, Channel
from ..core.schema import Section
from ..units import KW_PER_W, RPM_TO_RADPS

N_LINE = 61           # points of the operating line, from no power to the most the genset gives
N_LINE_SPEEDS = 240   # engine speeds tried for each power
TORQUE_MARGIN = 0.9   # the line keeps 10 % of the full-load torque for the rotor's acceleration
CHARGE_MARGIN = 0.95  # the genset leaves 5 % of what the pack can take unused (the pack's limit is read at the step's start)


class GeneratorConfig(Section):
    enabled: bool = Field(False, description="series hybrid: the engine drives this generator on the high-voltage bus "
                                             "and never the wheels; off: the engine drives the front axle")
    max_power_kw: float = Field(0.0, ge=0, le=500, description="the most electrical power the generator delivers "
                                                               "to the bus (0: no generator)")
    efficiency: float | None = Field(None, gt=0.5, le=1.0, description="shaft to bus, the machine and its inverter "
                                                                       "together, at every operating point (needed "
                                                                       "when enabled)")
    speed_rate_rpm_per_s: float | None = Field(None, gt=0, le=20000, description="the fastest the genset's speed "
                                                                                 "moves toward its operating line "
                                                                                 "(needed when enabled)")
    soc_recovery_s: float | None = Field(None, gt=0, le=36000, description="the time over which the power follower "
                                                                           "works off an error of the SOC from the CS "
                                                                           "target (needed when enabled)")

    NEEDED_WHEN_ENABLED: ClassVar[tuple] = ("efficiency", "speed_rate_rpm_per_s", "soc_recovery_s")


class Generator(NamedTuple):
    enabled: bool
    max_power_w: float    # at the bus
    efficiency: float
    rate_radps2: float
    soc_gain_w: float     # bus power per unit of SOC error
    line_dp: float        # the operating line: engine speed [rad/s] at shaft powers 0, dp, 2 dp, ... [W]
    line_w: np.ndarray


def operating_line(en, p_shaft_max_w: float):
    """(power step [W], best-efficiency engine speed [rad/s] at each shaft power from 0 to
    ``p_shaft_max_w``): at each power, the speed of least fuel among those whose torque is within
    TORQUE_MARGIN of the full load; never falling as the power rises (no speed jumps back)."""
    n_w, n_t = en.fuel_kgps.shape
    w_grid = en.w0 + en.dw * np.arange(n_w)
    t_grid = en.t0 + en.dt_nm * np.arange(n_t)
    fuel = RegularGridInterpolator((w_grid, t_grid), en.fuel_kgps, bounds_error=False, fill_value=None)
    w_try = np.linspace(en.idle_radps, en.max_radps * 0.98, N_LINE_SPEEDS)
    wot = np.interp(w_try, w_grid, en.wot_nm)
    p = np.linspace(0.0, p_shaft_max_w, N_LINE)
    line = np.empty(N_LINE)
    for i, pi in enumerate(p):
        t = pi / w_try
        ok = t <= TORQUE_MARGIN * wot
        if pi <= 0.0 or not ok.any():
            line[i] = en.idle_radps if pi <= 0.0 else w_try[np.argmax(wot * w_try)]
            continue
        f = fuel(np.column_stack([w_try[ok], t[ok]]))
        line[i] = w_try[ok][int(np.argmin(f))]
    line = np.maximum.accumulate(line)
    dp = p[1] - p[0] if p_shaft_max_w > 0.0 else 1.0
    return dp, np.ascontiguousarray(line)


def shaft_power_limit_w(en) -> float:
    """The most shaft power the engine gives on the operating line's torque margin."""
    n_w = en.wot_nm.shape[0]
    w = en.w0 + en.dw * np.arange(n_w)
    ok = (w >= en.idle_radps) & (w <= en.max_radps * 0.98)
    return float(np.max(TORQUE_MARGIN * en.wot_nm[ok] * w[ok]))


def pack(cfg: GeneratorConfig, engine_cfg, battery_cfg) -> Generator:
    """The kernel's generator; its operating line from the engine (packed here again, only when the
    generator is on) and its SOC gain from the pack's energy (capacity times mean open-circuit voltage)."""
    if not cfg.enabled or cfg.max_power_kw <= 0.0:
        return Generator(False, 0.0, 1.0, 1.0, 0.0, 1.0, np.zeros(2))
    from . import battery, engine
    en = engine.pack(engine_cfg)
    ba = battery.pack(battery_cfg)
    pack_energy_j = ba.capacity_c * float(np.mean(ba.ocv_v))
    p_max = min(cfg.max_power_kw * 1e3, cfg.efficiency * shaft_power_limit_w(en))
    dp, line = operating_line(en, p_max / cfg.efficiency)
    return Generator(True, p_max, cfg.efficiency, cfg.speed_rate_rpm_per_s * RPM_TO_RADPS,
                     pack_energy_j / cfg.soc_recovery_s, dp, line)


@kernel
def bus_power(gn, p_shaft_w):
    """Power [W] the generator delivers to the bus for a shaft power ``p_shaft_w`` (>= 0)."""
    return gn.efficiency * p_shaft_w


@kernel
def shaft_power(gn, p_bus_w):
    """Shaft power [W] that delivers ``p_bus_w`` to the bus."""
    return p_bus_w / gn.efficiency


@kernel
def power_request(gn, p_bus_demand_w, p_charge_max_w, soc, target_soc):
    """The power follower: the bus power [W] asked of the genset for a bus demand ``p_bus_demand_w`` (motor
    and DC-DC, W, < 0 regenerating) with the pack able to take ``p_charge_max_w``: the demand plus the
    SOC's correction toward ``target_soc``, within [0, the generator's rating] and within what the bus
    and the pack take together."""
    p = p_bus_demand_w + gn.soc_gain_w * (target_soc - soc)
    p = min(p, gn.max_power_w, p_bus_demand_w + p_charge_max_w)
    return max(p, 0.0)


@kernel
def line_speed(gn, p_shaft_w):
    """The operating line's engine speed [rad/s] for a shaft power [W]."""
    return lookup1(0.0, gn.line_dp, gn.line_w, p_shaft_w)


# the genset's state between steps (layout.state_dtype)
STATE = (
    ("speed_radps", np.float64, 0.0, "the genset's (engine's) speed at the last step's end (0: off)"),
)


# the genset's books (layout.book_layout): the engine's shaft power into the generator, its output to the bus
ACCOUNTS = (
    Account("generator_in", "J", "flow", "the engine's shaft power into the generator"),
    Account("generator_out", "J", "flow", "the generator's (with its inverter) output to the bus"),
)
AUDIT_ROWS = (
    AuditRow("generator", {"generator_in": 1.0}, {}, {"generator_out": 1.0}, {}),
)
CHANNELS = (
    Channel("generator_power_kw", "kW", "float", "zero", "the generator's power to the bus"),
)


# where the generator books its accounts and writes its channel, within its own declarations
IN, OUT = layout.offset(ACCOUNTS, "generator_in"), layout.offset(ACCOUNTS, "generator_out")
POWER = layout.offset(CHANNELS, "generator_power_kw")


@kernel_inline
def book(acc, a0, out, row, c0, p_shaft, p_bus, dt):
    """Books the engine's shaft power into the generator and the generator's output to the bus [W] into its
    accounts, from ``acc[a0]``, and writes its power in an output row (``row >= 0``), from ``out[row, c0]``."""
    acc[a0 + IN] += p_shaft * dt
    acc[a0 + OUT] += p_bus * dt
    if row >= 0:
        out[row, c0 + POWER] = p_bus * KW_PER_W
