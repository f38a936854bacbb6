"""Drive cycles: the shipped standard cycles, the E&EC segments and user CSV files.

A cycle is a time series of target speed with optional grade and, for the on-road event, key state
(0 off, 1 accessory, 2 run, 3 crank), shifter (1 Park, 3 Neutral, 4 Drive) and brake-hold columns. The kernel
interpolates speed and grade linearly and holds key/shifter from the last sample.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .components.controller import (KEY_ACC, KEY_CRANK, KEY_OFF, KEY_RUN, SHIFT_DRIVE, SHIFT_NEUTRAL,
                                     SHIFT_PARK)
from .errors import InputError, read_user_text
from .units import SPEED_UNITS

# the state columns' codes a cycle file may give: (allowed values, as the error message names them)
STATE_CODES = {
    "key": ((KEY_OFF, KEY_ACC, KEY_RUN, KEY_CRANK),
            f"{KEY_OFF} off, {KEY_ACC} accessory, {KEY_RUN} run, {KEY_CRANK} crank"),
    "shifter": ((SHIFT_PARK, SHIFT_NEUTRAL, SHIFT_DRIVE),
                f"{SHIFT_PARK} Park, {SHIFT_NEUTRAL} Neutral, {SHIFT_DRIVE} Drive (reverse is not modelled)"),
    "brake_hold": ((0, 1), "0, 1"),
}


@dataclass
class Cycle:
    name: str
    time_s: np.ndarray
    speed_mps: np.ndarray
    grade: np.ndarray | None = None        # rise/run
    key: np.ndarray | None = None
    shifter: np.ndarray | None = None
    brake_hold: np.ndarray | None = None
    segments: list = field(default_factory=list)  # (name, start_s, end_s)
    description: str = ""

    def __post_init__(self):
        n = len(self.time_s)
        self.time_s = np.asarray(self.time_s, float)
        self.speed_mps = np.asarray(self.speed_mps, float)
        if self.grade is None:
            self.grade = np.zeros(n)
        if self.key is None:
            self.key = np.full(n, KEY_RUN, dtype=np.int64)
        if self.shifter is None:
            self.shifter = np.full(n, SHIFT_DRIVE, dtype=np.int64)
        if self.brake_hold is None:
            self.brake_hold = np.zeros(n, dtype=np.int64)
        self.grade = np.asarray(self.grade, float)
        self.key = np.asarray(self.key, np.int64)
        self.shifter = np.asarray(self.shifter, np.int64)
        self.brake_hold = np.asarray(self.brake_hold, np.int64)

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        return float(np.trapezoid(self.speed_mps, self.time_s))

    @property
    def top_speed_mps(self) -> float:
        return float(self.speed_mps.max())

    def slice(self, start_s: float, end_s: float, name: str) -> "Cycle":
        """The part of the cycle between two sample times, restarted at t = 0."""
        m = (self.time_s >= start_s - 1e-9) & (self.time_s <= end_s + 1e-9)
        return Cycle(name, self.time_s[m] - self.time_s[m][0], self.speed_mps[m], self.grade[m], self.key[m],
                     self.shifter[m], self.brake_hold[m])


def concatenate(name: str, parts: list[Cycle], gap_s: float = 1.0, description: str = "") -> Cycle:
    """Join cycles end to end; each part starts ``gap_s`` after the previous one's last sample."""
    ts, vs, gs, ks, ss, bs, segs = [], [], [], [], [], [], []
    t0 = 0.0
    for p in parts:
        t = p.time_s - p.time_s[0] + t0
        ts.append(t)
        vs.append(p.speed_mps)
        gs.append(p.grade)
        ks.append(p.key)
        ss.append(p.shifter)
        bs.append(p.brake_hold)
        segs.append((p.name, float(t[0]), float(t[-1])))
        t0 = t[-1] + gap_s
    return Cycle(name, np.concatenate(ts), np.concatenate(vs), np.concatenate(gs), np.concatenate(ks),
                 np.concatenate(ss), np.concatenate(bs), segs, description)


