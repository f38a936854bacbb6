"""Import of measured data: CSV, CAN (.asc/.blf/candump + DBC), MDF 3/4, NMEA; maps, units, errors."""
from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest
from rich.console import Console

from phevsim import InputError
from phevsim import units as U
from phevsim import validation as v
from phevsim.validation import convert
from phevsim.validation.can import decode_signal, read_frames, SignalRef
from test_validation_synth import (CAN_TOL, DATA, DBC, SIGNALS, dbc, truth, write_can, write_csv, write_mdf)

FORMATS = {"csv": ("m.csv", "csv_map.yaml"), "asc": ("m.asc", "can_map.yaml"), "blf": ("m.blf", "can_map.yaml"),
           "candump": ("m.log", "can_map.yaml"), "mdf4": ("m.mf4", "mdf_map.yaml"), "mdf3": ("m.mdf", "mdf_map.yaml")}


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    tr = truth()
    write_csv(tr, d / "m.csv")
    for suf in (".asc", ".blf", ".log"):
        write_can(tr, d / f"m{suf}")
    write_mdf(tr, d / "m.mf4", "4.10")
    write_mdf(tr, d / "m.mdf", "3.30")
    return d


@pytest.fixture(scope="module")
def imported(logs):
    return {k: v.load_measured(logs / f, DATA / m) for k, (f, m) in FORMATS.items()}


@pytest.mark.parametrize("fmt", list(FORMATS))
def test_every_format_imports_the_drive_within_encoding_resolution(imported, fmt):
    tr = truth()
    df = imported[fmt]
    assert list(df.columns) == ["time_s"] + SIGNALS
    assert df["time_s"].dtype == float
    assert np.allclose(df["time_s"].to_numpy(), tr["time_s"].to_numpy(), atol=1e-6)
    for c in SIGNALS:
        got = df[c].to_numpy()
        want = tr[c].to_numpy()
        ok = np.isfinite(got)
        assert ok.mean() > 0.999, c            # the multiplexed temperatures start one frame late
        tol = CAN_TOL[c] if fmt in ("asc", "blf", "candump") else 1e-6 * max(1.0, np.abs(want).max())
        err = np.abs(got[ok] - want[ok]).max()
        assert err <= tol, (c, err, tol)


def test_can_mdf_and_csv_of_one_drive_agree(imported):
    csv = imported["csv"]
    for fmt in ("asc", "blf", "candump", "mdf4", "mdf3"):
        for c in SIGNALS:
            a, b = imported[fmt][c].to_numpy(), csv[c].to_numpy()
            ok = np.isfinite(a) & np.isfinite(b)
            tol = CAN_TOL[c] if fmt in ("asc", "blf", "candump") else 1e-6 * max(1.0, np.abs(b).max())
            assert np.abs(a[ok] - b[ok]).max() <= tol, (fmt, c)


def test_source_description(imported, logs):
    s = imported["blf"].attrs["source"]
    assert s["format"] == "can-blf" and s["file"].endswith("m.blf")
    assert s["dbc"][0].endswith("phevsim_test.dbc")
    assert s["sample_rate_hz"] == 10.0 and s["n_samples"] == len(imported["blf"])
    assert s["frames"] == 5 * len(truth())
    ch = s["channels"]["battery_current_a"]
    assert ch["signal"] == "BMS_Status.PackCurrent" and ch["unit"] == "A" and ch["scale"] == -1.0
    assert ch["native_rate_hz"] == 10.0
    assert s["channels"]["inverter_temp_c"]["native_rate_hz"] == 5.0        # multiplexed: every other frame
    assert s["channels"]["speed_mps"]["unit"] == "km/h"
    assert s["start_time"].startswith("2023-11-14")                         # the epoch of the log
    c = imported["csv"].attrs["source"]
    assert c["format"] == "csv" and c["sample_rate_hz"] is None and c["native_rate_hz"] == 10.0
    assert c["channels"]["speed_mps"]["unit"] == "mph"
    assert c["channels"]["motor_torque_nm"]["unit"] == "lbft"
    m = imported["mdf4"].attrs["source"]
    assert m["format"] == "mdf4" and m["channels"]["soc"]["unit"] == "%" and m["channels"]["motor_temp_c"]["group"] == 1
    assert imported["mdf3"].attrs["source"]["format"] == "mdf3"
    assert v.source_of(imported["mdf4"]).format == "mdf4"


