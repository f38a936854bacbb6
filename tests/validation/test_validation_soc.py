"""SOC reconstruction by coulomb counting (the boundary's sign: current > 0 charging)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import phevsim
from phevsim import InputError
from phevsim import validation as v
from phevsim.components.battery import capacity_ah
from test_validation_synth import CURRENT_GAIN, DATA, DELAY_S, sim_frame, truth, write_csv


def _pack():
    b = phevsim.load_vehicle("thesis").battery
    return capacity_ah(b), b.coulombic_efficiency


def test_reconstructs_the_simulated_soc_from_its_current():
    ah, eta = _pack()
    ts = sim_frame()
    soc = v.reconstruct_soc(ts, ah, ts["soc"].iloc[0], coulombic_efficiency=eta)
    assert soc.name == "soc_reconstructed" and soc.index.equals(ts.index)
    assert np.abs(soc - ts["soc"]).max() < 2e-4            # sampled at 10 Hz vs the 100 Hz kernel
    plain = v.reconstruct_soc(ts, ah, ts["soc"].iloc[0])   # eta = 1 uses a bit less charge
    assert plain.iloc[-1] > soc.iloc[-1]


def test_sign_convention_and_formula():
    t = np.arange(0, 3601.0, 1.0)
    charge = v.reconstruct_soc((t, np.full(t.size, 10.0)), 100.0, 0.5)
    assert charge.iloc[-1] == pytest.approx(0.6)             # +10 A for 1 h into 100 Ah: +10 %
    dis = v.reconstruct_soc((t, np.full(t.size, -20.0)), 100.0, 0.5, coulombic_efficiency=0.99)
    assert dis.iloc[-1] == pytest.approx(0.5 - 0.2 / 0.99)
    chg = v.reconstruct_soc((t, np.full(t.size, 20.0)), 100.0, 0.5, coulombic_efficiency=0.99)
    assert chg.iloc[-1] == pytest.approx(0.5 + 0.2 * 0.99)
    gaps = np.full(t.size, 10.0)
    gaps[100:200] = np.nan                                    # missing samples are interpolated
    assert v.reconstruct_soc((t, gaps), 100.0, 0.5).iloc[-1] == pytest.approx(0.6)


def test_from_an_imported_log_and_the_capacity_it_implies(tmp_path):
    ah, eta = _pack()
    write_csv(truth(noise=False), tmp_path / "m.csv")
    meas = v.load_measured(tmp_path / "m.csv", DATA / "csv_map.yaml")
    # the drive itself (the synthetic log holds the current, not the SOC, before and after it)
    meas = meas[(meas["time_s"] >= DELAY_S) & (meas["time_s"] <= DELAY_S + 505.0)].reset_index(drop=True)
    soc = v.reconstruct_soc(meas, ah * CURRENT_GAIN, meas["soc"].iloc[0], coulombic_efficiency=eta)
    assert np.abs(soc - meas["soc"]).max() < 2e-4
    est = v.estimate_capacity_ah(meas, coulombic_efficiency=eta)
    assert est == pytest.approx(ah * CURRENT_GAIN, rel=0.005)    # the 4 % current gain shows as capacity


def test_errors():
    ts = sim_frame()
    with pytest.raises(InputError, match="capacity_ah must be positive"):
        v.reconstruct_soc(ts, 0.0, 0.9)
    with pytest.raises(InputError, match="soc0 must be in 0..1"):
        v.reconstruct_soc(ts, 60.0, 90.0)
    with pytest.raises(InputError, match="no column 'pack_current_a'"):
        v.reconstruct_soc(ts, 60.0, 0.9, current="pack_current_a")
    with pytest.raises(InputError, match="less than 1 %"):
        v.estimate_capacity_ah(pd.DataFrame({"time_s": [0.0, 1.0], "battery_current_a": [1.0, 1.0], "soc": [0.5, 0.5]}))
