"""Energy storage system (docs/spec.md §8): lithium iron phosphate pack, nominal 340 V, 19-20 kWh.

Assumed configuration (the specification's, an assumption to be stated as such): 103 cells in series x 3 in
parallel of 20 Ah prismatic LFP cells: 60 Ah, 103 x 3.3 V = 340 V, about 20 kWh.

* OCV(SOC) per cell, a phenomenological LFP curve: a gently sloped plateau with exponential knees
  at both ends, ``ocv = v_plateau + slope (soc - 0.5) - a_lo exp(-soc / w_lo) + a_hi exp(-(1-soc)/w_hi)``,
  and optionally the step between LFP/graphite's two plateaus (the graphite's staging),
  ``+ step (1 / (1 + exp(-(soc - soc_step) / w_step)) - 1/2)``;
* cell resistance R(SOC, charging|discharging) = r (1 + k_lo exp(-soc / w_r)) (rises near empty);
* terminal voltage ``V = OCV + I R`` with the specification's sign (I > 0 charging); inside the kernel the
  discharge current is positive;
* SOC from current and capacity with a coulombic efficiency on charge and on discharge;
* current limits (peak) that taper to zero near empty and full, and voltage limits, give the
  available charge/discharge power;
* peak and continuous discharge ratings (``rating_limit``, docs/spec.md §8; off in thesis and original): the peak
  discharge current is allowed for ``peak_duration_s`` from cold, then the limit derates toward
  ``continuous_discharge_current_a`` with the budget of :mod:`.rating` (charge current loads it too).
"""
import math
from typing import NamedTuple

import numpy as np
from pydantic import Field, model_validator

from . import rating
from ..core import layout
from ..core.interp import lookup1
from ..core.jit import kernel_inline
from ..core.layout import Account, AuditRow, Channel
from ..core.schema import Section
from ..units import C_PER_AH, KW_PER_W


