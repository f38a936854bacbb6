"""Bad input to the measured-log workflow (`phevsim validate --data LOG --map MAP.yaml`): one line on
stderr that names the file, field or row and what is wrong, exit 2; no traceback, no warning, no
silent NaN (README, "Bad input")."""
import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from phevsim import validation as v
from phevsim.cli import app
from phevsim.errors import InputError
from phevsim.units import MPH_TO_MPS

from entry_point import one_line_error

runner = CliRunner()

# a 42 s drive: the cycle (mph) and a 10 Hz log of it (m/s)
CYCLE = [(0, 0), (3, 0), (10, 15), (20, 25), (30, 25), (38, 0), (42, 0)]
MAP = "time:\n  column: time_s\n  unit: s\nchannels:\n  speed_mps: speed_mps\n  soc: soc\n"


def _log_rows():
    t = np.round(np.arange(0, 42.0 + 1e-9, 0.1), 1)
    mph = np.interp(t, [a for a, _ in CYCLE], [b for _, b in CYCLE])
    return [f"{a:g},{b * MPH_TO_MPS:.4f},0.9" for a, b in zip(t, mph)]


@pytest.fixture()
def drive(tmp_path):
    """(cycle CSV, log CSV, map YAML) of a drive that `validate` accepts; tests spoil one of them."""
    cyc = tmp_path / "drive.csv"
    cyc.write_text("time_s,speed_mph\n" + "".join(f"{a},{b}\n" for a, b in CYCLE))
    log = tmp_path / "log.csv"
    log.write_text("time_s,speed_mps,soc\n" + "\n".join(_log_rows()) + "\n")
    cmap = tmp_path / "map.yaml"
    cmap.write_text(MAP)
    return cyc, log, cmap


def validate(*args):
    return runner.invoke(app, ["validate", *map(str, args)])


def one_error(r, *named) -> str:
    """The single stderr line of a refused command (exit 2); it names every string of ``named``."""
    assert "Traceback" not in r.output and (r.exception is None or isinstance(r.exception, SystemExit))
    return one_line_error(r.exit_code, r.stderr, *named)
    return lines[0]


def test_the_drive_is_accepted(drive):
    cyc, log, cmap = drive
    r = validate("--data", log, "--map", cmap, "--cycle", cyc, "--json")
    assert r.exit_code == 0, r.output
    assert not r.stderr.strip()


# ------------------------------------------------------------------------------- 1. not UTF-8
def test_a_channel_map_that_is_not_utf8(drive):
    cyc, log, cmap = drive
    cmap.write_bytes(b"channels:\n  speed_mps: caf\xe9\n")
    msg = one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "map.yaml", "line 2", "0xe9",
                    "not UTF-8")
    assert "UnicodeDecodeError" not in msg


@pytest.mark.parametrize("dialect", ["comma", "semicolon"])   # pyarrow's and pandas' readers
def test_a_log_cell_that_is_not_utf8(drive, dialect):
    cyc, log, cmap = drive
    rows = _log_rows()
    rows[19] = "1.9,\xe9,0.9"                        # line 21 of the file
    text = "time_s,speed_mps,soc\n" + "\n".join(rows) + "\n"
    if dialect == "semicolon":
        text = text.replace(",", ";").replace(".", ",")
        cmap.write_text(MAP + "options:\n  delimiter: ';'\n  decimal: ','\n")
    log.write_bytes(text.encode("latin-1"))
    one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "log.csv", "line 21", "not UTF-8")


def test_a_log_header_that_is_not_utf8(tmp_path):
    p = tmp_path / "h.csv"
    p.write_bytes(b"time_s,Geschwindigkeit [km/h],D\xfcse\n0,1,2\n0.1,2,3\n")
    with pytest.raises(InputError, match=r"h.csv: line 1: byte 0xfc is not UTF-8"):
        v.load_measured(p)


# ------------------------------------------------------------------------------- 2. --offset
@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_offset_must_be_finite(drive, value):
    cyc, log, cmap = drive
    one_error(validate("--data", log, "--map", cmap, "--cycle", cyc, "--offset", value), "--offset", value,
              "not a finite number")
    one_error(validate("--data", log, "--map", cmap, "--cycle", "eec", "--segment-offset", f"to_track={value}"),
              "--segment-offset", "not a finite number")


def test_offset_without_overlap(drive):
    cyc, log, cmap = drive
    for value in ("1e9", "-100"):
        msg = one_error(validate("--data", log, "--map", cmap, "--cycle", cyc, "--offset", value),
                        "no overlap", "log.csv", "0 to 42 s")
        assert msg.split("error: ", 1)[-1].startswith("--offset ")       # the option the user gave
        assert "nan" not in msg.lower().replace("--offset", "")
    r = validate("--data", log, "--map", cmap, "--cycle", cyc, "--offset", "2", "--json")
    assert r.exit_code == 0, r.output           # a partial overlap is fine


def test_align_api_refuses_a_bad_manual_offset():
    t = np.arange(0, 50.0, 0.1)
    df = pd.DataFrame({"time_s": t, "speed_mps": np.sin(t / 5.0) + 1.0})
    with pytest.raises(InputError, match="not a finite number"):
        v.align(df, df, offset_s=float("nan"))
    with pytest.raises(InputError, match="leaves no overlap"):
        v.align(df, df, offset_s=1e9)
    with pytest.raises(InputError, match="segment b .* not a finite number"):
        v.align_segments(df, df, [("a", 0, 20), ("b", 20, 49)], global_offset=0.0, offsets={"b": float("inf")})
    assert v.align(df, df, offset_s=1.0).method == "manual"