def test_vectorised_decoder_matches_cantools():
    db = dbc()
    rng = np.random.default_rng(3)
    for msg in db.messages:
        data = rng.integers(0, 256, size=(400, 8), dtype=np.uint8)
        if msg.name == "Thermal":
            data[:, 0] = rng.integers(0, 2, size=400)     # mux 0 and 1
        frames = (np.arange(400) * 0.01, data, np.full(400, 8))
        for sig in msg.signals:
            t, vals = decode_signal(SignalRef(msg, sig), frames)
            want_t, want = [], []
            for k in range(400):
                try:
                    d = msg.decode(bytes(data[k]), decode_choices=False)
                except Exception:     # cantools refuses an unknown multiplexer value: no signal
                    d = {}
                if sig.name in d:
                    want_t.append(k * 0.01)
                    want.append(float(d[sig.name]))
            assert np.allclose(t, want_t) and np.allclose(vals, want, rtol=0, atol=1e-9), (msg.name, sig.name)
    # a multiplexer value the DBC does not define selects no signal
    msg = db.get_message_by_name("Thermal")
    data = np.zeros((4, 8), np.uint8)
    data[:, 0] = [0, 1, 2, 7]
    frames = (np.arange(4.0), data, np.full(4, 8))
    t, _ = decode_signal(SignalRef(msg, msg.get_signal_by_name("InverterTemp")), frames)
    assert list(t) == [0.0]


def test_short_frames_give_no_value_for_signals_beyond_their_length():
    msg = dbc().get_message_by_name("BMS_Status")
    data = np.zeros((3, 8), np.uint8)
    data[:, 4] = 100                      # PackSOC raw 100 -> 10 %
    frames = (np.array([0.0, 0.1, 0.2]), data, np.array([8, 4, 8]))
    t, vals = decode_signal(SignalRef(msg, msg.get_signal_by_name("PackSOC")), frames)
    assert np.allclose(t, [0.0, 0.2]) and np.allclose(vals, [10.0, 10.0])


def test_can_channel_filter_and_frame_reader(logs):
    frames, t0, n = read_frames(logs / "m.log", "candump", channel="can0")
    assert n == 5 * len(truth()) and len(frames) == 5
    assert (0x18FEF100, True) in frames
    with pytest.raises(InputError, match="no frames of message"):
        v.load_measured(logs / "m.log", DATA / "can_map.yaml", can_channel="can1")


def test_can_without_map_decodes_every_dbc_signal(logs):
    df = v.load_measured(logs / "m.asc", dbc=DBC)
    names = {s.name for m in dbc().messages for s in m.signals}
    assert set(df.columns) == {"time_s"} | names
    assert np.nanmax(df["VehSpd"]) == pytest.approx(U.mps_to_kmh(truth()["speed_mps"].max()), abs=0.01)


def test_resampling_on_import(logs):
    df = v.load_measured(logs / "m.csv", DATA / "csv_map.yaml", rate_hz=2)
    assert np.allclose(np.diff(df["time_s"]), 0.5)
    assert df.attrs["source"]["sample_rate_hz"] == 2.0
    tr = truth()
    assert np.allclose(df["soc"], np.interp(df["time_s"], tr["time_s"], tr["soc"]), atol=1e-9)
    assert set(np.unique(df["gear"])) <= set(range(7))         # a state column is held, not interpolated


def test_csv_without_map_keeps_the_simulator_columns(tmp_path):
    from test_validation_synth import sim_frame
    ts = sim_frame().iloc[:500]
    ts.to_csv(tmp_path / "run.csv", index=False)
    df = v.load_measured(tmp_path / "run.csv")
    assert list(df.columns) == list(ts.columns)
    assert np.allclose(df["battery_current_a"], ts["battery_current_a"])


def test_csv_dialects_units_row_semicolons_and_decimal_comma(tmp_path):
    p = tmp_path / "eu.csv"
    p.write_text("# logger v2\nZeit;Geschw;Strom\ns;km/h;mA\n0,0;0,0;1500\n0,5;36,0;-2500\n1,0;72,0;0\n")
    cmap = {"time": {"column": "Zeit"}, "channels": {"speed_mps": "Geschw", "battery_current_a": "Strom"}}
    df = v.load_measured(p, cmap, skip_rows=1, units_row=True, decimal=",")
    assert np.allclose(df["time_s"], [0, 0.5, 1.0])
    assert np.allclose(df["speed_mps"], [0.0, 10.0, 20.0])
    assert np.allclose(df["battery_current_a"], [1.5, -2.5, 0.0])


