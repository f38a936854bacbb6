"""The shipped SYNTHETIC measured log, for trying ``phevsim validate --data`` at once.

It is not a measurement: it is a phevsim run of the thesis vehicle on the 505 (the first 505 s of the
UDDS) seen by an imaginary logger started 12.3 s before the cycle, at 5 Hz, with a speedometer that
reads 2 % high plus 0.05 m/s of noise, a current sensor that reads 4 % high with the BMS's
discharge-positive sign, SOC in %, motor torque in lbf ft and the inverter temperature in °F, as a
logger would write them (units in the headers). The channel map beside it maps those columns.

    phevsim validate --data synthetic            # the shipped log and map, against the 505
    python -m phevsim.validation.synthetic DIR   # writes the two files again (as shipped)
"""
from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

LOG_NAME = "synthetic_thesis_505_log.csv"
MAP_NAME = "synthetic_thesis_505_map.yaml"
CYCLE = "505"
VEHICLE = "thesis"
DELAY_S = 12.3
RATE_HZ = 5.0
SEED = 505

MAP_TEXT = """\
# Channel map of the SYNTHETIC measured log synthetic_thesis_505_log.csv (not a measurement: a phevsim
# run of the thesis vehicle on the 505 seen by an imaginary logger; phevsim.validation.synthetic).
time:
  column: "Time [s]"
  unit: s
channels:
  speed_mps: "Speed [mph]"
  battery_current_a:
    signal: "Pack current [A]"
    scale: -1                           # the logger: discharge positive
  battery_voltage_v: "Pack voltage [V]"
  soc: "SOC [%]"
  motor_torque_nm:
    signal: "Motor torque"
    unit: lbft
  motor_speed_rpm: "Motor speed [1/min]"
  motor_temp_c: "Motor temp [degC]"
  inverter_temp_c: "Inverter temp [degF]"
"""


def shipped() -> tuple[Path, Path]:
    """(log, channel map) paths of the shipped synthetic files."""
    base = resources.files("phevsim").joinpath("data", "validation")
    return Path(str(base.joinpath(LOG_NAME))), Path(str(base.joinpath(MAP_NAME)))


def make_log() -> pd.DataFrame:
    import phevsim
    from .. import units as U
    ts = phevsim.simulate(VEHICLE, CYCLE).timeseries
    rng = np.random.default_rng(SEED)
    t_end = float(ts["time_s"].iloc[-1]) + DELAY_S + 10.0
    t = np.round(np.arange(0.0, t_end + 1e-9, 1.0 / RATE_HZ), 6)
    src = ts["time_s"].to_numpy() + DELAY_S

    def at(col):
        y = ts[col].to_numpy(float).copy()
        y[0] = y[1]
        return np.interp(t, src, y)
    speed = np.maximum(at("speed_mps") * 1.02 + rng.normal(0.0, 0.05, len(t)), 0.0)
    out = pd.DataFrame({
        "Time [s]": t,
        "Speed [mph]": np.round(speed / U.MPH_TO_MPS, 3),
        "Pack current [A]": np.round(-at("battery_current_a") * 1.04, 2),
        "Pack voltage [V]": np.round(at("battery_voltage_v"), 2),
        "SOC [%]": np.round(100.0 * at("soc"), 3),
        "Motor torque": np.round(at("motor_torque_nm") / U.LBFFT_TO_NM, 2),
        "Motor speed [1/min]": np.round(at("motor_speed_rpm"), 1),
        "Motor temp [degC]": np.round(at("motor_temp_c"), 2),
        "Inverter temp [degF]": np.round(at("inverter_temp_c") * 9.0 / 5.0 + 32.0, 2),
    })
    return out


def write(folder) -> tuple[Path, Path]:
    from ..reporting.atomic import write_text
    folder = Path(folder)
    log, cmap = folder / LOG_NAME, folder / MAP_NAME
    write_text(log, make_log().to_csv(index=False))
    write_text(cmap, MAP_TEXT)
    return log, cmap


if __name__ == "__main__":
    for p in write(sys.argv[1] if len(sys.argv) > 1 else "."):
        print(f"wrote {p}")
