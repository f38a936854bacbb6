"""Competition energy metrics (docs/spec.md, 13. Metrics): utility factors and well-to-wheel factors, as data."""
from __future__ import annotations

import math
from importlib import resources

import yaml

from ..errors import InputError

# SAE J2841 utility factor curves: UF(d) = 1 - exp(-sum_i c_i (d / ND)^i), d in miles
UTILITY_FACTORS = {
    "fleet": {"nd_mi": 399.0, "c": [10.52, -7.282, -26.37, 79.08, -77.36, 26.07]},
    "multiday": {"nd_mi": 400.0, "c": [13.1, -18.7, 5.22, 8.15, 3.53, -1.34, -4.01, -3.90, -1.15, 3.88]},
}


def utility_factor(cd_range_mi: float, curve: str = "fleet") -> float:
    """SAE J2841 utility factor of a charge-depleting range [mi]."""
    if curve not in UTILITY_FACTORS:
        raise InputError(f"--uf {curve!r}: choose {', '.join(UTILITY_FACTORS)}")
    if cd_range_mi <= 0:
        return 0.0
    p = UTILITY_FACTORS[curve]
    x = cd_range_mi / p["nd_mi"]
    s = sum(c * x ** (i + 1) for i, c in enumerate(p["c"]))
    return 1.0 - math.exp(-s)


# Charge balance (SAE J1711): a charge-sustaining fuel figure counts only if the net battery energy is
# within 1 % of the fuel energy. The corrected figures convert the net battery energy into the fuel
# that would have made it (or that it saved) at this fuel-to-stored-battery-energy path efficiency:
# the slope of fuel energy against net battery energy over CS runs from several initial SOCs, measured
# on thesis by bench/charge_correction.py (UDDS 0.217, HWFET 0.182; their mean 0.20). A fixed figure,
# so that two vehicles or two runs are corrected alike (docs/model.md, "Charge balance").
CHARGE_CORRECTION_EFFICIENCY = 0.20


def net_energy_pct_of_fuel(battery_net_j: float, fuel_j: float):
    """The pack's net energy change (SAE J1711's NEC, net_energy_change_kwh: > 0 the pack gave energy) in %
    of the fuel energy; null without fuel."""
    return 100.0 * battery_net_j / fuel_j if fuel_j > 0 else None


def charge_corrected_fuel_j(fuel_j: float, battery_net_j: float):
    """The fuel energy with the net battery energy converted to fuel (CHARGE_CORRECTION_EFFICIENCY);
    null without fuel, or when the correction would leave no fuel at all (the pack did the driving)."""
    if fuel_j <= 0:
        return None
    corrected = fuel_j + battery_net_j / CHARGE_CORRECTION_EFFICIENCY
    return corrected if corrected > 0 else None


# EPA label adjustment (40 CFR 600.210-12(a), the derived 5-cycle equations): the label figure from the
# unadjusted city (FTP, here the UDDS) or highway (HFET) fuel economy in mpg; electric consumption is
# divided by 0.7 (the label's adjustment of city and highway electric energy consumption).
EPA_DERIVED_5CYCLE = {"city": (0.003259, 1.1805), "highway": (0.001376, 1.3466)}
EPA_ELECTRIC_FACTOR = 0.7
EPA_CYCLE_TYPE = {"udds": "city", "505": "city", "hwfet": "highway"}


def epa_label_mpg(unadjusted_mpg, kind: str):
    """Label fuel economy [mpg] = 1 / (intercept + slope / unadjusted mpg)."""
    if unadjusted_mpg is None or unadjusted_mpg <= 0 or kind not in EPA_DERIVED_5CYCLE:
        return None
    a, b = EPA_DERIVED_5CYCLE[kind]
    return 1.0 / (a + b / unadjusted_mpg)


def epa_label_electric(unadjusted):
    return None if unadjusted is None else unadjusted / EPA_ELECTRIC_FACTOR


def uf_weighted(uf: float, x_cd: float, x_cs: float) -> float:
    """UF-weighted X = UF X_CD + (1 - UF) X_CS."""
    return uf * x_cd + (1.0 - uf) * x_cs


def energy_factors(name: str = "ecocar_reference") -> dict:
    data = yaml.safe_load(resources.files("phevsim").joinpath("data", "energy_factors.yaml").read_text())
    if name not in data:
        raise InputError(f"--factors {name!r}: choose {', '.join(data)}")
    return data[name]


def uf_cycle_weights(cycle_end_mi, n_cd: int, curve: str = "fleet") -> tuple[list, float]:
    """The cycle-by-cycle utility-factor weights of a charge-depleting test (SAE J1711's full-charge test
    weighting, with the J2841 curve): charge-depleting cycle j (1..``n_cd``, the transition cycle the
    last of them) is weighted by UF(D_j) - UF(D_j-1), D_j the distance [mi] at its end; the charge-
    sustaining figure by 1 - UF(R_CDC), R_CDC = D_n_cd the charge-depleting cycle range (through the end
    of the transition cycle). Returns ([w_1 .. w_n_cd], w_CS); the weights sum to 1."""
    ends = [float(d) for d in cycle_end_mi[:n_cd]]
    ufs = [0.0] + [utility_factor(d, curve) for d in ends]
    return [ufs[j + 1] - ufs[j] for j in range(len(ends))], 1.0 - ufs[-1]


def nominal_voltage_v(vehicle) -> float:
    """The pack's nominal voltage [V]: cells in series x the cell's plateau voltage."""
    b = vehicle.battery
    return b.cells_series * b.ocv_plateau_v


def net_energy_change_kwh(vehicle, soc_start: float, soc_end: float) -> float:
    """SAE J1711's net energy change of the pack over a test, > 0 when it was discharged: the charge it gave
    (SOC start - SOC end) x its capacity [Ah], times its nominal voltage."""
    b = vehicle.battery
    return (soc_start - soc_end) * b.cells_parallel * b.cell_capacity_ah * nominal_voltage_v(vehicle) / 1000.0