def test_csv_time_in_ms_and_repeated_times(tmp_path):
    p = tmp_path / "ms.csv"
    p.write_text("t [ms],v [m/s]\n0,1\n100,2\n100,2\n200,3\n")
    df = v.load_measured(p, {"time": "t [ms]", "channels": {"speed_mps": "v [m/s]"}})
    assert np.allclose(df["time_s"], [0, 0.1, 0.2]) and np.allclose(df["speed_mps"], [1, 2, 3])
    assert any("repeated" in w for w in df.attrs["source"]["warnings"])


def test_gps_csv_in_knots_with_utc_times(tmp_path):
    tr = truth().iloc[::10]
    t0 = pd.Timestamp("2012-05-17T22:15:00Z")
    utc = [(t0 + pd.Timedelta(seconds=float(s))).isoformat() for s in tr["time_s"]]
    pd.DataFrame({"utc_time": utc, "sog": tr["speed_mps"] / convert.KNOT_TO_MPS}).to_csv(tmp_path / "gps.csv", index=False)
    df = v.load_measured(tmp_path / "gps.csv", DATA / "gps_map.yaml")
    assert np.allclose(df["time_s"], tr["time_s"], atol=1e-6)
    assert np.allclose(df["speed_mps"], tr["speed_mps"], atol=1e-9)
    assert df.attrs["source"]["start_time"].startswith("2012-05-17T22:15:00")


def _nmea(body: str) -> str:
    x = 0
    for ch in body:
        x ^= ord(ch)
    return f"${body}*{x:02X}"


def test_nmea_rmc_and_vtg_speed(tmp_path):
    tr = truth().iloc[::10].reset_index(drop=True)
    lines = []
    for k, (t, s) in enumerate(zip(tr["time_s"], tr["speed_mps"])):
        tod = (23 * 3600 + 59 * 60 + t) % 86400.0          # crosses midnight at t = 60 s
        day = "170512" if 23 * 3600 + 59 * 60 + t < 86400 else "180512"
        hh, rem = divmod(tod, 3600)
        mm, ss = divmod(rem, 60)
        hms = f"{int(hh):02d}{int(mm):02d}{ss:05.2f}"
        kn = s / convert.KNOT_TO_MPS
        lines.append(_nmea(f"GPRMC,{hms},A,4807.038,N,01131.000,E,{kn:.3f},84.4,{day},,,A"))
        lines.append(_nmea(f"GPVTG,84.4,T,,M,{kn:.3f},N,{U.mps_to_kmh(s):.3f},K,A"))
    lines.insert(5, "$GPRMC,235905.00,A,4807.038,N,01131.000,E,99.0,84.4,170512,,,A*00")   # bad checksum
    (tmp_path / "drive.nmea").write_text("\n".join(lines) + "\n")
    df = v.load_measured(tmp_path / "drive.nmea")
    assert list(df.columns) == ["time_s", "speed_mps"]
    assert np.allclose(df["time_s"], tr["time_s"], atol=1e-6)           # through midnight
    assert np.abs(df["speed_mps"] - tr["speed_mps"]).max() <= 0.0005 * convert.KNOT_TO_MPS + 1e-12
    src = df.attrs["source"]
    assert src["start_time"].startswith("2012-05-17T23:59:00") and any("checksum" in w for w in src["warnings"])
    df2 = v.load_measured(tmp_path / "drive.nmea", {"channels": {"speed_mps": "VTG.speed_kmh"}})
    assert np.abs(df2["speed_mps"] - tr["speed_mps"]).max() <= 0.0005 / 3.6 + 1e-12


