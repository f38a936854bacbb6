"""Alignment: a known delay (12.3 s) recovered from every format, sub-sample, per-segment, by hand."""
from __future__ import annotations

import numpy as np
import pytest

from phevsim import InputError
from phevsim import validation as v
from test_validation_synth import (DATA, DELAY_S, RATE_HZ, SEGMENT_DELAYS, SEGMENTS, segmented_truth, sim_frame,
                                   truth, write_can, write_csv, write_mdf)

ONE_SAMPLE = 1.0 / RATE_HZ


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("align")
    tr = truth()
    write_csv(tr, d / "m.csv")
    for suf in (".asc", ".blf", ".log"):
        write_can(tr, d / f"m{suf}")
    write_mdf(tr, d / "m.mf4")
    return d


@pytest.mark.parametrize("name,cmap", [("m.csv", "csv_map.yaml"), ("m.asc", "can_map.yaml"),
                                       ("m.blf", "can_map.yaml"), ("m.log", "can_map.yaml"),
                                       ("m.mf4", "mdf_map.yaml")])
def test_known_delay_is_recovered_within_one_sample(logs, name, cmap):
    meas = v.load_measured(logs / name, DATA / cmap)
    a = v.align(sim_frame(), meas)
    assert a.method == "xcorr" and a.signal == "speed_mps"
    assert abs(a.offset_s - DELAY_S) < ONE_SAMPLE
    assert abs(a.offset_s - DELAY_S) < 0.02          # in fact to a fifth of a sample
    assert a.correlation > 0.99 and a.rate_hz == 10.0
    assert a.overlap_s > 500
    # aligned, the measured trace lies on the simulated one
    m = a.apply(meas)
    c = v.compare_signal(sim_frame(), m, "speed_mps")
    assert c.r2 > 0.99 and c.trace_miss_pct == 0.0


def test_subsample_delay_and_negative_delay():
    sim = sim_frame()
    tr = truth(delay_s=12.34)
    a = v.align(sim, tr)
    assert abs(a.offset_s - 12.34) < 0.02
    assert abs(v.align(sim, tr, subsample=False).offset_s - 12.3) < 1e-9    # whole samples only
    early = truth(delay_s=0.0).copy()
    early["time_s"] -= 7.25            # the logger's clock runs 7.25 s behind the simulation's
    assert abs(v.align(sim, early).offset_s + 7.25) < 0.02


def test_alignment_on_another_signal_and_rate():
    sim = sim_frame()
    tr = truth()
    a = v.align(sim, tr, "battery_current_a")
    assert abs(a.offset_s - DELAY_S) < ONE_SAMPLE
    a = v.align(sim, tr, rate_hz=2.0)
    assert abs(a.offset_s - DELAY_S) < 0.5          # within one sample of the 2 Hz grid
    a = v.align(sim, tr, window=(140.0, 340.0))
    assert abs(a.offset_s - DELAY_S) < ONE_SAMPLE


def test_max_lag_limits_the_search():
    sim = sim_frame()
    a = v.align(sim, truth(), max_lag_s=5.0)
    assert abs(a.offset_s) <= 5.0 + 1e-9
    a = v.align(sim, truth(), max_lag_s=20.0)
    assert abs(a.offset_s - DELAY_S) < ONE_SAMPLE


def test_manual_offset_overrides_and_reports_its_correlation():
    sim, tr = sim_frame(), truth()
    a = v.align(sim, tr, offset_s=10.0)
    b = v.align(sim, tr, offset_s=DELAY_S)
    assert a.method == "manual" and a.offset_s == 10.0
    assert b.correlation > a.correlation and b.correlation > 0.99
    shifted = b.apply(tr)
    assert np.allclose(shifted["time_s"], tr["time_s"] - DELAY_S)
    assert shifted.attrs["time_offset_s"] == DELAY_S
    d = b.as_dict()
    assert d["offset_s"] == DELAY_S and d["method"] == "manual"


