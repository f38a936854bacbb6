"""Drive cycles: shipped traces, the assembled E&EC, user CSV files and their validation (docs/spec.md, 12)."""
from pathlib import Path

import numpy as np
import pytest

import phevsim
from phevsim import InputError
from phevsim import cycles as cycmod
from phevsim.units import KMH_TO_MPS, MILE_M, MPH_TO_MPS

# each shipped trace's duration [s], distance [m] and top speed [m/s], as published with it
TABLE = {
    "udds": (1369, 11.99e3, 56.7 * MPH_TO_MPS),
    "hwfet": (765, 16.51e3, 59.9 * MPH_TO_MPS),
    "us06": (600, 12.89e3, 80.3 * MPH_TO_MPS),
    "wltc3b": (1800, 23.27e3, 131.3 * KMH_TO_MPS),
    "eec_to_track": (379, 2.09 * MILE_M, 49.4 * MPH_TO_MPS),
    "eec_city_highway": (1290, 14.12 * MILE_M, 70.5 * MPH_TO_MPS),
    "eec_from_track": (374, 2.16 * MILE_M, 46.2 * MPH_TO_MPS),
}
README_NAMES = ["udds", "hwfet", "us06", "us06_city", "us06_highway", "505", "wltc3b", "eec_to_track",
                "eec_city_highway", "eec_from_track", "eec"]


@pytest.fixture(scope="module")
def eec():
    return phevsim.load_cycle("eec")


def test_every_readme_cycle_is_shipped():
    assert set(README_NAMES) <= set(cycmod.names())


@pytest.mark.parametrize("name", README_NAMES)
def test_shipped_cycle_is_well_formed(name):
    c = phevsim.load_cycle(name)
    assert c.time_s[0] == 0.0
    assert np.all(np.diff(c.time_s) > 0)
    assert np.all(np.isfinite(c.speed_mps)) and np.all(c.speed_mps >= 0)
    n = len(c.time_s)
    assert len(c.speed_mps) == len(c.grade) == len(c.key) == len(c.shifter) == len(c.brake_hold) == n
    assert c.speed_mps[0] == 0.0 and c.speed_mps[-1] == 0.0
    assert c.description


@pytest.mark.parametrize("name", list(TABLE))
def test_shipped_cycle_duration_distance_top_speed(name):
    dur, dist, top = TABLE[name]
    c = phevsim.load_cycle(name)
    assert c.duration_s == pytest.approx(dur, rel=0.01)
    assert c.distance_m == pytest.approx(dist, rel=0.01)
    assert c.top_speed_mps == pytest.approx(top, rel=0.01)
    assert np.allclose(np.diff(c.time_s), 1.0)  # 1 Hz traces


def test_505_is_the_first_505_s_of_udds():
    u, f = phevsim.load_cycle("udds"), phevsim.load_cycle("505")
    assert f.duration_s == 505.0
    assert np.array_equal(f.time_s, u.time_s[:506])
    assert np.array_equal(f.speed_mps, u.speed_mps[:506])


def test_us06_city_and_highway_parts():
    u = phevsim.load_cycle("us06")
    city, hwy = phevsim.load_cycle("us06_city"), phevsim.load_cycle("us06_highway")
    # city: 0-130 s and 495-600 s joined with a 1 s gap; highway: 130-495 s
    assert (city.duration_s - 1.0) + hwy.duration_s == pytest.approx(u.duration_s)
    assert hwy.duration_s == pytest.approx(365.0)
    assert city.duration_s == pytest.approx(130.0 + 1.0 + 105.0)
    assert np.array_equal(hwy.speed_mps, u.speed_mps[130:496])
    assert np.array_equal(city.speed_mps, np.concatenate([u.speed_mps[:131], u.speed_mps[495:]]))
    assert city.distance_m + hwy.distance_m == pytest.approx(u.distance_m, rel=0.01)
    assert hwy.top_speed_mps == pytest.approx(u.top_speed_mps)


def test_eec_has_ten_segments_in_order(eec):
    names = [s[0] for s in eec.segments]
    assert len(names) == 10
    assert names[0] == "to_track" and names[-1] == "from_track"
    assert names[4] == "key_off_soak"
    assert sum("city_highway" in n for n in names) == 7
    starts = [s[1] for s in eec.segments]
    ends = [s[2] for s in eec.segments]
    assert starts[0] == 0.0
    assert all(b > a for a, b in zip(starts, ends))
    assert all(s_next > e for e, s_next in zip(ends, starts[1:]))


def test_eec_duration_and_distance(eec):
    """docs/spec.md, 12: to-track + 3 x city/highway + 1083 s soak + 4 x city/highway + from-track: 10 875 s, 103.09 mi."""
    assert eec.distance_m / MILE_M == pytest.approx(103.09, rel=0.005)
    assert eec.top_speed_mps == pytest.approx(70.5 * MPH_TO_MPS, rel=0.01)
    assert eec.duration_s == pytest.approx(10875.0, abs=0.5)


