"""Synthetic measured data for the validation tests (imported by the other test_validation_* files).

A phevsim run of the thesis vehicle on the 505 cycle is the "truth". The measured log is that run
seen by a logger started DELAY_S before the cycle: meas(t) = sim(t - DELAY_S), sampled at 10 Hz,
with speed noise and a speed-sensor gain, a current-sensor gain, and the BMS's discharge-positive
current sign. It is written as CSV (logger units in the headers), as CAN logs (.asc, .blf, candump
.log) encoded with tests/data/validation/phevsim_test.dbc, and as MDF 3/4.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pandas as pd

import phevsim
from phevsim import units as U

DATA = Path(__file__).parents[1] / "data" / "validation"
DBC = DATA / "phevsim_test.dbc"
DELAY_S = 12.3
RATE_HZ = 10.0
SPEED_GAIN = 1.02      # speedometer reads 2 % high
CURRENT_GAIN = 1.04    # current sensor reads 4 % high
EPOCH = 1_700_000_000.0
SIGNALS = ["speed_mps", "gear", "battery_current_a", "battery_voltage_v", "soc", "motor_torque_nm",
           "motor_speed_rpm", "motor_temp_c", "inverter_temp_c", "coolant_temp_c", "fuel_rate_gps"]
# half the DBC resolution, in phevsim units: the most a CAN-encoded value may differ from the truth
RESOLUTION = {"speed_mps": 0.01 * U.KMH_TO_MPS, "gear": 1.0, "battery_current_a": 0.05, "battery_voltage_v": 0.01,
              "soc": 0.001, "motor_torque_nm": 0.1, "motor_speed_rpm": 1.0, "motor_temp_c": 1.0,
              "inverter_temp_c": 1.0, "coolant_temp_c": 1.0, "fuel_rate_gps": 0.001}
# rounding to the DBC step (half a step), plus 5 % of a step for the float error of epoch time stamps
CAN_TOL = {k: 0.55 * r for k, r in RESOLUTION.items()}
CAN_TOL["gear"] = 0.0


@functools.lru_cache(maxsize=None)
def simulation():
    """The thesis vehicle on 505 (Result)."""
    return phevsim.simulate("thesis", "505")


def sim_frame() -> pd.DataFrame:
    return simulation().timeseries


@functools.lru_cache(maxsize=None)
def _truth(delay_s, rate_hz, noise, seed, gains):
    ts = sim_frame()
    t_end = ts["time_s"].iloc[-1] + delay_s + 15.0
    t = np.round(np.arange(0.0, t_end + 1e-9, 1.0 / rate_hz), 9)
    src = ts["time_s"].to_numpy() + delay_s
    out = {"time_s": t}
    for c in SIGNALS:
        y = ts[c].to_numpy(float).copy()
        y[0] = y[1]   # the first output row of a run holds some zeros (voltage, temperatures)
        if c == "gear":
            j = np.clip(np.searchsorted(src, t + 1e-9, side="right") - 1, 0, len(y) - 1)
            out[c] = y[j]
        else:
            out[c] = np.interp(t, src, y)
    rng = np.random.default_rng(seed)
    if gains:
        out["speed_mps"] = out["speed_mps"] * SPEED_GAIN
        out["battery_current_a"] = out["battery_current_a"] * CURRENT_GAIN
    if noise:
        out["speed_mps"] = np.clip(out["speed_mps"] + rng.normal(0.0, 0.05, t.size), 0.0, None)
        out["battery_current_a"] = out["battery_current_a"] + rng.normal(0.0, 0.5, t.size)
    # signals that stay constant on 505 (EV driving): give them some motion so decoding is tested
    out["motor_temp_c"] = out["motor_temp_c"] + 10.0 * np.sin(t / 60.0)
    out["inverter_temp_c"] = out["inverter_temp_c"] + 5.0 * np.cos(t / 45.0)
    out["coolant_temp_c"] = out["coolant_temp_c"] + 3.0 * np.sin(t / 30.0)
    out["fuel_rate_gps"] = out["fuel_rate_gps"] + 0.5 + 0.4 * np.sin(t / 20.0)
    out["gear"] = np.digitize(out["speed_mps"], [0.5, 5.0, 9.0, 13.0, 17.0, 21.0]).astype(float)
    return pd.DataFrame(out)


def truth(delay_s=DELAY_S, rate_hz=RATE_HZ, noise=True, seed=0, gains=True) -> pd.DataFrame:
    """The measured signals in phevsim units and sign, before any logger encoding."""
    return _truth(delay_s, rate_hz, noise, seed, gains).copy()


# ------------------------------------------------------------------------------------------ writers
def write_csv(df: pd.DataFrame, path: Path) -> Path:
    """CSV in logger units: mph, discharge-positive A, %, lb-ft, 1/min, degF, kg/h."""
    out = pd.DataFrame({
        "Time [s]": df["time_s"],
        "Speed [mph]": U.mps_to_mph(df["speed_mps"]),
        "Gear": df["gear"].astype(int),
        "Pack current [A]": -df["battery_current_a"],
        "Pack voltage [V]": df["battery_voltage_v"],
        "SOC [%]": df["soc"] * 100.0,
        "Motor torque": df["motor_torque_nm"] / 1.3558179483314004,
        "Motor speed [1/min]": df["motor_speed_rpm"],
        "Motor temp [degC]": df["motor_temp_c"],
        "Inverter temp [degF]": df["inverter_temp_c"] * 9.0 / 5.0 + 32.0,
        "Coolant temp [degC]": df["coolant_temp_c"],
        "Fuel rate [kg/h]": df["fuel_rate_gps"] * 3.6,
    })
    out.to_csv(path, index=False, float_format="%.10g")
    return path


@functools.lru_cache(maxsize=None)
def dbc():
    import cantools
    return cantools.database.load_file(str(DBC))


def can_messages(df: pd.DataFrame):
    """python-can Messages (time-ordered) of the drive, encoded with the test DBC."""
    import can

    db = dbc()
    m_spd = db.get_message_by_name("VehicleSpeed")
    m_bms = db.get_message_by_name("BMS_Status")
    m_mot = db.get_message_by_name("MotorStatus")
    m_thm = db.get_message_by_name("Thermal")
    m_fue = db.get_message_by_name("EngineFuel")
    msgs = []
    rows = df.to_dict("list")
    for k, t in enumerate(rows["time_s"]):
        ts = EPOCH + t
        frames = [
            (m_spd, {"VehSpd": U.mps_to_kmh(rows["speed_mps"][k]), "GearPos": int(rows["gear"][k])}),
            (m_bms, {"PackCurrent": -rows["battery_current_a"][k], "PackVoltage": rows["battery_voltage_v"][k],
                     "PackSOC": rows["soc"][k] * 100.0}),
            (m_mot, {"MotorTorque": rows["motor_torque_nm"][k], "MotorSpeed": rows["motor_speed_rpm"][k],
                     "MotorTemp": rows["motor_temp_c"][k]}),
            (m_thm, {"MuxId": 0, "InverterTemp": rows["inverter_temp_c"][k]} if k % 2 == 0 else
             {"MuxId": 1, "CoolantTemp": rows["coolant_temp_c"][k]}),
            (m_fue, {"FuelRate": rows["fuel_rate_gps"][k], "EngineOn": 1 if rows["fuel_rate_gps"][k] > 0 else 0}),
        ]
        for m, sig in frames:
            data = m.encode(sig, scaling=True, strict=False)
            msgs.append(can.Message(timestamp=ts, arbitration_id=m.frame_id, is_extended_id=m.is_extended_frame,
                                    data=data, dlc=len(data), channel=0))
    return msgs


def write_can(df: pd.DataFrame, path: Path) -> Path:
    """A CAN log of the drive; the writer follows the suffix (.asc, .blf, .log = candump)."""
    import can

    path = Path(path)
    suf = path.suffix.lower()
    if suf == ".asc":
        w = can.ASCWriter(str(path))
    elif suf == ".blf":
        w = can.BLFWriter(str(path))
    elif suf == ".log":
        w = can.CanutilsLogWriter(str(path), channel="can0")
    else:
        raise ValueError(suf)
    for m in can_messages(df):
        w.on_message_received(m)
    w.stop()
    return path


MDF_NAMES = {"speed_mps": ("VehSpd", "km/h"), "gear": ("GearPos", ""), "battery_current_a": ("BattCurr", "A"),
             "battery_voltage_v": ("BattVolt", "V"), "soc": ("BattSOC", "%"), "motor_torque_nm": ("MotTrq", "Nm"),
             "motor_speed_rpm": ("MotSpd", "rpm"), "motor_temp_c": ("MotTemp", "degC"),
             "inverter_temp_c": ("InvTemp", "degC"), "coolant_temp_c": ("CoolTemp", "degC"),
             "fuel_rate_gps": ("FuelRate", "g/s")}


def write_mdf(df: pd.DataFrame, path: Path, version: str = "4.10") -> Path:
    """MDF of the drive in two channel groups (powertrain, thermal), logger units and sign."""
    from asammdf import MDF, Signal

    t = df["time_s"].to_numpy(float)
    conv = {"speed_mps": U.mps_to_kmh, "battery_current_a": lambda x: -x, "soc": lambda x: x * 100.0}
    sigs = {}
    for col, (name, unit) in MDF_NAMES.items():
        v = conv.get(col, lambda x: x)(df[col].to_numpy(float))
        sigs[col] = Signal(v, t, name=name, unit=unit)
    thermal = ["motor_temp_c", "inverter_temp_c", "coolant_temp_c"]
    mdf = MDF(version=version)
    mdf.append([s for c, s in sigs.items() if c not in thermal], comment="powertrain")
    mdf.append([sigs[c] for c in thermal], comment="thermal")
    mdf.save(str(path), overwrite=True)
    mdf.close()
    return Path(path)


# ------------------------------------------------------------------- tests of the synthetic data
def test_truth_is_the_simulation_delayed():
    tr = truth(noise=False, gains=False)
    ts = sim_frame()
    i = int(np.searchsorted(ts["time_s"].to_numpy(), 100.0))
    k = int(np.searchsorted(tr["time_s"].to_numpy(), 100.0 + DELAY_S - 1e-9))
    assert abs(tr["time_s"].iloc[k] - (100.0 + DELAY_S)) < 1e-9
    assert abs(tr["speed_mps"].iloc[k] - ts["speed_mps"].iloc[i]) < 1e-9
    assert abs(tr["soc"].iloc[k] - ts["soc"].iloc[i]) < 1e-12


def test_can_messages_round_trip_through_cantools():
    msgs = can_messages(truth().iloc[:50])
    db = dbc()
    for m in msgs[:25]:
        dm = db.get_message_by_frame_id(m.arbitration_id)
        db.decode_message(m.arbitration_id, m.data)
        assert dm.is_extended_frame == m.is_extended_id


SEGMENTS = [("first", 0.0, 140.0), ("second", 140.0, 340.0), ("third", 340.0, 505.0)]
SEGMENT_DELAYS = [12.3, 25.0, 31.7]


def segmented_truth(delays=SEGMENT_DELAYS, segments=SEGMENTS, rate_hz=RATE_HZ, seed=1) -> pd.DataFrame:
    """A drive whose segments were each started late by their own delay (the on-road event driven
    off schedule): segment i of the simulation appears at t_sim + delays[i] on the logger's clock;
    the logger holds the last value in the extra waits between segments (the car stands still)."""
    ts = sim_frame()
    t_end = segments[-1][2] + delays[-1] + 10.0
    t = np.round(np.arange(0.0, t_end + 1e-9, 1.0 / rate_hz), 9)
    cols = {"time_s": t}
    for c in ("speed_mps", "battery_current_a", "soc"):
        y = ts[c].to_numpy(float).copy()
        y[0] = y[1]
        out = np.full(t.size, np.nan)
        for (name, a, b), d in zip(segments, delays):
            sel = (t - d >= a) & (t - d < b)
            out[sel] = np.interp(t[sel] - d, ts["time_s"].to_numpy(), y)
        cols[c] = pd.Series(out).ffill().bfill().to_numpy()
    rng = np.random.default_rng(seed)
    cols["speed_mps"] = np.clip(cols["speed_mps"] + rng.normal(0.0, 0.05, t.size), 0.0, None)
    return pd.DataFrame(cols)
