"""Measured-data import: CSV, CAN logs (+ DBC), MDF 3/4 and NMEA GPS into one time-series form.

The result of :func:`load_measured` is a pandas DataFrame with a float ``time_s`` column (seconds)
and unit-suffixed signal columns named like the simulator's time series (``speed_mps``,
``battery_current_a``, ``soc``, ``motor_torque_nm``, ...), converted to those units. Its
``attrs["source"]`` is a plain dict describing where the data came from (see
:class:`MeasuredSource`).
"""
from __future__ import annotations

import csv
import difflib
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..errors import InputError
from . import convert as cv
from ._progress import progress_bar
from .can import CAN_SUFFIXES, decode_signal, find_signal, load_dbc, read_frames
from .channel_map import FORMATS, ChannelMap, ChannelSpec, check_options, load_channel_map
from .resample import assemble, sample_rate

MDF_SUFFIXES = {".mf4", ".mdf", ".mf3", ".dat", ".mdf4", ".mdf3"}
CSV_SUFFIXES = {".csv", ".tsv", ".txt"}
NMEA_SUFFIXES = {".nmea", ".gps"}
EPOCH_LIKE_S = 1.0e6   # a first time above this (11.6 days) is taken as an absolute clock
ABSURD = 1.0e12        # |value| above this in a mapped channel (raw or converted) is taken as a corrupt cell


@dataclass
class MeasuredSource:
    """Description of an imported log, stored as a dict in ``df.attrs["source"]``.

    file: the data file; format: csv | can-asc | can-blf | can-candump | mdf3 | mdf4 | nmea;
    channel_map: the map file (None if a dict or no map was given); dbc: DBC files (CAN);
    channels: {column: {signal, unit (the logger's), scale, offset, native_rate_hz, n_samples,
    message (CAN), group (MDF)}}; sample_rate_hz: rate of the output grid (None if the log's own,
    possibly non-uniform, time base was kept); native_rate_hz: median rate of the log's time base;
    n_samples, duration_s; time_origin_s: the value subtracted from the log's clock to get
    time_s (0 if none); start_time: absolute start (ISO 8601) when the log states it;
    frames: CAN frames read; warnings: notes such as assumed units or dropped duplicate times.
    """
    file: str
    format: str
    channel_map: str | None = None
    dbc: list[str] = field(default_factory=list)
    channels: dict[str, dict] = field(default_factory=dict)
    sample_rate_hz: float | None = None
    native_rate_hz: float | None = None
    n_samples: int = 0
    duration_s: float = 0.0
    time_origin_s: float = 0.0
    start_time: str | None = None
    frames: int | None = None
    warnings: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return asdict(self)


def source_of(df: pd.DataFrame) -> MeasuredSource | None:
    """The MeasuredSource of a frame returned by load_measured (None if it has none)."""
    d = df.attrs.get("source")
    return MeasuredSource(**d) if isinstance(d, dict) else None


# --------------------------------------------------------------------------------------- helpers
def detect_format(path: Path) -> str:
    """csv | can | mdf | nmea from the file's extension, else from its first bytes."""
    suf = path.suffix.lower()
    if suf in CAN_SUFFIXES:
        return "can"
    if suf in MDF_SUFFIXES:
        return "mdf"
    if suf in NMEA_SUFFIXES:
        return "nmea"
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror})") from None
    if head.startswith(b"MDF "):
        return "mdf"
    if head.startswith(b"LOGG"):
        return "can"
    text = head.decode("latin-1").lstrip()
    if text.startswith("$") and len(text) > 6 and text[3:6] in ("RMC", "VTG", "GGA", "GSA", "GSV", "GLL"):
        return "nmea"
    if text.startswith("date ") or text.lower().startswith("base hex"):
        return "can"
    return "csv"


def _can_kind(path: Path) -> str:
    kind = CAN_SUFFIXES.get(path.suffix.lower())
    if kind:
        return kind
    with open(path, "rb") as f:
        head = f.read(64)
    if head.startswith(b"LOGG"):
        return "blf"
    if head.lstrip().startswith(b"("):
        return "candump"
    return "asc"


def _resolve_unit(spec: ChannelSpec, declared: str | None, where: str, warnings: list) -> str:
    """The logger's unit of a channel: the map's, else the log's declared one, else the column's."""
    unit = spec.unit if spec.unit is not None else declared
    dim, tgt = cv.target_unit(spec.name)
    if unit is None and dim == "dimensionless":
        return ""
    if unit is None or (spec.unit is None and str(unit).strip() == "" and dim != "dimensionless"):
        warnings.append(f"{spec.name}: no unit given or declared for '{spec.signal}'; assumed {tgt or '1'}")
        return tgt
    if spec.unit is None and not cv.known_unit(dim, unit):
        raise InputError(f"{where}: channel {spec.name}: the log's unit '{unit}' of '{spec.signal}' is not a "
                         f"{dim} unit phevsim knows; set 'unit:' (and scale/offset) in the channel map")
    return unit