def test_eec_key_off_soak(eec):
    """docs/spec.md, 12: an 18 min (1083 s) soak: Park, key off, then accessory, run, crank, run, Drive."""
    name, t0, t1 = eec.segments[4]
    m = (eec.time_s >= t0) & (eec.time_s <= t1)
    key, shifter, v = eec.key[m], eec.shifter[m], eec.speed_mps[m]
    assert np.all(v == 0.0)
    assert np.mean(key == 0) > 0.95
    # the key sequence at the end, collapsed: off -> accessory -> run -> crank -> run
    seq = [int(k) for i, k in enumerate(key) if i == 0 or k != key[i - 1]]
    assert seq == [0, 1, 2, 3, 2]
    assert shifter[0] == 1 and shifter[-1] == 4
    assert np.all(shifter[:-1] == 1)
    assert t1 - t0 == pytest.approx(1083.0, abs=0.5)


def test_eec_city_highway_periods_identical(eec):
    ch = phevsim.load_cycle("eec_city_highway")
    for name, t0, t1 in eec.segments:
        if name.startswith("city_highway"):
            m = (eec.time_s >= t0) & (eec.time_s <= t1)
            assert np.array_equal(eec.speed_mps[m], ch.speed_mps)
            assert np.array_equal(eec.key[m], ch.key)


def test_eec_segments_carry_key_and_shifter():
    c = phevsim.load_cycle("eec_to_track")
    assert set(np.unique(c.key)) <= {0, 1, 2, 3}
    assert set(np.unique(c.shifter)) <= {1, 4}
    assert c.key[0] == 0 and 2 in c.key
    assert c.brake_hold.max() == 1


def test_cycle_names_case_insensitive():
    assert np.array_equal(phevsim.load_cycle("UDDS").speed_mps, phevsim.load_cycle("udds").speed_mps)


SHARED = Path("/work/shared/data/cycles")


@pytest.mark.skipif(not SHARED.exists(), reason="shared cycle data not present")
@pytest.mark.parametrize("file, name", [("udds.csv", "udds"), ("hwfet.csv", "hwfet"), ("us06.csv", "us06"),
                                        ("wltc_class3b.csv", "wltc3b"), ("eec_to_track.csv", "eec_to_track"),
                                        ("eec_city_highway.csv", "eec_city_highway"),
                                        ("eec_from_track.csv", "eec_from_track")])
def test_package_copies_match_the_source_data(file, name):
    src = cycmod.read_csv(SHARED / file)
    pkg = phevsim.load_cycle(name)
    assert np.array_equal(src.time_s, pkg.time_s)
    assert np.allclose(src.speed_mps, pkg.speed_mps, atol=1e-9)
    assert np.array_equal(src.key, pkg.key) and np.array_equal(src.shifter, pkg.shifter)


