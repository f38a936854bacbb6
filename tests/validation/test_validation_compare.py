"""Comparison metrics: formulas on hand-made data, scale recovery on the synthetic drive, scalars."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from phevsim import InputError
from phevsim import units as U
from phevsim import validation as v
from test_validation_synth import CURRENT_GAIN, DATA, DELAY_S, SPEED_GAIN, sim_frame, truth, write_can


def _frames(s, m, dt=1.0, name="x_a"):
    t = np.arange(len(s)) * dt
    return pd.DataFrame({"time_s": t, name: s}), pd.DataFrame({"time_s": t, name: m})


def test_metric_formulas():
    s = np.array([1.0, 2.0, 3.0, 4.0, 6.0])
    m = np.array([1.0, 2.5, 2.0, 4.0, 5.0])
    a, b = _frames(s, m)
    c = v.compare_signal(a, b, "x_a")
    e = s - m
    assert c.n_samples == 5 and c.rate_hz == 1.0
    assert c.error_min == -0.5 and c.error_max == 1.0
    assert c.mean_error == pytest.approx(e.mean())
    assert c.mae == pytest.approx(np.abs(e).mean())
    assert c.rmse == pytest.approx(np.sqrt((e ** 2).mean()))
    assert c.mape_pct == pytest.approx(np.mean(np.abs(e) / np.abs(m)) * 100)
    assert c.r2 == pytest.approx(1 - np.sum((m - s) ** 2) / np.sum((m - m.mean()) ** 2))
    assert c.mean_error_pct == pytest.approx((s.mean() - m.mean()) / m.mean() * 100)
    assert c.integral_sim == pytest.approx(np.trapezoid(s, dx=1.0))
    assert c.integral_error_pct == pytest.approx((np.trapezoid(s) - np.trapezoid(m)) / np.trapezoid(m) * 100)
    assert c.scale == pytest.approx(np.dot(s, m) / np.dot(s, s))
    assert c.trace_miss_pct is None                          # not a speed
    assert v.r_squared(m, m) == 1.0 and math.isnan(v.r_squared(s, np.ones(5)))
    d = c.as_dict()
    assert d["mae"] == pytest.approx(c.mae) and d["trace_miss_pct"] is None


def test_mape_leaves_out_near_zero_measurements():
    a, b = _frames(np.array([0.5, 2.0, 4.0]), np.array([0.0, 1.0, 5.0]))
    c = v.compare_signal(a, b, "x_a")
    assert c.mape_samples == 2 and c.mape_pct == pytest.approx((100.0 + 20.0) / 2)
    c = v.compare_signal(a, b, "x_a", mape_floor=2.0)
    assert c.mape_samples == 1 and c.mape_pct == pytest.approx(20.0)


def test_trace_miss_counts_driving_time_off_by_more_than_2_mph():
    meas = np.array([0.0, 0.0, 10.0, 10.0, 10.0, 10.0, 0.0, 0.0])
    sim = meas + np.array([0.0, 1.0, 0.0, U.mph_to_mps(2.5), -U.mph_to_mps(2.1), U.mph_to_mps(1.9), 3.0, 0.0])
    a, b = _frames(sim, meas, dt=0.5, name="speed_mps")
    c = v.compare_signal(a, b, "speed_mps")
    assert c.driving_time_s == pytest.approx(2.0)           # 4 moving samples x 0.5 s
    assert c.trace_miss_s == pytest.approx(1.0) and c.trace_miss_pct == pytest.approx(50.0)
    d, ms, pct = v.trace_miss(sim, meas, 0.5, tolerance_mph=3.0)
    assert ms == 0.0 and pct == 0.0


def test_window_and_interpolation_onto_the_simulated_grid():
    t = np.arange(0, 100.0, 0.1)
    sim = pd.DataFrame({"time_s": t, "soc": 0.9 - t * 1e-3})
    meas = pd.DataFrame({"time_s": np.arange(0, 100.0, 0.37), "soc": 0.9 - np.arange(0, 100.0, 0.37) * 1e-3})
    c = v.compare_signal(sim, meas, "soc", window=(10.0, 20.0))
    assert c.window_start_s == pytest.approx(10.0) and c.window_end_s == pytest.approx(20.0)
    assert c.n_samples == 101 and c.mae < 1e-12
    with pytest.raises(InputError, match="do not overlap in the window"):
        v.compare_signal(sim, meas, "soc", window=(200.0, 300.0))
    with pytest.raises(InputError, match="no column 'speed_mps'"):
        v.compare_signal(sim, meas, "speed_mps")


def test_scale_of_the_sensors_is_recovered_after_alignment(tmp_path):
    write_can(truth(), tmp_path / "m.blf")
    meas = v.load_measured(tmp_path / "m.blf", DATA / "can_map.yaml")
    sim = sim_frame()
    on = v.align(sim, meas).apply(meas)
    ci = v.compare_signal(sim, on, "battery_current_a")
    assert ci.scale == pytest.approx(CURRENT_GAIN, rel=0.005)
    assert ci.slope == pytest.approx(CURRENT_GAIN, rel=0.005)
    cs = v.compare_signal(sim, on, "speed_mps")
    assert cs.scale == pytest.approx(SPEED_GAIN, rel=0.002)
    assert cs.mean_error_pct == pytest.approx((1 / SPEED_GAIN - 1) * 100, abs=0.2)
    assert cs.integral_error_pct == pytest.approx((1 / SPEED_GAIN - 1) * 100, abs=0.2)   # distance
    soc = v.compare_signal(sim, on, "soc")
    assert soc.mae < 0.001                                   # SOC to the DBC's 0.1 %
    assert v.compare_signal(sim, on, "motor_speed_rpm").r2 > 0.999
    # without the alignment the comparison is poor
    assert v.compare_signal(sim, meas, "speed_mps").r2 < 0.8


def test_filters_before_comparing_reduce_the_noise():
    sim = sim_frame()
    on = v.align(sim, truth(), offset_s=DELAY_S).apply(truth())
    raw = v.compare_signal(sim, on, "speed_mps")
    f = v.compare_signal(sim, v.apply_filter(on, "moving_average:5"), "speed_mps")
    assert f.rmse < raw.rmse


def test_pct_error_and_compare_scalars():
    assert v.pct_error(6.9, 6.4) == pytest.approx(7.8125)
    assert math.isnan(v.pct_error(1.0, 0.0)) and math.isnan(v.pct_error(None, 1.0))
    measured = {"zero_to_sixty_s": {"value": 6.4, "unit": "s", "label": "0-60 mph hybrid"},
                "cd_range_km": 48.7, "motor_speed_at_60_mph_rpm": 5439, "soc_used_period_1": 0.369}
    simulated = {"zero_to_sixty_s": 6.0, "cd_range_km": 50.1, "motor_speed_at_60_mph_rpm": 5439.0, "other": 1}
    df = v.compare_scalars(simulated, measured)
    assert list(df.index) == list(measured)
    assert df.loc["zero_to_sixty_s", "error_pct"] == pytest.approx((6.0 - 6.4) / 6.4 * 100)
    assert df.loc["zero_to_sixty_s", "abs_error_pct"] == pytest.approx(6.25)
    assert df.loc["zero_to_sixty_s", "label"] == "0-60 mph hybrid" and df.loc["zero_to_sixty_s", "unit"] == "s"
    assert df.loc["cd_range_km", "error"] == pytest.approx(1.4)
    assert df.loc["motor_speed_at_60_mph_rpm", "error_pct"] == 0.0
    assert math.isnan(df.loc["soc_used_period_1", "simulated"])         # not simulated: NaN errors
    rec = v.as_records(df)
    assert rec[3]["simulated"] is None and rec[0]["metric"] == "zero_to_sixty_s"
    assert list(v.compare_scalars(simulated, measured, names=["cd_range_km"]).index) == ["cd_range_km"]
    with pytest.raises(InputError, match="measured 'x' is not a number"):
        v.compare_scalars({}, {"x": "fast"})
    with pytest.raises(InputError, match="no measured value for 'y'"):
        v.compare_scalars({}, {"x": 1.0}, names=["y"])


def test_compare_signals_takes_every_shared_column():
    sim = sim_frame()
    on = v.align(sim, truth(), offset_s=DELAY_S).apply(truth())
    res = v.compare_signals(sim, on, window=(0.0, 505.0))
    assert set(res) == {"speed_mps", "gear", "battery_current_a", "battery_voltage_v", "soc", "motor_torque_nm",
                        "motor_speed_rpm", "motor_temp_c", "inverter_temp_c", "coolant_temp_c", "fuel_rate_gps"}
    assert res["soc"].mae < 1e-6 and res["speed_mps"].trace_miss_pct == 0.0
    assert list(v.compare_signals(sim, on, ["soc"])) == ["soc"]