def _physical(spec: ChannelSpec, raw: np.ndarray, unit: str, where: str) -> np.ndarray:
    v = np.asarray(raw, float)
    with np.errstate(over="ignore", invalid="ignore"):   # an overflow is reported by _check_values
        if spec.scale != 1.0 or spec.offset != 0.0:
            v = v * spec.scale + spec.offset
        try:
            return cv.convert(v, unit, spec.name)
        except InputError as e:
            raise InputError(f"{where}: channel {spec.name}: {e}") from None


def _check_values(path, spec: ChannelSpec, raw, value, t, lines=None, what="signal"):
    """Raise on the first sample of a mapped channel that is infinite or absurd (|x| > ABSURD) in the
    log or after scale, offset and unit conversion, naming the line (CSV) or the time. NaN (empty)
    cells are gaps and pass."""
    raw = np.asarray(raw, float)
    value = np.asarray(value, float)
    with np.errstate(invalid="ignore"):
        bad = ~np.isnan(raw) & ~((np.abs(raw) <= ABSURD) & (np.abs(value) <= ABSURD))
    if not bad.any():
        return
    i = int(np.argmax(bad))
    at = f"line {lines[i]} (time {t[i]:g} s)" if lines is not None else f"time {t[i]:g} s"
    x, y = float(raw[i]), float(value[i])
    if not np.isfinite(x):
        why = f"{x:g} is not a finite number"
    elif abs(x) > ABSURD:
        why = f"{x:g} is out of range (|value| > {ABSURD:g})"
    else:
        why = f"{x:g} gives {y:g} after scale, offset and unit conversion (|value| > {ABSURD:g})"
    raise InputError(f"{path}: {at}, {what} '{spec.signal}' (channel {spec.name}): {why}")


def _not_utf8(path: Path) -> str:
    """The error for a text log that is not UTF-8: the first line that does not decode."""
    with open(path, "rb") as f:
        for ln, line in enumerate(f, 1):
            try:
                line.decode("utf-8")
            except UnicodeDecodeError as e:
                return f"{path}: line {ln}: byte 0x{line[e.start]:02x} is not UTF-8 text (save the file as UTF-8)"
    return f"{path}: not UTF-8 text (save the file as UTF-8)"


def _suggest(name: str, choices) -> str:
    close = difflib.get_close_matches(name, list(choices), n=3, cutoff=0.5)
    return f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""


def _check_time(t: np.ndarray, where: str, first_line: int = 1, what="line") -> np.ndarray:
    """Indices to keep: raises on non-finite or decreasing time; drops repeated times (keeps the first)."""
    bad = ~np.isfinite(t)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{where}: {what} {i + first_line}: time is missing or not a number")
    d = np.diff(t)
    if (d < 0).any():
        i = int(np.argmax(d < 0)) + 1
        raise InputError(f"{where}: {what} {i + first_line}: time goes backwards ({t[i - 1]:g} -> {t[i]:g})")
    return np.concatenate([[True], d > 0]) if t.size else np.zeros(0, bool)


# ------------------------------------------------------------------------------------------- CSV
def _sniff_delimiter(line: str) -> str:
    counts = {d: line.count(d) for d in (",", ";", "\t", "|")}
    d = max(counts, key=counts.get)
    return d if counts[d] > 0 else ","


def _csv_header(path: Path, skip_rows: int, delimiter: str | None, units_row: bool):
    with open(path, "r", encoding="utf-8-sig", errors="replace", newline="") as f:
        for _ in range(skip_rows):
            f.readline()
        header = f.readline()
        units = f.readline() if units_row else None
        sample = f.read(65536)
    if not header.strip():
        raise InputError(f"{path}: no header line (line {skip_rows + 1} is empty)")
    if "\ufffd" in header or (units is not None and "\ufffd" in units):
        raise InputError(_not_utf8(path))
    delim = delimiter or _sniff_delimiter(header)
    names = next(csv.reader([header], delimiter=delim))
    names = [n.strip() for n in names]
    seen = set()
    for n in names:
        if n in seen:
            raise InputError(f"{path}: column '{n}' appears twice in the header")
        seen.add(n)
    unit_of = {}
    if units is not None:
        uu = next(csv.reader([units], delimiter=delim)) if units.strip() else []
        unit_of = {n: u.strip().strip("[]()") for n, u in zip(names, uu)}
    lines = sample.count("\n")
    row_bytes = (len(sample.encode()) / lines) if lines else max(len(header), 1)
    return names, unit_of, delim, row_bytes


def _bad_value(path, col, delim, skip, units_row, decimal):
    """Locate the first non-numeric cell of a column (for the error message)."""
    first = skip + 2 + (1 if units_row else 0)
    for k, chunk in enumerate(pd.read_csv(path, sep=delim, usecols=[col], dtype=str, skiprows=_skiplist(skip, units_row),
                                          chunksize=200_000, keep_default_na=False, encoding="utf-8-sig")):
        s = chunk[col].str.strip()
        if decimal != ".":
            s = s.str.replace(decimal, ".", regex=False)
        num = pd.to_numeric(s, errors="coerce")
        bad = num.isna() & ~s.isin(["", "NaN", "nan", "NA", "null", "None"])
        if bad.any():
            i = int(np.argmax(bad.to_numpy()))
            return f"{path}: line {k * 200_000 + i + first}, column '{col}': '{s.iloc[i]}' is not a number"
    return f"{path}: column '{col}' has a value that is not a number"