class BatteryConfig(Section):
    cells_series: int = Field(ge=1, le=400,
                              description="cells in series", json_schema_extra={"unit": "-"})
    cells_parallel: int = Field(ge=1, le=50,
                                description="cells in parallel", json_schema_extra={"unit": "-"})
    cell_capacity_ah: float = Field(gt=0, lt=500,
                                    description="capacity of one cell")
    ocv_plateau_v: float = Field(gt=1, lt=5,
                                 description="cell open-circuit voltage at the plateau's middle (SOC 0.5)")
    ocv_slope_v: float = Field(ge=0, lt=1,
                               description="open-circuit voltage rise across the plateau from SOC 0 to 1")
    ocv_low_knee_v: float = Field(ge=0, lt=2,
                                  description="open-circuit voltage fall near empty (a_lo exp(-soc / w_lo))")
    ocv_low_knee_width: float = Field(gt=0, lt=0.5,
                                      description="SOC width w_lo of the knee near empty")
    ocv_high_knee_v: float = Field(ge=0, lt=2,
                                   description="open-circuit voltage rise near full (a_hi exp(-(1 - soc) / w_hi))")
    ocv_high_knee_width: float = Field(gt=0, lt=0.5,
                                       description="SOC width w_hi of the knee near full")
    ocv_step_v: float = Field(0.0, ge=0, lt=0.2, description="the step between the two plateaus (0: one plateau)")
    ocv_step_soc: float = Field(gt=0.05, lt=0.95, description="the SOC of the step between the plateaus")
    ocv_step_width: float = Field(gt=0.005, lt=0.3, description="the width of that step (logistic)")
    cell_resistance_discharge_ohm: float = Field(gt=0, lt=0.1,
                                                 description="cell internal resistance r when discharging")
    cell_resistance_charge_ohm: float = Field(gt=0, lt=0.1,
                                              description="cell internal resistance r when charging")
    resistance_low_soc_factor: float = Field(0.0, ge=0,
                                             description="resistance rise near empty: R = r (1 + k_lo exp(-soc / w_r)), k_lo")
    resistance_low_soc_width: float = Field(gt=0,
                                            description="SOC width w_r of the resistance rise near empty")
    coulombic_efficiency: float = Field(gt=0.5, le=1.0,
                                        description="charge efficiency of the cells, on charge and on discharge")
    max_discharge_current_a: float = Field(gt=0, description="pack, peak (10 s; about 10 C)")
    max_charge_current_a: float = Field(gt=0, description="pack, peak")
    continuous_discharge_current_a: float = Field(gt=0,
                                                  description="pack, continuous (the limit rating_limit derates toward)")
    cell_voltage_min_v: float = Field(gt=0,
                                      description="lowest cell terminal voltage (limits the discharge power)")
    cell_voltage_max_v: float = Field(gt=0,
                                      description="highest cell terminal voltage (limits the charge power)")
    taper_soc_width: float = Field(gt=0, lt=0.5, description="current limits taper over this SOC near 0 and 1")
    bus_resistance_ohm: float = Field(0.0, ge=0, lt=1.0, description="pack-to-inverter wiring (HV bus I^2R losses)")
    rating_limit: bool = Field(False, description="derate the discharge current from peak to continuous after "
                                                  "peak_duration_s at peak")
    peak_duration_s: float = Field(gt=0, le=3600, description="time at the peak discharge current from "
                                                                   "cold before the rating limit derates")

    @model_validator(mode="after")
    def _voltage_window(self):
        if self.rating_limit and not (rating.MIN_CONTINUOUS_SHARE * self.max_discharge_current_a
                                      <= self.continuous_discharge_current_a < self.max_discharge_current_a):
            raise ValueError(f"continuous_discharge_current_a ({self.continuous_discharge_current_a:g} A) must be "
                             f"below max_discharge_current_a ({self.max_discharge_current_a:g} A) and at least "
                             f"{rating.MIN_CONTINUOUS_SHARE:g} of it when rating_limit is on")
        if not self.cell_voltage_min_v < self.ocv_plateau_v < self.cell_voltage_max_v:
            raise ValueError(f"cell_voltage_min_v ({self.cell_voltage_min_v:g} V) < ocv_plateau_v "
                             f"({self.ocv_plateau_v:g} V) < cell_voltage_max_v ({self.cell_voltage_max_v:g} V) "
                             "must hold")
        # at a current limit the SOC taper band must last long enough for any time step (<= 0.5 s) to
        # stop the pack at 0 or 1 SOC: its time constant Q * taper / I_max is at least 1 s
        q_c = self.cells_parallel * self.cell_capacity_ah * C_PER_AH
        for name, i_max, q in (("max_discharge_current_a", self.max_discharge_current_a,
                                q_c * self.coulombic_efficiency),
                               ("max_charge_current_a", self.max_charge_current_a, q_c / self.coulombic_efficiency)):
            tau_s = q * self.taper_soc_width / i_max
            if tau_s < MIN_TAPER_TIME_S:
                raise ValueError(f"a {self.cells_parallel * self.cell_capacity_ah:g} Ah pack at {name} "
                                 f"{i_max:g} A crosses its {self.taper_soc_width:g} SOC taper in {tau_s:.2g} s "
                                 f"(at least {MIN_TAPER_TIME_S:g} s): lower the current limit or enlarge the pack")
        return self


N_SOC = 201
MIN_TAPER_TIME_S = 1.0


class Battery(NamedTuple):
    capacity_c: float
    coulombic_efficiency: float
    ocv_v: np.ndarray     # pack OCV on the SOC grid 0..1
    r_dis: np.ndarray     # pack resistance, discharging (cells; the bus wiring is r_bus)
    r_chg: np.ndarray
    r_bus: float
    dsoc: float
    i_dis_max: float
    i_chg_max: float
    v_min: float
    v_max: float
    taper: float
    rating_limit: bool
    i_dis_cont: float
    rating_tau_s: float


def cell_ocv_v(cfg: BatteryConfig, soc):
    s = np.clip(np.asarray(soc, float), 0.0, 1.0)
    step = cfg.ocv_step_v * (1.0 / (1.0 + np.exp(-(s - cfg.ocv_step_soc) / cfg.ocv_step_width)) - 0.5)
    return (cfg.ocv_plateau_v + cfg.ocv_slope_v * (s - 0.5) + step
            - cfg.ocv_low_knee_v * np.exp(-s / cfg.ocv_low_knee_width)
            + cfg.ocv_high_knee_v * np.exp(-(1.0 - s) / cfg.ocv_high_knee_width))