# --------------------------------------------------------------------- 3. map numbers finite
@pytest.mark.parametrize("entry, field", [
    ("{signal: speed_mps, scale: .nan}", "channels.speed_mps.scale"),
    ("{signal: speed_mps, scale: .inf}", "channels.speed_mps.scale"),
    ("{signal: speed_mps, scale: -.inf}", "channels.speed_mps.scale"),
    ("{signal: speed_mps, offset: .nan}", "channels.speed_mps.offset"),
])
def test_map_scale_and_offset_must_be_finite(drive, entry, field):
    cyc, log, cmap = drive
    cmap.write_text(f"channels:\n  speed_mps: {entry}\n")
    msg = one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "map.yaml", field, "finite")
    assert "same drive" not in msg


# ------------------------------------------------------------------ 4. absurd values in the log
@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize("cell, why", [("1e300", "1e+300 is out of range"), ("inf", "inf is not a finite"),
                                       ("-1e13", "-1e+13 is out of range")])
def test_an_absurd_log_value_names_the_line(drive, cell, why):
    cyc, log, cmap = drive
    rows = _log_rows()
    rows[101] = f"10.1,{cell},0.9"                   # line 103 of the file
    log.write_text("time_s,speed_mps,soc\n" + "\n".join(rows) + "\n")
    msg = one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "log.csv", "line 103", "10.1 s",
                    "'speed_mps'", why)
    assert len(msg.replace(str(log), "")) < 150 and "0000000000" not in msg    # no 300-digit number


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_a_value_that_overflows_after_scaling(drive):
    cyc, log, cmap = drive
    cmap.write_text("channels:\n  speed_mps: {signal: speed_mps, scale: 1.0e+300, unit: mph}\n")
    one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "log.csv", "'speed_mps'",
              "after scale, offset and unit conversion")


def test_nan_and_empty_cells_are_gaps(tmp_path):
    p = tmp_path / "gaps.csv"
    p.write_text("time_s,speed_mps\n0,1\n0.1,NaN\n0.2,\n0.3,4\n")
    df = v.load_measured(p, {"channels": {"speed_mps": "speed_mps"}})
    assert df["speed_mps"].isna().tolist() == [False, True, True, False]


# --------------------------------------------------------------- 5. errors that name the file
def test_a_log_with_only_a_header(drive):
    cyc, log, cmap = drive
    log.write_text("time_s,speed_mps,soc\n")
    one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "log.csv", "no data rows")


def test_a_log_too_short_or_without_speed_values(drive):
    cyc, log, cmap = drive
    log.write_text("time_s,speed_mps,soc\n0,0,0.9\n0.1,0.1,0.9\n")
    one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "log.csv", "fewer than 3 samples")
    log.write_text("time_s,speed_mps,soc\n" + "".join(f"{k / 10},,0.9\n" for k in range(100)))
    one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "log.csv", "values of 'speed_mps'")


def test_a_can_log_without_a_dbc(drive, tmp_path):
    cyc, _, cmap = drive
    can_log = tmp_path / "drive.log"
    can_log.write_text("(1700000000.000000) can0 123#0011223344556677\n")
    cmap.write_text("channels:\n  speed_mps: Speed.VehSpeed\n")
    one_error(validate("--data", can_log, "--map", cmap, "--cycle", cyc), "drive.log", "needs a DBC", "map.yaml")


@pytest.mark.parametrize("option, message", [
    ("rate_hz: -5", "options: rate_hz must be a positive number, got -5"),
    ("rate_hz: 0", "options: rate_hz must be a positive number, got 0"),
    ("rate_hz: .nan", "options: rate_hz must be a positive number, got nan"),
    ("rate_hz: 10 Hz", "options: rate_hz must be a positive number, got '10 Hz' (read as text)"),
    ("interpolation: bogus", "options: interpolation 'bogus' is not one of auto, linear"),
    ("interpolation: {speed_mps: cubic}", "options: interpolation.speed_mps 'cubic' is not one of"),
    ("max_gap_s: -1", "options: max_gap_s must be a positive number, got -1"),
    ("skip_rows: -3", "options: skip_rows must be an integer >= 0, got -3"),
])
def test_bad_map_options_name_the_map(drive, option, message):
    cyc, log, cmap = drive
    cmap.write_text(MAP + f"options:\n  {option}\n")
    one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "map.yaml", message)


def test_numeric_text_options_are_numbers(drive):
    cyc, log, cmap = drive
    cmap.write_text(MAP + "options:\n  rate_hz: 2e1\n")       # YAML 1.1 reads 2e1 (no dot) as text
    assert v.load_channel_map(cmap).options["rate_hz"] == 20.0
    df = v.load_measured(log, cmap)
    assert df.attrs["source"]["sample_rate_hz"] == 20.0
    cmap.write_text(MAP + "options:\n  rate_hz: 1e9\n")       # accepted, but the grid would not fit
    one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "log.csv", "rate_hz 1e+09",
              "choose a lower rate_hz")


# ----------------------------------------------------------------- 6. silently ignored input
def test_a_dbc_in_the_map_of_a_csv_log(drive):
    cyc, log, cmap = drive
    cmap.write_text("dbc: vehicle.dbc\n" + MAP)
    one_error(validate("--data", log, "--map", cmap, "--cycle", cyc), "map.yaml", "applies only to CAN logs",
              "log.csv")
    with pytest.raises(InputError, match="dbc applies only to CAN logs"):
        v.load_measured(log, dbc="vehicle.dbc")


# --------------------------------------------------------- 7. log options without --data
@pytest.mark.parametrize("args, option", [
    (["--offset", "0"], "--offset"), (["--soc0", "0"], "--soc0"), (["--offset", "5"], "--offset"),
    (["--soc0", "0.5"], "--soc0"), (["--signals", ""], "--signals"),
])
def test_log_options_without_data_are_refused(args, option):
    one_error(validate(*args), f"{option}: only with a measured log")