def _skiplist(skip: int, units_row: bool):
    rows = list(range(skip))
    if units_row:
        rows.append(skip + 1)
    return rows or None


def _block_size(row_bytes: float, chunk_rows: int) -> int:
    """Bytes per CSV block: small enough for pyarrow to parse blocks in parallel (<= 4 MiB)."""
    return int(min(max(row_bytes * chunk_rows, 1 << 16), 1 << 22))


def _read_csv_columns(path: Path, names, wanted: list[str], delim: str, skip: int, units_row: bool,
                      decimal: str, time_col: str, time_is_text: bool, chunk_rows: int, row_bytes: float,
                      progress) -> dict[str, np.ndarray]:
    import pyarrow as pa
    import pyarrow.csv as pc

    total = max(path.stat().st_size, 1)
    parts: dict[str, list] = {c: [] for c in wanted}
    nulls = ["", "NaN", "nan", "NA", "N/A", "null", "NULL", "None", "-nan", "inf?"]
    with progress_bar(f"reading {path.name}", total, progress) as bar:
        if decimal == "." and len(delim) == 1:
            types = {c: (pa.string() if (c == time_col and time_is_text) else pa.float64()) for c in wanted}
            ro = pc.ReadOptions(skip_rows=skip, skip_rows_after_names=1 if units_row else 0,
                                block_size=_block_size(row_bytes, chunk_rows), encoding="utf8")
            po = pc.ParseOptions(delimiter=delim)
            co = pc.ConvertOptions(include_columns=wanted, column_types=types, null_values=nulls,
                                   strings_can_be_null=True, quoted_strings_can_be_null=True)
            done = 0
            try:
                reader = pc.open_csv(str(path), read_options=ro, parse_options=po, convert_options=co)
                for batch in reader:
                    for c in wanted:
                        col = batch.column(c)
                        if c == time_col and time_is_text:
                            parts[c].append(np.asarray(col.to_pylist(), dtype=object))
                        else:
                            parts[c].append(col.to_numpy(zero_copy_only=False))
                    done += batch.num_rows
                    bar.update(completed=min(done * row_bytes, total))
            except pa.ArrowInvalid as e:
                import re
                msg = str(e)
                m = re.search(r"CSV column #(\d+)", msg)
                if m and "conversion error" in msg and int(m.group(1)) < len(names):
                    raise InputError(_bad_value(path, names[int(m.group(1))], delim, skip, units_row,
                                                decimal)) from None
                m = re.search(r"Expected (\d+) columns, got (\d+)", msg)
                if m:
                    raise InputError(f"{path}: a row has {m.group(2)} fields, the header has {m.group(1)} "
                                     f"(row '{msg.rsplit(':', 1)[-1].strip()[:60]}')") from None
                raise InputError(f"{path}: cannot read as CSV ({msg.splitlines()[0]})") from None
        else:
            dtypes = {c: (str if (c == time_col and time_is_text) else float) for c in wanted}
            try:
                for chunk in pd.read_csv(path, sep=delim, usecols=wanted, skiprows=_skiplist(skip, units_row),
                                         decimal=decimal, chunksize=chunk_rows, encoding="utf-8-sig",
                                         dtype=dtypes, na_values=nulls, engine="c" if len(delim) == 1 else "python"):
                    for c in wanted:
                        parts[c].append(chunk[c].to_numpy())
                    bar.advance(len(chunk) * row_bytes)
            except ValueError as e:
                for c in wanted:
                    if c != time_col or not time_is_text:
                        msg = _bad_value(path, c, delim, skip, units_row, decimal)
                        if "is not a number" in msg and "line" in msg:
                            raise InputError(msg) from None
                raise InputError(f"{path}: cannot read as CSV ({str(e).splitlines()[0]})") from None
        bar.update(completed=total)
    out = {}
    for c in wanted:
        out[c] = np.concatenate(parts[c]) if parts[c] else np.empty(0)
    return out


def _time_from_text(values: np.ndarray, where: str, first_line: int) -> tuple[np.ndarray, str]:
    s = pd.Series(values)
    t = pd.to_datetime(s, errors="coerce", format="mixed", utc=True)
    if t.isna().any():
        i = int(np.argmax(t.isna().to_numpy()))
        raise InputError(f"{where}: line {i + first_line}: time '{values[i]}' is neither a number nor a date/time")
    secs = (t - t.iloc[0]).dt.total_seconds().to_numpy(float)
    return secs, t.iloc[0].isoformat()