def _read_table(text: str, label: str, speed_unit: str | None = None) -> Cycle:
    numbered = [(i + 1, r) for i, r in enumerate(csv.reader(io.StringIO(text))) if any(c.strip() for c in r)]
    lines = [n for n, _ in numbered]
    rows = [r for _, r in numbered]
    if not rows:
        raise InputError(f"{label}: the file is empty (expected a header row: time_s,speed_mps[,grade])")
    header = [h.strip().lower() for h in rows[0]]
    cols = {h: i for i, h in enumerate(header)}
    tcol = next((c for c in ("time_s", "time", "t_s", "t") if c in cols), None)
    if tcol is None:
        raise InputError(f"{label}: header {','.join(rows[0])!r} has no time column (time_s)")
    if speed_unit is not None and speed_unit not in SPEED_UNITS:
        raise InputError(f"--speed-unit {speed_unit!r}: unknown unit (use {', '.join(SPEED_UNITS)})")
    speeds = [h for h in header if h == "speed" or h in {f"speed_{u}" for u in SPEED_UNITS}]
    if len(speeds) > 1:
        raise InputError(f"{label}: header has {len(speeds)} speed columns ({', '.join(speeds)}): keep one")
    if not speeds:
        raise InputError(f"{label}: no speed column (speed_mps, speed_mph, speed_kmh)")
    scol = speeds[0]
    if scol == "speed":
        if speed_unit is None:
            raise InputError(f"{label}: column 'speed' has no unit: name it speed_mps, speed_mph or speed_kmh, "
                             f"or pass --speed-unit (run, audit)")
        scale = SPEED_UNITS[speed_unit]
    else:
        unit = scol[len("speed_"):]
        if speed_unit is not None and SPEED_UNITS[speed_unit] != SPEED_UNITS[unit]:
            raise InputError(f"{label}: --speed-unit {speed_unit} contradicts the column {scol}")
        scale = SPEED_UNITS[unit]
    grades = [h for h in header if h in ("grade", "grade_pct")]
    if len(grades) > 1:
        raise InputError(f"{label}: header has both grade and grade_pct: keep one")
    gcol, gscale = None, 1.0
    if grades:
        gcol = grades[0]
        gscale = 0.01 if gcol == "grade_pct" else 1.0
    extra = [c for c in ("key", "shifter", "brake_hold") if c in cols]
    if len(rows) < 3:
        raise InputError(f"{label}: needs at least two data rows")
    data = {c: [] for c in [tcol, scol] + ([gcol] if gcol else []) + extra}
    for lineno, r in zip(lines[1:], rows[1:]):
        for c in data:
            i = cols[c]
            if i >= len(r) or not r[i].strip():
                raise InputError(f"{label}: line {lineno}: {c} is missing")
            try:
                x = float(r[i])
            except ValueError:
                raise InputError(f"{label}: line {lineno}: {c} {r[i].strip()!r} is not a number") from None
            if not math.isfinite(x):
                raise InputError(f"{label}: line {lineno}: {c} is {r[i].strip()}, not a finite number")
            data[c].append(x)
    t = np.asarray(data[tcol])
    v = np.asarray(data[scol]) * scale
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if len(bad):
        k = bad[0]
        raise InputError(f"{label}: line {lines[k + 2]}: {tcol} {t[k + 1]:g} does not increase (previous {t[k]:g})")
    neg = np.nonzero(v < 0)[0]
    if len(neg):
        raise InputError(f"{label}: line {lines[neg[0] + 1]}: {scol} {data[scol][neg[0]]:g} is negative")
    if v.max() > 100.0:
        k = int(np.argmax(v))
        raise InputError(f"{label}: line {lines[k + 1]}: speed {v[k]:.1f} m/s is beyond any road vehicle (wrong unit?)")
    grade = np.asarray(data[gcol]) * gscale if gcol else None
    if grade is not None and np.any(np.abs(grade) > 0.5):
        k = int(np.argmax(np.abs(grade) > 0.5))
        given = f"grade_pct {grade[k] * 100:g}" if gcol == "grade_pct" else f"grade {grade[k]:g} (a fraction; name the column grade_pct for %)"
        raise InputError(f"{label}: line {lines[k + 1]}: {given} is steeper than 50 %")
    kw = {}
    for c in extra:
        x = np.asarray(data[c])
        ok = (x == np.round(x)) & np.isin(np.round(x), STATE_CODES[c][0])
        if not ok.all():
            k = int(np.argmin(ok))
            raise InputError(f"{label}: line {lines[k + 1]}: {c} {x[k]:g} is not one of {STATE_CODES[c][1]}")
        kw[c] = x.astype(np.int64)
    return Cycle(label, t - t[0], v, grade, **kw)


def read_csv(path: str | Path, speed_unit: str | None = None, name: str | None = None) -> Cycle:
    p = Path(path)
    text = read_user_text(p, f"cycle {path}")
    c = _read_table(text, str(p), speed_unit)
    c.name = name or p.stem
    return c