def test_per_segment_offsets_are_each_recovered():
    sim = sim_frame()
    meas = segmented_truth()
    g = v.align(sim, meas)
    sa = v.align_segments(sim, meas, SEGMENTS)
    assert [s.name for s in sa.segments] == ["first", "second", "third"]
    for s, d in zip(sa.segments, SEGMENT_DELAYS):
        assert s.method == "xcorr" and abs(s.offset_s - d) < ONE_SAMPLE, s
        assert s.correlation > 0.99
    assert sa.global_alignment.offset_s == pytest.approx(g.offset_s)
    # one global offset cannot fit every segment; the per-segment one does
    on = sa.apply(meas)
    assert set(on["segment"]) == {0, 1, 2} and on["time_s"].is_monotonic_increasing
    for i, (name, a, b) in enumerate(SEGMENTS):
        cs = v.compare_signal(sim, on, "speed_mps", window=(a, b))
        cg = v.compare_signal(sim, g.apply(meas), "speed_mps", window=(a, b))
        assert cs.mae < 0.1 and cs.r2 > 0.99
        assert cs.mae <= cg.mae + 1e-12
    assert max(v.compare_signal(sim, g.apply(meas), "speed_mps", window=(a, b)).mae
               for _, a, b in SEGMENTS) > 0.5
    d = sa.as_dict()
    assert d["global"]["method"] == "xcorr" and len(d["segments"]) == 3 and d["segments"][1]["name"] == "second"


def test_segments_from_plain_windows_a_cycle_like_object_and_hand_set_offsets():
    sim = sim_frame()
    meas = segmented_truth()
    wins = [(a, b) for _, a, b in SEGMENTS]
    sa = v.align_segments(sim, meas, wins, offsets={1: 24.0})
    assert sa.segments[1].method == "manual" and sa.segments[1].offset_s == 24.0
    assert abs(sa.segments[2].offset_s - SEGMENT_DELAYS[2]) < ONE_SAMPLE
    assert sa.segments[0].name == "segment_0"

    class CycleLike:
        segments = SEGMENTS
    sb = v.align_segments(sim, meas, CycleLike(), offsets=[None, None, 30.0], global_offset=25.0)
    assert sb.global_alignment.method == "manual"
    assert sb.offsets[2] == 30.0 and abs(sb.offsets[0] - SEGMENT_DELAYS[0]) < ONE_SAMPLE
    sc = v.align_segments(sim, meas, SEGMENTS, offsets={"third": 31.0})
    assert sc.segments[2].method == "manual"


def test_flat_or_uncorrelated_segment_falls_back_to_the_global_offset():
    sim = sim_frame()
    meas = truth()
    # 128-160 s of 505 is a stop: the simulated speed is flat there
    sa = v.align_segments(sim, meas, [(0.0, 120.0), (128.0, 160.0)], search_s=30.0)
    assert sa.segments[0].method == "xcorr"
    assert sa.segments[1].method == "global" and "flat" in sa.segments[1].note
    assert sa.segments[1].offset_s == sa.global_alignment.offset_s
    noise = meas.copy()
    noise["speed_mps"] = np.random.default_rng(5).normal(size=len(noise))
    sb = v.align_segments(sim, noise, [(20.0, 120.0)], global_offset=12.3, min_correlation=0.5)
    assert sb.segments[0].method == "global" and "best correlation" in sb.segments[0].note


def test_two_measured_sources_align_with_each_other():
    # a 1 Hz GPS speed against the 10 Hz CAN speed of the same drive, GPS started 40 s later
    can = truth()
    gps = truth(noise=True, seed=4).iloc[::10].copy()
    gps["time_s"] = gps["time_s"] - 40.0
    gps = gps[gps["time_s"] >= 0]
    a = v.align(can, gps)               # "simulated" = the reference: here the CAN log
    assert abs(a.offset_s + 40.0) < 0.1


def test_alignment_errors():
    sim = sim_frame()
    with pytest.raises(InputError, match="no column 'wheel_speed_mps'"):
        v.align(sim, truth(), "wheel_speed_mps")
    with pytest.raises(InputError, match="segment 0 .* ends before it starts"):
        v.align_segments(sim, truth(), [(10.0, 5.0)])
    with pytest.raises(InputError, match="offsets: no segment 'fourth'"):
        v.align_segments(sim, truth(), SEGMENTS, offsets={"fourth": 1.0})
    flat = truth()
    flat["speed_mps"] = 0.0
    with pytest.raises(InputError, match="no offset with enough overlap"):
        v.align(sim, flat)