def _load_csv(path: Path, cmap: ChannelMap | None, o: dict, src: MeasuredSource):
    skip = int(o.get("skip_rows") or 0)
    units_row = bool(o.get("units_row"))
    decimal = o.get("decimal") or "."
    names, unit_row, delim, row_bytes = _csv_header(path, skip, o.get("delimiter"), units_row)
    first_line = skip + 2 + (1 if units_row else 0)
    tcol = o.get("time_column") or (cmap.time_column if cmap else None)
    if tcol is None:
        for cand in names:
            if cand.lower() in ("time_s", "time", "t", "timestamp", "time [s]", "time (s)", "time_ms", "time [ms]"):
                tcol = cand
                break
        if tcol is None:
            for cand in names:
                if cand.lower().startswith("time"):
                    tcol = cand
                    break
    if tcol is None or tcol not in names:
        what = f"no time column '{tcol}'" if tcol else "no time column"
        raise InputError(f"{path}: {what}; name it time_s or set 'time: {{column: ...}}' in the channel map"
                         + (_suggest(tcol, names) if tcol else ""))
    tunit = o.get("time_unit") or (cmap.time_unit if cmap else None) or cv.unit_from_header(tcol) \
        or unit_row.get(tcol) or ("ms" if tcol.lower().endswith("_ms") else "s")
    time_is_text = str(tunit).lower() in ("datetime", "date", "iso", "iso8601", "timestamp")
    if not time_is_text:
        try:
            tf, _ = cv.conversion(tunit, "time_s")
        except InputError:
            raise InputError(f"{path}: time unit '{tunit}' is not one of s, ms, us, ns, min, h, datetime") from None
    if cmap is not None:
        specs = list(cmap.channels.values())
        for s in specs:
            if s.signal not in names:
                raise InputError(f"{path}: no column '{s.signal}' for channel {s.name}" + _suggest(s.signal, names))
    else:
        specs = [ChannelSpec(name=n, signal=n, unit="") for n in names if n != tcol]
    wanted = [tcol] + [s.signal for s in specs if s.signal != tcol]
    wanted = list(dict.fromkeys(wanted))
    try:
        if cmap is None:
            # keep numeric columns only: peek at the first rows to find them
            peek = pd.read_csv(path, sep=delim, skiprows=_skiplist(skip, units_row), nrows=200,
                               encoding="utf-8-sig", dtype=str, keep_default_na=False)
            numeric = set()
            for c in peek.columns:
                col = peek[c].str.strip()
                if decimal != ".":
                    col = col.str.replace(decimal, ".", regex=False)
                if pd.to_numeric(col, errors="coerce").notna().any():
                    numeric.add(c)
            dropped = [s.signal for s in specs if s.signal not in numeric]
            if dropped:
                src.warnings.append(f"non-numeric columns not imported: {', '.join(dropped[:10])}")
            specs = [s for s in specs if s.signal in numeric]
            wanted = [tcol] + [s.signal for s in specs]
        data = _read_csv_columns(path, names, wanted, delim, skip, units_row, decimal, tcol, time_is_text,
                                 int(o.get("chunk_rows") or 500_000), row_bytes, o.get("progress"))
    except UnicodeDecodeError:
        raise InputError(_not_utf8(path)) from None
    if data[tcol].size == 0:
        raise InputError(f"{path}: no data rows after the header")
    if time_is_text:
        t, src.start_time = _time_from_text(data[tcol], str(path), first_line)
    else:
        t = data[tcol].astype(float) * tf
    keep = _check_time(t, str(path), first_line)
    if not keep.all():
        src.warnings.append(f"{int((~keep).sum())} rows with a repeated time dropped")
    t = t[keep]
    lines = np.flatnonzero(keep) + first_line
    cols = {}
    for s in specs:
        raw = data[s.signal][keep].astype(float)
        if cmap is None:
            cols[s.name] = raw
            src.channels[s.name] = {"signal": s.signal, "unit": cv.unit_from_header(s.signal) or unit_row.get(s.signal),
                                    "scale": 1.0, "offset": 0.0}
            continue
        declared = cv.unit_from_header(s.signal) or unit_row.get(s.signal)
        unit = _resolve_unit(s, declared, str(path), src.warnings)
        cols[s.name] = _physical(s, raw, unit, str(path))
        _check_values(path, s, raw, cols[s.name], t, lines, "column")
        src.channels[s.name] = {"signal": s.signal, "unit": unit, "scale": s.scale, "offset": s.offset}
    series = {n: (t, v) for n, v in cols.items()}
    return series, t