def test_multirate_mdf_goes_onto_the_fastest_grid(tmp_path):
    from asammdf import MDF, Signal
    t10 = np.arange(0, 60, 0.1)
    t1 = np.arange(0, 60, 1.0)
    mdf = MDF(version="4.10")
    mdf.append([Signal(t10 * 2.0, t10, name="Spd", unit="km/h")])
    mdf.append([Signal(20 + t1, t1, name="T", unit="degC"), Signal(t1, t1, name="Spd", unit="km/h")])
    mdf.save(str(tmp_path / "mr.mf4"))
    mdf.close()
    with pytest.raises(InputError, match="in groups 0, 1; set 'group:'"):
        v.load_measured(tmp_path / "mr.mf4", {"channels": {"speed_mps": "Spd", "motor_temp_c": "T"}})
    df = v.load_measured(tmp_path / "mr.mf4", {"channels": {"speed_mps": {"signal": "Spd", "group": 0},
                                                            "motor_temp_c": "T"}})
    assert df.attrs["source"]["sample_rate_hz"] == 10.0
    assert np.allclose(df["speed_mps"], df["time_s"] * 2.0 / 3.6)
    ok = np.isfinite(df["motor_temp_c"])
    assert np.allclose(df["motor_temp_c"][ok], 20 + df["time_s"][ok])
    assert not ok.iloc[-5:].any()                                   # no extrapolation past 59 s


def test_progress_bar_draws_on_a_terminal(logs):
    buf = io.StringIO()
    v.load_measured(logs / "m.csv", DATA / "csv_map.yaml", progress=Console(file=buf, force_terminal=True, width=100))
    v.load_measured(logs / "m.mf4", DATA / "mdf_map.yaml", progress=Console(file=buf, force_terminal=True, width=100))
    v.load_measured(logs / "m.blf", DATA / "can_map.yaml", progress=Console(file=buf, force_terminal=True, width=100))
    out = buf.getvalue()
    assert "reading m.csv" in out and "reading m.mf4" in out and "reading m.blf" in out


def test_unit_conversions_use_phevsim_units():
    assert convert.convert(60.0, "mph", "speed_mps") == pytest.approx(U.mph_to_mps(60.0))
    assert convert.convert(36.0, "km/h", "speed_mps") == pytest.approx(10.0)
    assert convert.convert(10.0, "knots", "speed_mps") == pytest.approx(5.144444, rel=1e-6)
    assert convert.convert(10.0, "kn", "front_force_n") == pytest.approx(10000.0)     # kN for a force
    assert convert.convert(212.0, "degF", "motor_temp_c") == pytest.approx(100.0)
    assert convert.convert(300.0, "K", "motor_temp_c") == pytest.approx(26.85)
    assert convert.convert(50.0, "%", "soc") == pytest.approx(0.5)
    assert convert.convert(1000.0, "rad/s", "motor_speed_rpm") == pytest.approx(U.radps_to_rpm(1000.0))
    assert convert.convert(3.6, "kg/h", "fuel_rate_gps") == pytest.approx(1.0)
    assert convert.convert(5000.0, "W", "engine_power_kw") == pytest.approx(5.0)
    assert convert.convert(1.0, "mi", "distance_m") == pytest.approx(U.MILE_M)
    assert convert.unit_from_header("Speed [mph]") == "mph" and convert.unit_from_header("I (A)") == "A"
    with pytest.raises(InputError, match="unit 'mph' cannot be converted to column 'battery_current_a'"):
        convert.convert(1.0, "mph", "battery_current_a")


# ------------------------------------------------------------------------------------------ errors
def _one_line(e):
    msg = str(e.value)
    assert "\n" not in msg
    return msg


def test_errors_name_the_file_and_the_field(logs, tmp_path):
    with pytest.raises(InputError) as e:
        v.load_measured(tmp_path / "nope.csv")
    assert "nope.csv: measured data file not found" in _one_line(e)
    with pytest.raises(InputError) as e:
        v.load_measured(logs / "m.csv", {"time": "Time [s]", "channels": {"speed_mps": "Sped [mph]"}})
    assert "no column 'Sped [mph]' for channel speed_mps" in _one_line(e) and "Speed [mph]" in str(e.value)
    with pytest.raises(InputError) as e:
        v.load_measured(logs / "m.csv", {"time": "Time [s]", "channels": {"speed_mps": {"signal": "Gear", "unit": "furlong"}}})
    assert "unit 'furlong'" in _one_line(e) and "speed_mps" in str(e.value)
    with pytest.raises(InputError) as e:
        v.load_measured(logs / "m.asc", DATA / "can_map.yaml", dbc=tmp_path / "missing.dbc")
    assert "missing.dbc: DBC file not found" in _one_line(e)
    with pytest.raises(InputError) as e:
        v.load_measured(logs / "m.asc", {"dbc": str(DBC), "channels": {"speed_mps": "VehicleSpeed.Speed"}})
    assert "message 'VehicleSpeed' has no signal 'Speed'" in _one_line(e)
    with pytest.raises(InputError) as e:
        v.load_measured(logs / "m.mf4", {"channels": {"speed_mps": "VehSpeed"}})
    assert "no channel 'VehSpeed' for speed_mps" in _one_line(e) and "VehSpd" in str(e.value)
    df = v.load_measured(logs / "m.mf4", {"channels": {"speed_mps": "GearPos"}})   # no unit in the MDF
    assert "speed_mps: no unit given or declared for 'GearPos'; assumed mps" in df.attrs["source"]["warnings"]
    with pytest.raises(InputError) as e:
        v.load_measured(logs / "m.mf4", {"channels": {"speed_mps": "BattCurr"}})  # 'A' is not a speed
    assert "the log's unit 'A' of 'BattCurr' is not a speed unit" in _one_line(e)


