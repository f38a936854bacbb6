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


def uf_weighted(uf: float, x_cd: float, x_cs: float) -> float:
    """UF-weighted X = UF X_CD + (1 - UF) X_CS."""
    return uf * x_cd + (1.0 - uf) * x_cs


def energy_factors(name: str = "ecocar_reference") -> dict:
    data = yaml.safe_load(resources.files("phevsim").joinpath("data", "energy_factors.yaml").read_text())
    if name not in data:
        raise InputError(f"--factors {name!r}: choose {', '.join(data)}")
    return data[name]