# ------------------------------------------------------------------------------------------- CAN
def _load_can(path: Path, cmap: ChannelMap | None, o: dict, src: MeasuredSource):
    kind = _can_kind(path)
    src.format = f"can-{kind}"
    dbc = o.get("dbc")
    dbc_paths = ([dbc] if isinstance(dbc, (str, Path)) else list(dbc)) if dbc else (cmap.dbc if cmap else [])
    if not dbc_paths:
        where = f"add 'dbc: FILE.dbc' to the channel map {cmap.path}" if cmap and cmap.path else \
            "give dbc= or 'dbc:' in the channel map"
        raise InputError(f"{path}: a CAN log needs a DBC file to decode its signals; {where}")
    db = load_dbc(dbc_paths)
    src.dbc = [str(p) for p in dbc_paths]
    where = str(cmap.path) if cmap and cmap.path else str(path)
    if cmap is not None:
        refs = {s.name: (s, find_signal(db, s.signal, f"{where}: channel {s.name}")) for s in cmap.channels.values()}
    else:
        counts: dict[str, int] = {}
        for m in db.messages:
            for sg in m.signals:
                counts[sg.name] = counts.get(sg.name, 0) + 1
        refs = {}
        for m in db.messages:
            for sg in m.signals:
                col = sg.name if counts[sg.name] == 1 else f"{m.name}.{sg.name}"
                refs[col] = (ChannelSpec(name=col, signal=f"{m.name}.{sg.name}", unit=""),
                             find_signal(db, f"{m.name}.{sg.name}", where))
    wanted = {r.key for _, r in refs.values()}
    frames, t_first, n = read_frames(path, kind, wanted, o.get("can_channel"), o.get("progress"))
    src.frames = n
    if n == 0:
        raise InputError(f"{path}: no CAN frames in the log")
    zero = o.get("zero_time")
    origin = float(t_first) if (zero is None or zero) else 0.0
    src.time_origin_s = origin
    if origin > EPOCH_LIKE_S:
        import datetime as _dt
        src.start_time = _dt.datetime.fromtimestamp(origin, _dt.timezone.utc).isoformat()
    series = {}
    for col, (spec, ref) in refs.items():
        fr = frames.get(ref.key)
        if fr is None:
            if cmap is None:
                continue
            raise InputError(f"{path}: channel {col}: no frames of message {ref.message.name} "
                             f"(id 0x{ref.message.frame_id:X}) for signal {ref.signal.name}")
        t, raw = decode_signal(ref, fr)
        if t.size == 0:
            if cmap is None:
                continue
            raise InputError(f"{path}: channel {col}: signal {ref.signal.name} is in no frame "
                             f"(multiplexer never selects it, or the frames are too short)")
        t = t - origin
        order = np.argsort(t, kind="stable")
        if np.any(np.diff(order) < 0):
            t, raw = t[order], raw[order]
        keep = np.concatenate([[True], np.diff(t) > 0])
        t, raw = t[keep], raw[keep]
        info = {"signal": f"{ref.message.name}.{ref.signal.name}", "message": ref.message.name,
                "frame_id": f"0x{ref.message.frame_id:X}", "scale": spec.scale, "offset": spec.offset}
        if cmap is None:
            series[col] = (t, raw)
            info["unit"] = ref.signal.unit
        else:
            unit = _resolve_unit(spec, ref.signal.unit, f"{where}", src.warnings)
            series[col] = (t, _physical(spec, raw, unit, where))
            _check_values(path, spec, raw, series[col][1], t)
            info["unit"] = unit
        src.channels[col] = info
    if not series:
        raise InputError(f"{path}: none of the DBC's messages is in the log")
    return series, None


# ------------------------------------------------------------------------------------------- MDF
def _quiet_mdf_teardown():
    """asammdf's MDF3/MDF4 objects that failed half-way through opening a corrupt file raise in their
    ``__del__`` (a missing ``_file``), which Python prints as an 'Exception ignored' traceback after the
    one-line error. Such teardown errors of asammdf's own objects are dropped (every other unraisable
    exception still reaches the previous hook)."""
    prev = sys.unraisablehook
    if getattr(prev, "_phevsim_quiet_mdf", False):
        return

    def hook(u):
        obj = getattr(u, "object", None)
        if str(getattr(obj, "__module__", "") or "").startswith("asammdf"):
            return
        prev(u)
    hook._phevsim_quiet_mdf = True
    sys.unraisablehook = hook


