"""Performance events, sport mode, traction limit, calibration bands, original faults."""
import functools

import pytest

from phevsim.events.performance import run_performance
from phevsim.units import MPH_TO_MPS


@functools.lru_cache(maxsize=None)
def perf(vehicle="thesis", mode="hybrid", traction=False, dt=0.01):
    ov = {"traction.enabled": True} if traction else None
    return run_performance(vehicle, mode, ov, dt_s=dt)


def test_calibrated_bands():
    h, _ = perf("thesis", "hybrid")
    m, _ = perf("thesis", "motor")
    assert h["accel_0_60_mph_s"] == pytest.approx(6.4, rel=0.05)
    assert m["accel_0_60_mph_s"] == pytest.approx(11.3, rel=0.03)
    assert h["accel_50_70_mph_s"] > 0 and h["braking_60_0_mph_m"] > 0


def test_engine_only_and_motor_only_run():
    e, re = perf("thesis", "engine")
    m, rm = perf("thesis", "motor")
    for f in (e, m):
        assert f["accel_0_60_mph_s"] is not None and f["accel_50_70_mph_s"] is not None
        assert f["braking_60_0_mph_m"] is not None
    assert (re.timeseries.motor_torque_nm == 0).all(), "engine only: the motor never gives torque"
    assert (rm.timeseries.engine_on == 0).all(), "motor only: the engine never runs"


def test_hybrid_uses_both_axles_in_sport_mode():
    f, r = perf("thesis", "hybrid")
    df = r.timeseries
    assert f["sport_mode_enabled_s"] is not None and 7.0 <= f["sport_mode_enabled_s"] <= 9.0
    launch = df[(df.time_s > f["accel_0_60_start_s"]) & (df.time_s < f["accel_0_60_end_s"])]
    assert launch.engine_torque_nm.max() > 150 and launch.motor_torque_nm.max() > 300
    assert (launch.gear > 0).all()


def test_no_sport_mode_in_normal_cycles(sim):
    for cyc in ("udds", "us06"):
        assert (sim("thesis", cyc).timeseries.sport_mode == 0).all()


@pytest.mark.parametrize("mode", ["hybrid", "motor", "engine"])
def test_braking_reaches_zero_and_stays_no_pedal_overlap(mode):
    f, r = perf("thesis", mode)
    df = r.timeseries
    assert f["braking_end_s"] is not None
    after = df[df.time_s > f["braking_end_s"] + 0.2]
    assert after.speed_mph.max() < 0.1
    assert ((df.accel_pedal > 0) & (df.brake_pedal > 0)).sum() == 0
    assert f["pedal_overlap_steps"] == 0


@pytest.mark.parametrize("mode", ["hybrid", "motor", "engine"])
def test_traction_limit_never_faster_and_completes(mode):
    free, _ = perf("thesis", mode)
    lim, r = perf("thesis", mode, traction=True)
    assert lim["accel_0_60_mph_s"] is not None, "still completes the launch (no stall)"
    assert lim["accel_0_60_mph_s"] >= free["accel_0_60_mph_s"] - 1e-6
    assert lim["accel_50_70_mph_s"] >= free["accel_50_70_mph_s"] - 1e-6
    assert lim["braking_end_s"] is not None
    assert r.timeseries.time_s.iloc[-1] == pytest.approx(r.cycle.duration_s, abs=0.02)
    # on a dry road (mu 0.9) ABS, EBD and blending keep the stop close to the unlimited one, never shorter
    # (the unlimited stop peaks above the grip, 1.05 g, where a braking downshift's synchronisation drags
    # the front axle on top of the full brakes: docs/model.md, "Downshift synchronisation")
    assert free["braking_60_0_mph_m"] - 1e-6 <= lim["braking_60_0_mph_m"] <= 1.05 * free["braking_60_0_mph_m"]


def test_regeneration_cut_to_the_rear_grip_is_taken_over_by_friction():
    """Blending: with the rear at its grip in a stop, the braking that regeneration lost goes to the friction
    brakes (the front takes what the rear cannot), so the deceleration stays near the tyres' limit."""
    from phevsim.components import traction
    assert traction.brake_limits(10000.0, 8000.0, 14000.0, 5000.0) == (13000.0, 5000.0)
    assert traction.brake_limits(10000.0, 8000.0, 11000.0, 5000.0) == (11000.0, 5000.0)
    assert traction.brake_limits(6000.0, 4000.0, 14000.0, 5000.0) == (6000.0, 4000.0)
    f, _ = run_performance("thesis", "hybrid", {"traction.enabled": True, "traction.friction_coefficient": 0.6})
    assert f["braking_peak_decel_g"] > 0.55


def test_traction_limit_bites_on_a_slippery_road():
    f, r = run_performance("thesis", "hybrid", {"traction.enabled": True, "traction.friction_coefficient": 0.3})
    free, _ = perf("thesis", "hybrid")
    assert f["accel_0_60_mph_s"] > free["accel_0_60_mph_s"] + 1.0
    assert f["launch_peak_accel_g"] <= 0.3 + 0.02


@pytest.mark.parametrize("mode", ["hybrid", "motor"])
def test_step_size_independence(mode):
    a, _ = perf("thesis", mode, dt=0.01)
    b, _ = perf("thesis", mode, dt=0.005)
    for k in ("accel_0_60_mph_s", "accel_50_70_mph_s", "braking_60_0_mph_m"):
        assert a[k] == pytest.approx(b[k], rel=0.02), k