def _shipped(file: str, name: str) -> Cycle:
    text = resources.files("phevsim").joinpath("data", "cycles", file).read_text()
    c = _read_table(text, file)
    c.name = name
    return c


def _udds():
    return _shipped("udds.csv", "udds")


def _us06():
    return _shipped("us06.csv", "us06")


def _us06_city():
    u = _us06()
    return concatenate("us06_city", [u.slice(0, 130, "us06 0-130 s"), u.slice(495, 600, "us06 495-600 s")])


def _eec():
    to = _shipped("eec_to_track.csv", "to_track")
    ch = _shipped("eec_city_highway.csv", "city_highway")
    fr = _shipped("eec_from_track.csv", "from_track")
    # key-off soak (SPEC §9): shift to Park, key off, then accessory, run, crank, run, Drive
    n = 1084  # samples 0..1083: 1083 s
    soak_t = np.arange(n, dtype=float)
    key = np.zeros(n, dtype=np.int64)
    key[-8:-5] = 1
    key[-5:-3] = 2
    key[-3:-2] = 3
    key[-2:] = 2
    shifter = np.full(n, 1, dtype=np.int64)
    shifter[-1] = 4
    soak = Cycle("key_off_soak", soak_t, np.zeros(n), None, key, shifter, np.ones(n, dtype=np.int64))
    parts = [to]
    for i in range(3):
        parts.append(Cycle(f"city_highway_{i + 1}", ch.time_s, ch.speed_mps, ch.grade, ch.key, ch.shifter,
                           ch.brake_hold))
    parts.append(soak)
    for i in range(3, 7):
        parts.append(Cycle(f"city_highway_{i + 1}", ch.time_s, ch.speed_mps, ch.grade, ch.key, ch.shifter,
                           ch.brake_hold))
    parts.append(fr)
    return concatenate("eec", parts, description="EcoCAR on-road Emissions & Energy Consumption event")


def _performance():
    from .performance import performance_cycle
    return performance_cycle()


BUILTIN = {
    "udds": ("EPA Urban Dynamometer Driving Schedule", _udds),
    "hwfet": ("EPA Highway Fuel Economy Test", lambda: _shipped("hwfet.csv", "hwfet")),
    "us06": ("EPA US06 supplemental FTP (aggressive)", _us06),
    "us06_city": ("US06 city part (0-130 s and 495-600 s)", _us06_city),
    "us06_highway": ("US06 highway part (130-495 s)", lambda: _us06().slice(130, 495, "us06_highway")),
    "505": ("First 505 s of the UDDS (bag 1)", lambda: _udds().slice(0, 505, "505")),
    "wltc3b": ("WLTC class 3b", lambda: _shipped("wltc_class3b.csv", "wltc3b")),
    "eec_to_track": ("E&EC segment: garage to track", lambda: _shipped("eec_to_track.csv", "eec_to_track")),
    "eec_city_highway": ("E&EC segment: one city/highway period",
                         lambda: _shipped("eec_city_highway.csv", "eec_city_highway")),
    "eec_from_track": ("E&EC segment: track to garage", lambda: _shipped("eec_from_track.csv", "eec_from_track")),
    "eec": ("E&EC on-road energy event, assembled (SPEC §9)", _eec),
    "performance": ("Performance events: sport pulse, 0-60 launch, 50-70 pass, 60-0 stop", _performance),
}


def register(name: str, description: str, factory):
    BUILTIN[name] = (description, factory)


def names():
    return list(BUILTIN)


def load_cycle(name_or_path, speed_unit: str | None = None) -> Cycle:
    """A shipped cycle by name, or a user CSV file (time_s, speed_<unit>[, grade | grade_pct])."""
    if isinstance(name_or_path, Cycle):
        return name_or_path
    key = str(name_or_path)
    if key.lower() in BUILTIN:
        if speed_unit is not None:
            raise InputError(f"--speed-unit {speed_unit}: applies to a CSV file's 'speed' column, not to the "
                             f"shipped cycle {key!r}")
        c = BUILTIN[key.lower()][1]()
        c.description = c.description or BUILTIN[key.lower()][0]
        return c
    p = Path(key)
    if p.suffix.lower() == ".csv" or p.exists():
        if not p.exists():
            raise InputError(f"cycle {key}: no such file")
        return read_csv(p, speed_unit)
    raise InputError(f"cycle {key!r}: not a shipped cycle ({', '.join(BUILTIN)}) nor a CSV file")