def _load_mdf(path: Path, cmap: ChannelMap | None, o: dict, src: MeasuredSource):
    try:
        from asammdf import MDF
    except ImportError:  # pragma: no cover
        raise InputError("reading MDF files needs asammdf (pip install asammdf)") from None
    _quiet_mdf_teardown()
    try:
        mdf = MDF(str(path))
    except Exception as e:
        raise InputError(f"{path}: not a readable MDF file ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    try:
        ver = str(mdf.version)
        src.format = "mdf4" if ver.startswith("4") else "mdf3"
        try:
            st = mdf.header.start_time
            src.start_time = st.isoformat() if st is not None else None
        except Exception:
            pass
        masters = set()
        for gi, grp in enumerate(mdf.groups):
            for ci, ch in enumerate(grp.channels):
                if getattr(ch, "channel_type", None) in (2, 3) or ci == mdf.masters_db.get(gi):
                    masters.add((gi, ci))
        db = mdf.channels_db
        where = str(cmap.path) if cmap and cmap.path else str(path)
        picks: list[tuple[ChannelSpec, int, int]] = []
        if cmap is not None:
            for s in cmap.channels.values():
                occ = [(g, i) for g, i in db.get(s.signal, ()) if (g, i) not in masters]
                if not occ:
                    raise InputError(f"{path}: no channel '{s.signal}' for {s.name}" +
                                     _suggest(s.signal, [k for k in db if not k.startswith("$")]))
                if s.group is not None:
                    occ = [(g, i) for g, i in occ if g == s.group]
                    if not occ:
                        raise InputError(f"{where}: channel {s.name}: '{s.signal}' is not in group {s.group}")
                if len({g for g, _ in occ}) > 1:
                    raise InputError(f"{where}: channel {s.name}: '{s.signal}' is in groups "
                                     f"{', '.join(str(g) for g, _ in occ)}; set 'group:' in the channel map")
                picks.append((s, occ[0][0], occ[0][1]))
        else:
            names: dict[str, int] = {}
            for name, occ in db.items():
                for g, i in occ:
                    if (g, i) not in masters:
                        names[name] = names.get(name, 0) + 1
            for name, occ in db.items():
                for g, i in occ:
                    if (g, i) in masters:
                        continue
                    col = name if names[name] == 1 else f"{name}_g{g}"
                    picks.append((ChannelSpec(name=col, signal=name, unit="", group=g), g, i))
        by_group: dict[int, list] = {}
        for s, g, i in picks:
            by_group.setdefault(g, []).append((s, i))
        total = sum(int(mdf.groups[g].channel_group.cycles_nr) for g in by_group) or 1
        chunk = int(o.get("chunk_rows") or 500_000)
        series = {}
        with progress_bar(f"reading {path.name}", total, o.get("progress")) as bar:
            for g, items in by_group.items():
                n = int(mdf.groups[g].channel_group.cycles_nr)
                sel = [(s.signal, g, i) for s, i in items]
                tparts, vparts = [], [[] for _ in items]
                units = [None] * len(items)
                for off in range(0, max(n, 1), chunk):
                    try:
                        sigs = mdf.select(sel, record_offset=off, record_count=min(chunk, n - off) if n else None,
                                          ignore_value2text_conversions=True, copy_master=False)
                    except Exception as e:
                        raise InputError(f"{path}: cannot read group {g} ({str(e).splitlines()[0]})") from None
                    tparts.append(np.asarray(sigs[0].timestamps, float))
                    for k, sg in enumerate(sigs):
                        samples = sg.samples
                        if samples.dtype.kind not in "biuf":
                            raise InputError(f"{path}: channel '{items[k][0].signal}' is not numeric "
                                             f"({samples.dtype})")
                        vparts[k].append(samples.astype(float))
                        units[k] = sg.unit
                    bar.advance(len(tparts[-1]))
                t = np.concatenate(tparts) if tparts else np.empty(0)
                keep = _check_time(t, f"{path} group {g}", 0, "sample")
                t = t[keep]
                for k, (s, i) in enumerate(items):
                    raw = np.concatenate(vparts[k])[keep]
                    info = {"signal": s.signal, "group": g, "scale": s.scale, "offset": s.offset}
                    if cmap is None:
                        series[s.name] = (t, raw)
                        info["unit"] = units[k]
                    else:
                        unit = _resolve_unit(s, units[k], where, src.warnings)
                        series[s.name] = (t, _physical(s, raw, unit, where))
                        _check_values(path, s, raw, series[s.name][1], t, what="channel")
                        info["unit"] = unit
                    src.channels[s.name] = info
    finally:
        mdf.close()
    if not series:
        raise InputError(f"{path}: no data channels in the MDF file")
    return series, None


# ------------------------------------------------------------------------------------------ NMEA
NMEA_SIGNALS = {"RMC.speed": "kn", "RMC.course": "deg", "RMC.lat": "deg", "RMC.lon": "deg",
                "VTG.speed_kmh": "km/h", "VTG.speed_knots": "kn", "GGA.altitude": "m"}


def _nmea_checksum_ok(line: str) -> bool:
    if "*" not in line:
        return True
    body, _, cs = line[1:].partition("*")
    x = 0
    for ch in body:
        x ^= ord(ch)
    try:
        return x == int(cs[:2], 16)
    except ValueError:
        return False


def _deg(v: str, hemi: str) -> float:
    if not v:
        return np.nan
    d = float(v)
    deg = int(d // 100)
    val = deg + (d - deg * 100) / 60.0
    return -val if hemi in ("S", "W") else val


def _load_nmea(path: Path, cmap: ChannelMap | None, o: dict, src: MeasuredSource):
    import datetime as _dt

    vals: dict[str, list] = {k: [] for k in NMEA_SIGNALS}
    times: dict[str, list] = {k: [] for k in NMEA_SIGNALS}
    bad_cs = 0
    last_t = None          # time_s of the last timed sentence (VTG has no time of its own)
    tc_first = None        # continuous time of day of the first fix
    prev_tod = None
    day_off = 0.0          # +86400 at each midnight roll-over
    total = max(path.stat().st_size, 1)
    with progress_bar(f"reading {path.name}", total, o.get("progress")) as bar, \
            open(path, "r", encoding="ascii", errors="replace") as f:
        done = 0
        for ln, line in enumerate(f, 1):
            done += len(line)
            line = line.strip()
            if (ln & 0xFFF) == 0:
                bar.update(completed=min(done, total))
            if not line.startswith("$") or len(line) < 7:
                continue
            if not _nmea_checksum_ok(line):
                bad_cs += 1
                continue
            body = line[1:].split("*")[0].split(",")
            typ = body[0][2:]
            try:
                if typ in ("RMC", "GGA"):
                    hms = body[1]
                    if not hms:
                        continue
                    tod = int(hms[0:2]) * 3600 + int(hms[2:4]) * 60 + float(hms[4:])
                    if prev_tod is not None and tod + 43200.0 < prev_tod:
                        day_off += 86400.0
                    prev_tod = tod
                    tc = tod + day_off
                    if tc_first is None:
                        tc_first = tc
                    tt = tc - tc_first
                    last_t = tt
                    if typ == "RMC":
                        if src.start_time is None and len(body) > 9 and len(body[9]) == 6:
                            d = _dt.datetime.strptime(body[9], "%d%m%y").replace(tzinfo=_dt.timezone.utc)
                            start = d.timestamp() + tod - tt
                            src.start_time = _dt.datetime.fromtimestamp(start, _dt.timezone.utc).isoformat()
                        ok = body[2] == "A"
                        for key, v in (("RMC.speed", body[7]), ("RMC.course", body[8])):
                            times[key].append(tt)
                            vals[key].append(float(v) if (v and ok) else np.nan)
                        times["RMC.lat"].append(tt)
                        vals["RMC.lat"].append(_deg(body[3], body[4]) if ok else np.nan)
                        times["RMC.lon"].append(tt)
                        vals["RMC.lon"].append(_deg(body[5], body[6]) if ok else np.nan)
                    else:
                        times["GGA.altitude"].append(tt)
                        vals["GGA.altitude"].append(float(body[9]) if body[9] and body[6] != "0" else np.nan)
                elif typ == "VTG" and last_t is not None:
                    times["VTG.speed_knots"].append(last_t)
                    vals["VTG.speed_knots"].append(float(body[5]) if len(body) > 5 and body[5] else np.nan)
                    times["VTG.speed_kmh"].append(last_t)
                    vals["VTG.speed_kmh"].append(float(body[7]) if len(body) > 7 and body[7] else np.nan)
            except (ValueError, IndexError):
                raise InputError(f"{path}: line {ln}: malformed {typ} sentence") from None
        bar.update(completed=total)
    if bad_cs:
        src.warnings.append(f"{bad_cs} NMEA sentences with a bad checksum skipped")
    if cmap is None:
        cmap = ChannelMap(channels={"speed_mps": ChannelSpec("speed_mps", "RMC.speed")})
    series = {}
    for s in cmap.channels.values():
        if s.signal not in NMEA_SIGNALS:
            raise InputError(f"{path}: channel {s.name}: '{s.signal}' is not an NMEA signal "
                             f"(one of {', '.join(NMEA_SIGNALS)})")
        t = np.asarray(times[s.signal], float)
        if t.size == 0:
            raise InputError(f"{path}: channel {s.name}: no {s.signal.split('.')[0]} sentences in the file")
        v = np.asarray(vals[s.signal], float)
        keep = np.concatenate([[True], np.diff(t) > 0])
        if (np.diff(t) < 0).any():
            raise InputError(f"{path}: GPS time goes backwards")
        unit = s.unit or NMEA_SIGNALS[s.signal]
        if unit == "deg":
            with np.errstate(over="ignore", invalid="ignore"):
                series[s.name] = (t[keep], v[keep] * s.scale + s.offset)
        else:
            series[s.name] = (t[keep], _physical(s, v[keep], unit, str(path)))
        _check_values(path, s, v[keep], series[s.name][1], t[keep])
        src.channels[s.name] = {"signal": s.signal, "unit": unit, "scale": s.scale, "offset": s.offset}
    return series, None


# ------------------------------------------------------------------------------------------ main
_LOADERS = {"csv": _load_csv, "can": _load_can, "mdf": _load_mdf, "nmea": _load_nmea}


def load_measured(path, channel_map=None, *, format: str | None = None, dbc=None, rate_hz: float | None = None,
                  interpolation="auto", time_column: str | None = None, time_unit: str | None = None,
                  delimiter: str | None = None, decimal: str | None = None, skip_rows: int | None = None,
                  units_row: bool | None = None, can_channel=None, zero_time: bool | None = None,
                  max_gap_s: float | None = None, chunk_rows: int | None = None, progress=None) -> pd.DataFrame:
    """Import a measured log into phevsim's time-series form.

    Args:
        path: the data file. Format from ``format`` or the channel map, else from the extension
            (.csv/.tsv/.txt: CSV; .asc/.blf/.log: CAN; .mf4/.mdf/.mf3/.dat: MDF; .nmea/.gps: NMEA),
            else from the file's first bytes.
        channel_map: a channel-map YAML path, a dict of the same form, or a ChannelMap (see
            docs/validation.md). It says which log signal is which phevsim column, in which unit,
            with optional scale/offset. Without a map: CSV and MDF keep every numeric column under
            its own name, CAN decodes every DBC signal (named SIGNAL, or MESSAGE.SIGNAL when not
            unique), NMEA gives ``speed_mps`` from the RMC speed; values are then not converted.
        format: "csv" | "can" | "mdf" | "nmea" (overrides the map's and the extension).
        dbc: DBC file or list of files for a CAN log (overrides the map's ``dbc``).
        rate_hz: resample onto the uniform grid k / rate_hz. Default: CSV and single-group MDF
            keep their own time base; CAN, NMEA and multi-rate MDF go onto the grid at the native
            rate of the fastest mapped signal (median step, 3 significant figures).
        interpolation: "auto" (hold gear/mode/key-like state columns, linear for the rest),
            "linear", "previous" (zero-order hold), "nearest", "mean" (bin average), or a dict
            {column: method}. Used whenever signals are put on a grid.
        time_column, time_unit: CSV time column and its unit (s, ms, us, ns, min, h or "datetime"
            for ISO date-time text); default the map's ``time:``, else a column named time_s /
            time / t / timestamp / time*, in the unit of its header (``Time [ms]``), else seconds.
        delimiter, decimal, skip_rows, units_row: CSV dialect: field separator (default sniffed
            from the header among , ; tab |), decimal mark (default "."), lines before the header,
            and whether the line after the header holds the units.
        can_channel: keep only frames of this CAN channel (as python-can reports it).
        zero_time: subtract the first time stamp so that time_s starts at 0. Default: yes for CAN
            logs and for any log whose first time exceeds 1e6 s (an absolute clock), else no.
            NMEA time is always seconds from the first fix.
        max_gap_s: when putting on a grid, points inside a gap between samples longer than this
            are NaN (default: interpolate across every gap).
        chunk_rows: records per chunk for MDF (default 500 000); for CSV it sizes the parse
            blocks (at most 4 MiB each, parsed in parallel by pyarrow).
        progress: show a rich progress bar on stderr: True, False, None (only on a terminal),
            or a rich Console to draw on.

    Returns:
        DataFrame with a float ``time_s`` column (seconds, increasing) and one float column per
        mapped channel, in the unit its name states, in the map's order. ``df.attrs["source"]``
        is :class:`MeasuredSource` as a dict (file, format, channels with their signal, unit,
        scale, offset and native rate, sample_rate_hz, n_samples, duration_s, start_time,
        time_origin_s, warnings).

    Raises:
        InputError: a missing or unreadable file, a bad map, an unknown signal or unit, a
            non-numeric cell or a time going backwards; the one-line message names the file and
            the field or row.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: measured data file not found")
    cmap = load_channel_map(channel_map) if channel_map is not None else None
    o: dict[str, Any] = dict(cmap.options) if cmap else {}
    given = {"format": format, "dbc": dbc, "rate_hz": rate_hz, "time_column": time_column, "time_unit": time_unit,
             "delimiter": delimiter, "decimal": decimal, "skip_rows": skip_rows, "units_row": units_row,
             "can_channel": can_channel, "zero_time": zero_time, "max_gap_s": max_gap_s, "chunk_rows": chunk_rows}
    o.update(check_options({k: v for k, v in given.items() if v is not None}, "load_measured: "))
    if interpolation != "auto" or "interpolation" not in o:
        o["interpolation"] = interpolation
    o["progress"] = progress
    fmt = (o.get("format") or (cmap.format if cmap else None) or detect_format(path)).lower()
    if fmt not in FORMATS:
        raise InputError(f"{path}: format '{fmt}' is not one of {', '.join(FORMATS)}")
    if fmt != "can" and (o.get("dbc") or (cmap is not None and cmap.dbc)):
        who = f"{cmap.path}: 'dbc:'" if dbc is None and cmap is not None and cmap.path else "dbc"
        raise InputError(f"{who} applies only to CAN logs; {path} is read as a {fmt.upper()} log "
                         "(remove the DBC, or set 'format: can' if the file is a CAN log)")
    src = MeasuredSource(file=str(path), format=fmt,
                         channel_map=str(cmap.path) if cmap is not None and cmap.path else None)
    series, _ = _LOADERS[fmt](path, cmap, o, src)
    if cmap is not None:
        series = {n: series[n] for n in cmap.channels if n in series}
        src.channels = {n: src.channels[n] for n in series}
    force = fmt in ("can", "nmea")
    try:
        df, grid_rate = assemble(series, o.get("rate_hz"), o["interpolation"], o.get("max_gap_s"), force_grid=force)
    except InputError as e:
        raise InputError(f"{path}: {e}") from None
    if df.shape[0] == 0:
        raise InputError(f"{path}: no samples in the log")
    t = df["time_s"].to_numpy()
    zero = o.get("zero_time")
    if fmt in ("csv", "mdf") and t.size and (zero or (zero is None and t[0] > EPOCH_LIKE_S)):
        origin = float(t[0])
        df["time_s"] = t - origin
        src.time_origin_s = origin
        if src.start_time is None and origin > EPOCH_LIKE_S:
            import datetime as _dt
            src.start_time = _dt.datetime.fromtimestamp(origin, _dt.timezone.utc).isoformat()
    for name, (tt, _) in series.items():
        r = sample_rate(tt)
        src.channels[name]["native_rate_hz"] = None if not np.isfinite(r) else r
        src.channels[name]["n_samples"] = int(len(tt))
    src.sample_rate_hz = grid_rate
    src.native_rate_hz = None if df.shape[0] < 2 else sample_rate(df["time_s"].to_numpy())
    src.n_samples = int(df.shape[0])
    src.duration_s = float(df["time_s"].iloc[-1] - df["time_s"].iloc[0]) if df.shape[0] else 0.0
    df.attrs["source"] = src.as_dict()
    return df