def cell_resistance_ohm(cfg: BatteryConfig, soc, charging: bool):
    s = np.clip(np.asarray(soc, float), 0.0, 1.0)
    r = cfg.cell_resistance_charge_ohm if charging else cfg.cell_resistance_discharge_ohm
    return r * (1.0 + cfg.resistance_low_soc_factor * np.exp(-s / cfg.resistance_low_soc_width))


def capacity_ah(cfg: BatteryConfig):
    return cfg.cells_parallel * cfg.cell_capacity_ah


def pack(cfg: BatteryConfig) -> Battery:
    s = np.linspace(0.0, 1.0, N_SOC)
    ns, npar = cfg.cells_series, cfg.cells_parallel
    return Battery(capacity_ah(cfg) * C_PER_AH, cfg.coulombic_efficiency, ns * cell_ocv_v(cfg, s),
                   ns * cell_resistance_ohm(cfg, s, False) / npar,
                   ns * cell_resistance_ohm(cfg, s, True) / npar,
                   cfg.bus_resistance_ohm, s[1] - s[0], cfg.max_discharge_current_a, cfg.max_charge_current_a,
                   ns * cfg.cell_voltage_min_v, ns * cfg.cell_voltage_max_v, cfg.taper_soc_width,
                   cfg.rating_limit, cfg.continuous_discharge_current_a, _rating_tau_s(cfg))


def _rating_tau_s(cfg: BatteryConfig) -> float:
    if not cfg.rating_limit:
        return 0.0   # unused
    return rating.time_constant_s(cfg.peak_duration_s, cfg.max_discharge_current_a / cfg.continuous_discharge_current_a)


def rating_peak_ratio(cfg: BatteryConfig) -> float:
    return cfg.max_discharge_current_a / cfg.continuous_discharge_current_a


@kernel_inline
def ocv(ba, soc):
    return lookup1(0.0, ba.dsoc, ba.ocv_v, soc)


@kernel_inline
def resistance(ba, soc, discharging):
    if discharging:
        return lookup1(0.0, ba.dsoc, ba.r_dis, soc)
    return lookup1(0.0, ba.dsoc, ba.r_chg, soc)


@kernel_inline
def current_limits(ba, soc, h=0.0):
    """(max discharge current, max charge current) [A, both >= 0], tapered and voltage-limited; h: the
    discharge rating state (used with ``rating_limit``)."""
    i_dis_max = ba.i_dis_max
    if ba.rating_limit:
        i_dis_max = rating.limit(h, ba.i_dis_cont, ba.i_dis_max)
    lo = soc / ba.taper
    hi = (1.0 - soc) / ba.taper
    lo = min(max(lo, 0.0), 1.0)
    hi = min(max(hi, 0.0), 1.0)
    e = ocv(ba, soc)
    r_dis = resistance(ba, soc, True)
    # never past the bus's maximum-power current OCV / 2 (R + R_bus): beyond it more current gives less power
    i_dis = min(i_dis_max * lo, max((e - ba.v_min) / r_dis, 0.0), e / (2.0 * (r_dis + ba.r_bus)))
    i_chg = min(ba.i_chg_max * hi, max((ba.v_max - e) / resistance(ba, soc, False), 0.0))
    return i_dis, i_chg


@kernel_inline
def power_limits(ba, soc, h=0.0):
    """(max discharge power, max charge power) [W, both >= 0] at the bus, after the wiring (h: the rating
    state)."""
    i_dis, i_chg = current_limits(ba, soc, h)
    e = ocv(ba, soc)
    return ((e - i_dis * (resistance(ba, soc, True) + ba.r_bus)) * i_dis,
            (e + i_chg * (resistance(ba, soc, False) + ba.r_bus)) * i_chg)