def test_original_faults_are_visible():
    t, _ = perf("thesis", "hybrid")
    o, ro = perf("original", "hybrid")
    # the original driver never brings the vehicle to a full stop: it creeps after 60-0
    assert o["braking_end_s"] is None and o["braking_60_0_mph_m"] is None
    assert o["after_stop_min_speed_mph"] > 0.3
    # so it is already rolling at the launch, and the sport-mode pulse (from standstill) is missed
    assert o["rolling_at_launch"] and o["sport_mode_enabled_s"] is None
    # the brake force passed as a torque: about three times the force, a much shorter stop
    assert o["braking_peak_decel_g"] > 1.3 * t["braking_peak_decel_g"]
    assert o["braking_60_1_mph_m"] < 0.7 * t["braking_60_1_mph_m"]
    # docs/spec.md, 10: the original never reaches the target speed. Its integral is held while the pedal is
    # saturated, so after the wide-open launch its P 65 / I 1 (no feed-forward) approaches the launch
    # target from below and is still under it when the hold ends; the thesis reaches it and settles.
    assert t["launch_target_reached_s"] is not None and t["launch_target_reached_s"] < 15.0
    assert t["launch_settle_s"] is not None and t["launch_settle_s"] < 15.0
    assert abs(t["launch_end_speed_error_mph"]) < 1.0
    assert o["launch_target_reached_s"] is None and o["launch_overshoot_mph"] == 0.0
    assert o["launch_peak_speed_mph"] < o["launch_target_mph"] - 0.5
    assert o["launch_end_speed_error_mph"] < -0.5


def test_original_never_reaches_60_mph_with_a_60_mph_launch_target():
    """With a 60 mph launch target the original driver never reaches 60 mph in the launch
    phase (no 0-60 figure); the thesis driver reaches it."""
    o, _ = run_performance("original", "hybrid", launch_target_mph=60.0)
    t, _ = run_performance("thesis", "hybrid", launch_target_mph=60.0)
    assert o["launch_target_mph"] == pytest.approx(60.0)
    assert o["accel_0_60_mph_s"] is None and o["accel_0_60_end_s"] is None
    assert o["launch_target_reached_s"] is None and o["launch_peak_speed_mph"] < 60.0
    assert t["accel_0_60_mph_s"] is not None and t["launch_target_reached_s"] is not None


@pytest.mark.parametrize("target", [55.0, 65.0, 80.0])
def test_original_never_reaches_any_launch_target(target):
    o, _ = run_performance("original", "hybrid", launch_target_mph=target)
    assert o["launch_target_reached_s"] is None and o["launch_peak_speed_mph"] < target


def test_original_overshoots_without_anti_windup():
    """The switch matters: with its integral winding up to +100 % at full pedal the original keeps the
    pedal down past the target and overshoots it."""
    o, _ = run_performance("original", "hybrid", {"driver.anti_windup": False})
    assert o["launch_target_reached_s"] is not None and o["launch_overshoot_mph"] > 1.5
    assert o["launch_settle_s"] is None


@pytest.mark.parametrize("vehicle", ["thesis", "original"])
def test_launch_target_option(vehicle):
    """--launch-target-mph moves the launch target and nothing else; the thesis settles on 60 mph."""
    f, r = run_performance(vehicle, "hybrid", launch_target_mph=60.0)
    assert f["launch_target_mph"] == pytest.approx(60.0)
    cyc = r.cycle
    assert cyc.speed_mps.max() == pytest.approx(75 * MPH_TO_MPS)   # the pass target is unchanged
    if vehicle == "thesis":
        assert f["launch_settle_s"] is not None and f["launch_overshoot_mph"] < 1.0
        assert f["accel_0_60_mph_s"] >= perf("thesis", "hybrid")[0]["accel_0_60_mph_s"]   # the taper
    else:
        assert f["launch_overshoot_mph"] == 0.0


@pytest.mark.parametrize("bad", [50.0, 100.5, float("nan"), -1.0])
def test_launch_target_bad_values(bad):
    from phevsim.errors import InputError
    with pytest.raises(InputError, match="--launch-target-mph"):
        run_performance("thesis", "hybrid", launch_target_mph=bad)


def test_plot_of_a_vehicle_with_missing_figures(tmp_path, monkeypatch):
    """The original reaches no 60-0 figure: the plot says so ("not reached"), no nan, and is written."""
    from phevsim.reporting import plotting
    f, r = perf("original", "hybrid")
    png = tmp_path / "p.png"
    plotting.plot_performance(r, f, png)
    assert png.stat().st_size > 10_000
    titles = []
    monkeypatch.setattr(plotting, "_save", lambda fig, path, dpi=110: titles.append(fig.axes[0].get_title()))
    plotting.plot_performance(r, f, tmp_path / "q.png")
    assert "60-0 not reached" in titles[0] and "nan" not in titles[0]


def test_original_creeps_after_the_stop_in_motor_mode_too():
    """The creep is the motor's creep torque held against a P-only brake (integral reset on a zero
    target); engine only, with no torque converter modelled, the original does stop (docs/model.md)."""
    m, _ = perf("original", "motor")
    assert m["braking_end_s"] is None and m["after_stop_min_speed_mph"] > 0.3
    e, _ = perf("original", "engine")
    assert e["braking_end_s"] is not None
