"""Competition energy metrics (SPEC §10): utility factors and well-to-wheel factors, as data."""
from __future__ import annotations

import math
from importlib import resources

import yaml

from .errors import InputError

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
    """The net battery energy (out - in, > 0: the pack gave energy) in % of the fuel energy; null
    without fuel."""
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