def test_bad_cells_name_the_row(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("time_s,speed_mps\n0,1\n0.1,2\n0.2,fast\n0.3,4\n")
    with pytest.raises(InputError) as e:
        v.load_measured(p)
    assert "line 4" in _one_line(e) and "'speed_mps'" in str(e.value) and "'fast'" in str(e.value)
    with pytest.raises(InputError) as e:
        v.load_measured(p, {"channels": {"speed_mps": "speed_mps"}})
    assert "line 4" in _one_line(e)
    p.write_text("time_s,speed_mps\n0,1\n0.1,2\n0.05,3\n")
    with pytest.raises(InputError) as e:
        v.load_measured(p)
    assert "line 4: time goes backwards" in _one_line(e)
    p.write_text("speed,x\n1,2\n")
    with pytest.raises(InputError) as e:
        v.load_measured(p)
    assert "no time column" in _one_line(e)


def test_bad_channel_maps(tmp_path, logs):
    cases = [
        ("channels: {speed_mps: VehSpd}\nrate: 10\n", "unknown key 'rate'"),
        ("channels:\n  speed_mps: {signal: VehSpd, gain: 2}\n", "channels.speed_mps: unknown key 'gain'"),
        ("channels:\n  Speed: VehSpd\n", "'Speed' is not a valid column name"),
        ("channels:\n  speed_mps: {unit: mph}\n", "channels.speed_mps: missing 'signal'"),
        ("channels:\n  speed_mps: {signal: x, scale: fast}\n", "channels.speed_mps.scale must be a number"),
        ("format: xls\nchannels: {speed_mps: x}\n", "format 'xls'"),
        ("options: {rate: 1}\nchannels: {speed_mps: x}\n", "options: unknown option 'rate'"),
        ("dbc: a.dbc\n", "missing 'channels'"),
        ("channels: [speed_mps\n", "not valid YAML (line"),
    ]
    for text, want in cases:
        p = tmp_path / "map.yaml"
        p.write_text(text)
        with pytest.raises(InputError) as e:
            v.load_channel_map(p)
        assert want in _one_line(e) and "map.yaml" in str(e.value), (text, str(e.value))
    with pytest.raises(InputError, match="channel map file not found"):
        v.load_measured(logs / "m.csv", tmp_path / "nomap.yaml")


def test_not_a_log(tmp_path):
    p = tmp_path / "x.mf4"
    p.write_text("hello")
    with pytest.raises(InputError, match="x.mf4: not a readable MDF file"):
        v.load_measured(p)
    p = tmp_path / "x.blf"
    p.write_bytes(b"\0" * 200)
    with pytest.raises(InputError, match="x.blf: not a BLF file"):
        v.load_measured(p, dbc=DBC)
    p = tmp_path / "x.log"
    p.write_text("")
    with pytest.raises(InputError, match="x.log: no CAN frames"):
        v.load_measured(p, dbc=DBC)


def test_format_detection(tmp_path, logs):
    for name, fmt in (("m.csv", "csv"), ("m.asc", "can"), ("m.blf", "can"), ("m.log", "can"), ("m.mf4", "mdf"),
                      ("m.mdf", "mdf")):
        assert v.detect_format(logs / name) == fmt
    (tmp_path / "blob").write_bytes((logs / "m.mf4").read_bytes()[:64])
    assert v.detect_format(tmp_path / "blob") == "mdf"
    (tmp_path / "gps.txt").write_text(_nmea("GPRMC,000000.00,A,4807.038,N,01131.000,E,1.0,84.4,170512,,,A") + "\n")
    assert v.detect_format(tmp_path / "gps.txt") == "nmea"
