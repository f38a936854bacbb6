"""Every unit conversion of phevsim lives here. The model is SI inside (m, s, kg, N, N·m, rad/s, W, J, A, V)."""
import math

MPH_TO_MPS = 0.44704
KMH_TO_MPS = 1.0 / 3.6
MILE_M = 1609.344
KM_M = 1000.0
RPM_TO_RADPS = 2.0 * math.pi / 60.0
J_PER_WH = 3600.0
J_PER_KWH = 3.6e6
KW_PER_W = 1e-3
G_PER_KG = 1000.0
WH_PER_KWH = 1000.0
DEG_TO_RAD = math.pi / 180.0
J_PER_MJ = 1.0e6
L_PER_GAL = 3.785  # the specification's (and the EPA label's) rounding of 3.785411784 (docs/spec.md, 13. Metrics)
# 1 litre of gasoline equivalent: EPA's 33.7 kWh per US gallon over 3.785 L/gal = 8.90 kWh.
KWH_PER_GAL_GASOLINE_EQUIVALENT = 33.7
KWH_PER_LGE = KWH_PER_GAL_GASOLINE_EQUIVALENT / L_PER_GAL
J_PER_LGE = KWH_PER_LGE * J_PER_KWH
FT_PER_M = 1.0 / 0.3048
BAR_PA = 1.0e5
M3_PER_L = 1.0e-3
KNOT_TO_MPS = 1852.0 / 3600.0           # international knot
FTPS_TO_MPS = 0.3048
LBFFT_TO_NM = 1.3558179483314004        # pound-force foot
PERCENT = 0.01
ZERO_C_K = 273.15                       # 0 degC in K
STANDARD_GRAVITY_MPS2 = 9.80665         # 1 g, for accelerations reported in g
C_PER_AH = 3600.0                       # coulombs per ampere-hour


def mph_to_mps(x):
    return x * MPH_TO_MPS


def mps_to_mph(x):
    return x / MPH_TO_MPS


def kmh_to_mps(x):
    return x * KMH_TO_MPS


def mps_to_kmh(x):
    return x / KMH_TO_MPS


def rpm_to_radps(x):
    return x * RPM_TO_RADPS


def radps_to_rpm(x):
    return x / RPM_TO_RADPS


def j_to_kwh(x):
    return x / J_PER_KWH


def j_to_wh(x):
    return x / J_PER_WH


def kwh_to_j(x):
    return x * J_PER_KWH


def j_to_lge(x):
    return x / J_PER_LGE


def lge_to_kwh(x):
    return x * KWH_PER_LGE


def m_to_km(x):
    return x / KM_M


def m_to_mi(x):
    return x / MILE_M


def mi_to_km(x):
    return x * MILE_M / KM_M


def km_to_mi(x):
    return x * KM_M / MILE_M


US_GAL_L = 3.785411784  # exact, for fuel economy in miles per gallon


def l_per_100km_to_mpg(x):
    """Fuel consumption [L/100 km] as fuel economy [miles per US gallon]."""
    return km_to_mi(100.0) * US_GAL_L / x


def m_to_ft(x):
    return x * FT_PER_M


def w_to_kw(x):
    return x / 1000.0


def bar_to_pa(x):
    return x * BAR_PA


# speed units accepted in user cycle files (header suffix or --speed-unit)
SPEED_UNITS = {"mps": 1.0, "m/s": 1.0, "kmh": KMH_TO_MPS, "kph": KMH_TO_MPS, "km/h": KMH_TO_MPS, "mph": MPH_TO_MPS}