@kernel_inline
def current(ba, soc, p_bus, h=0.0):
    """Discharge current [A] (> 0 discharging) for a bus power p_bus [W] (> 0 drawn from the pack),
    delivered at the inverter's end of the wiring.

    Solves p = (OCV - I (R + R_bus)) I; a demand beyond the limits is clipped to the current limit
    (returns (current, clipped))."""
    e = ocv(ba, soc)
    r = resistance(ba, soc, p_bus >= 0.0) + ba.r_bus
    i_dis, i_chg = current_limits(ba, soc, h)
    disc = e * e - 4.0 * r * p_bus
    if disc < 0.0:
        return i_dis, True
    i = 2.0 * p_bus / (e + math.sqrt(disc))  # the root near p/e, stable for small p
    if i > i_dis:
        return i_dis, True
    if i < -i_chg:
        return -i_chg, True
    return i, False


@kernel_inline
def rating_step(ba, h, i, dt):
    """The rating state after dt at discharge current i [A] (stays put without ``rating_limit``). Charging
    current heats the pack as well, so it loads the same budget; only the discharge limit derates (no
    continuous charge rating is given)."""
    if not ba.rating_limit:
        return h
    return rating.step(h, abs(i) / ba.i_dis_cont, ba.rating_tau_s, dt)


@kernel_inline
def wiring_loss_power(ba, i):
    """I^2 R loss [W] of the HV wiring between the pack and the inverter (``bus_resistance_ohm``)."""
    return i * i * ba.r_bus


@kernel_inline
def terminal_voltage(ba, soc, i):
    """Voltage at the pack's terminals [V] (before the wiring)."""
    return ocv(ba, soc) - i * resistance(ba, soc, i >= 0.0)


@kernel_inline
def soc_rate(ba, i):
    """dSOC/dt [1/s] for discharge current i [A] with the coulombic efficiency on both ways."""
    if i >= 0.0:
        return -i / (ba.coulombic_efficiency * ba.capacity_c)
    return -i * ba.coulombic_efficiency / ba.capacity_c


@kernel_inline
def loss_power(ba, soc, i):
    """Internal losses [W] of the cells: I^2 R + coulombic loss at the OCV (the wiring's: wiring_loss_power)."""
    e = ocv(ba, soc)
    r = resistance(ba, soc, i >= 0.0)
    if i >= 0.0:
        coul = e * i * (1.0 / ba.coulombic_efficiency - 1.0)
    else:
        coul = -e * i * (1.0 - ba.coulombic_efficiency)
    return i * i * r + coul

# the pack's state between steps (layout.state_dtype)
STATE = (
    ("soc", np.float64, 0.0, "state of charge"),
    ("rating", np.float64, 0.0, "peak/continuous rating state of the discharge current (rating.py)"),
)


# the pack's books (layout.book_layout): its terminals, its internal loss, its stored energy and the HV
# wiring between the pack and the bus
ACCOUNTS = (
    Account("battery_out_pos", "J", "flow", "energy out of the terminals, discharging"),
    Account("battery_out_neg", "J", "flow", "energy into the terminals, charging (negative)"),
    Account("battery_loss", "J", "flow", "the internal (resistive and coulombic) loss"),
    Account("battery_loss_discharging", "J", "flow", "the internal loss while discharging"),
    Account("battery_stored_change", "J", "source", "the change of stored chemical energy; counted, negated, as the "
            "energy the pack released", label="battery_stored_released", sign=-1.0),
    Account("battery_unserved", "J", "source", "energy the bus drew beyond the pack's limit (shows a fault)",
            label="battery_limit_shortfall"),
    Account("battery_clipped_s", "s", "statistic", "time the pack current hit a limit the controller had not foreseen"),
    Account("battery_rating_limited_s", "s", "statistic", "time the pack's discharge was held below peak by its rating"),
    Account("wiring_loss_discharging", "J", "flow", "the HV wiring's I^2 R loss while discharging"),
    Account("wiring_loss_charging", "J", "flow", "the HV wiring's I^2 R loss while charging (booked negative)"),
)
AUDIT_ROWS = (
    # in: the chemical energy released (discharging) or stored (charging, negative); out: the terminals
    AuditRow("battery", {"battery_out_pos": 1.0, "battery_loss_discharging": 1.0},
             {"battery_out_neg": 1.0, "battery_loss": 1.0, "battery_loss_discharging": -1.0},
             {"battery_out_pos": 1.0}, {"battery_out_neg": 1.0}),
    # in: the pack's terminals; out: the bus (inverter and DC-DC)
    AuditRow("hv_wiring", {"battery_out_pos": 1.0}, {"battery_out_neg": 1.0},
             {"battery_out_pos": 1.0, "wiring_loss_discharging": -1.0},
             {"battery_out_neg": 1.0, "wiring_loss_charging": 1.0}),
)
CHANNELS = (
    Channel("battery_current_a", "A", "float", "zero", "pack current (> 0 charging)"),
    Channel("battery_voltage_v", "V", "float", "held", "pack terminal voltage"),
    Channel("battery_power_kw", "kW", "float", "zero", "pack terminal power (> 0 discharging)"),
    Channel("soc", "-", "float", "soc", "state of charge, 0-1"),
    Channel("battery_overload", "-", "float", "held", "the pack's peak-duration budget h: 0 cold, 1 held to the "
            "continuous rating (always 0 with the rating limit off)"),
)