# ------------------------------------------------------------------------------------------- user CSV
def write(tmp_path, text, name="c.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_user_csv_mps(tmp_path):
    c = phevsim.load_cycle(write(tmp_path, "time_s,speed_mps\n0,0\n1,2.5\n2,5\n3,0\n"))
    assert c.name == "c"
    assert list(c.speed_mps) == [0, 2.5, 5, 0]
    assert c.distance_m == pytest.approx(1.25 + 3.75 + 2.5)
    assert np.all(c.grade == 0) and np.all(c.key == 2) and np.all(c.shifter == 4)


@pytest.mark.parametrize("col, k", [("speed_mph", MPH_TO_MPS), ("speed_kmh", KMH_TO_MPS), ("speed_mps", 1.0)])
def test_user_csv_speed_units_converted(tmp_path, col, k):
    c = phevsim.load_cycle(write(tmp_path, f"time_s,{col}\n0,0\n1,10\n2,20\n"))
    assert c.speed_mps == pytest.approx(np.array([0, 10, 20]) * k)


@pytest.mark.parametrize("unit, k", [("mph", MPH_TO_MPS), ("kmh", KMH_TO_MPS), ("mps", 1.0)])
def test_user_csv_bare_speed_with_unit_option(tmp_path, unit, k):
    c = phevsim.load_cycle(write(tmp_path, "time_s,speed\n0,0\n1,10\n"), speed_unit=unit)
    assert c.speed_mps == pytest.approx([0, 10 * k])


def test_user_csv_grade_pct_converted(tmp_path):
    c = phevsim.load_cycle(write(tmp_path, "time_s,speed_mps,grade_pct\n0,0,0\n1,1,4\n2,2,-4\n3,0,2.5\n"))
    assert c.grade == pytest.approx([0, 0.04, -0.04, 0.025])
    c = phevsim.load_cycle(write(tmp_path, "time_s,speed_mps,grade\n0,0,0\n1,1,0.04\n", "g.csv"))
    assert c.grade == pytest.approx([0, 0.04])


def test_user_csv_extra_columns_and_time_offset(tmp_path):
    text = "time_s,speed_mps,key,shifter,brake_hold\n10,0,0,1,1\n11,0,2,4,1\n12,1,2,4,0\n"
    c = phevsim.load_cycle(write(tmp_path, text))
    assert list(c.time_s) == [0, 1, 2]
    assert list(c.key) == [0, 2, 2]
    assert list(c.shifter) == [1, 4, 4]
    assert list(c.brake_hold) == [1, 1, 0]


def test_user_csv_header_case_spaces_and_column_order(tmp_path):
    c = phevsim.load_cycle(write(tmp_path, " Speed_MPH , Time_s \n0,0\n10,1\n"))
    assert list(c.time_s) == [0, 1]
    assert c.speed_mps == pytest.approx([0, 10 * MPH_TO_MPS])


@pytest.mark.parametrize("text, row", [
    ("time_s,speed_mps\n0,0\n2,1\n1,2\n", 4),          # time goes back
    ("time_s,speed_mps\n0,0\n1,1\n1,2\n", 4),          # time repeats
    ("time_s,speed_mps\n0,0\n1,nan\n2,1\n", 3),        # NaN
    ("time_s,speed_mps\n0,0\n1,inf\n2,1\n", 3),        # infinite
    ("time_s,speed_mps\n0,0\n1,-3\n2,1\n", 3),         # negative speed
    ("time_s,speed_mps\n0,0\n1,fast\n2,1\n", 3),       # not a number
    ("time_s,speed_mps\n0,0\n1,\n2,1\n", 3),           # missing value
    ("time_s,speed_mps\n0,0\n1\n2,1\n", 3),            # short row
    ("time_s,speed_mps\n0,0\nnan,1\n2,1\n", 3),        # NaN time
    ("time_s,speed_mps,grade\n0,0,0\n1,1,0.9\n", 3),   # grade > 50 %: a % given as rise/run
    ("time_s,speed_mps\n0,0\n1,300\n", 3),             # beyond any road vehicle (wrong unit)
    ("time_s,speed_mps,key\n0,0,0\n1,1,7\n", 3),       # key out of range
])
def test_user_csv_errors_name_the_line(tmp_path, text, row):
    p = write(tmp_path, text)
    with pytest.raises(InputError) as e:
        phevsim.load_cycle(p)
    msg = str(e.value)
    assert f"line {row}" in msg
    assert str(p) in msg
    assert "\n" not in msg


def test_user_csv_row_number_is_the_file_line(tmp_path):
    """A blank line before the bad row: the row named must still be the line the user opens."""
    p = write(tmp_path, "time_s,speed_mps\n0,0\n\n1,-3\n2,1\n")
    with pytest.raises(InputError, match="line 4"):
        phevsim.load_cycle(p)


@pytest.mark.parametrize("text, what", [
    ("", "empty"),
    ("\n\n  \n", "empty"),
    ("time_s,speed\n0,0\n1,1\n", "unit"),                 # speed without a unit
    ("time_s,velocity_mps\n0,0\n1,1\n", "speed"),         # no speed column
    ("seconds,speed_mps\n0,0\n1,1\n", "time"),            # no time column
    ("time_s,speed_mps\n", "two data rows"),              # header only
    ("time_s,speed_mps\n0,0\n", "two data rows"),         # a single sample
])
def test_user_csv_structural_errors(tmp_path, text, what):
    p = write(tmp_path, text)
    with pytest.raises(InputError, match=what) as e:
        phevsim.load_cycle(p)
    assert str(p) in str(e.value)


def test_unknown_speed_unit_option(tmp_path):
    with pytest.raises(InputError, match="furlong"):
        phevsim.load_cycle(write(tmp_path, "time_s,speed\n0,0\n1,1\n"), speed_unit="furlong")


def test_unknown_cycle_and_missing_file(tmp_path):
    with pytest.raises(InputError, match="no_such_cycle"):
        phevsim.load_cycle("no_such_cycle")
    with pytest.raises(InputError, match="no such file"):
        phevsim.load_cycle(str(tmp_path / "missing.csv"))


def test_slice_and_concatenate():
    u = phevsim.load_cycle("udds")
    s = u.slice(100, 200, "part")
    assert s.time_s[0] == 0.0 and s.duration_s == 100.0
    assert np.array_equal(s.speed_mps, u.speed_mps[100:201])
    j = cycmod.concatenate("two", [s, s], gap_s=1.0)
    assert j.duration_s == 201.0
    assert j.segments == [("part", 0.0, 100.0), ("part", 101.0, 201.0)]
    gap = 0.5 * (s.speed_mps[-1] + s.speed_mps[0]) * 1.0
    assert j.distance_m == pytest.approx(2 * s.distance_m + gap, rel=1e-9)