# where the pack books its accounts and writes its channels, within its own declarations (book)
OUT_POS, OUT_NEG = layout.offset(ACCOUNTS, "battery_out_pos"), layout.offset(ACCOUNTS, "battery_out_neg")
LOSS, LOSS_DISCHARGING = layout.offset(ACCOUNTS, "battery_loss"), layout.offset(ACCOUNTS, "battery_loss_discharging")
STORED_CHANGE, UNSERVED = layout.offset(ACCOUNTS, "battery_stored_change"), layout.offset(ACCOUNTS, "battery_unserved")
CLIPPED, RATING_LIMITED = layout.offset(ACCOUNTS, "battery_clipped_s"), layout.offset(ACCOUNTS, "battery_rating_limited_s")
WIRING_DIS, WIRING_CHG = layout.offset(ACCOUNTS, "wiring_loss_discharging"), layout.offset(ACCOUNTS, "wiring_loss_charging")
CURRENT, VOLTAGE = layout.offset(CHANNELS, "battery_current_a"), layout.offset(CHANNELS, "battery_voltage_v")
POWER, SOC, OVERLOAD = (layout.offset(CHANNELS, "battery_power_kw"), layout.offset(CHANNELS, "soc"),
                        layout.offset(CHANNELS, "battery_overload"))


@kernel_inline
def book(ba, acc, a0, out, row, c0, i, v_terminal, p_terminal, p_loss, p_wiring, stored_j, soc, h_before, h_after,
         clipped, p_unserved, dt):
    """Books the pack's step into its accounts, from ``acc[a0]``, and writes its channels in an output row
    (``row >= 0``), from ``out[row, c0]``: current ``i`` (> 0 discharging), terminal voltage and power, internal
    and wiring losses [W], the stored energy's change [J], the SOC after the step, the rating state before and
    after it, whether the current was clipped and, then, the bus's draw beyond what the pack gave [W]."""
    layout.book_signed(acc, a0 + OUT_POS, a0 + OUT_NEG, p_terminal, dt)
    acc[a0 + LOSS] += p_loss * dt
    if i >= 0.0:
        acc[a0 + LOSS_DISCHARGING] += p_loss * dt
    acc[a0 + STORED_CHANGE] += stored_j
    layout.book_signed(acc, a0 + WIRING_DIS, a0 + WIRING_CHG, p_wiring if i >= 0.0 else -p_wiring, dt)
    if ba.rating_limit and rating.peak_share(h_before) < 1.0:
        acc[a0 + RATING_LIMITED] += dt
    if clipped:
        acc[a0 + CLIPPED] += dt
        # the pack could not deliver what the bus drew: booked, so the audit shows it
        acc[a0 + UNSERVED] += p_unserved * dt
    if row >= 0:
        out[row, c0 + CURRENT] = -i
        out[row, c0 + VOLTAGE] = v_terminal
        out[row, c0 + POWER] = p_terminal * KW_PER_W
        out[row, c0 + SOC] = soc
        out[row, c0 + OVERLOAD] = h_after
