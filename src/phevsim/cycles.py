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
from .units import MPH_TO_MPS, SPEED_UNITS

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
        self.validate()

    def validate(self):
        """The checks a cycle file gets (:func:`check_samples`), for a Cycle built in Python: equal
        lengths, at least two samples, finite numbers, time increasing, speed >= 0 and plausible, grade
        within 50 %, valid key/shifter/brake-hold codes. One InputError naming the cycle, the array and
        the sample."""
        label = f"Cycle {self.name!r}"
        arrays = {}
        for name in ("time_s", "speed_mps", "grade", "key", "shifter", "brake_hold"):
            x = getattr(self, name)
            if x is None:
                continue
            try:
                a = np.asarray(x, dtype=float)
            except (TypeError, ValueError):
                raise InputError(f"{label}: {name} is not an array of numbers") from None
            if a.ndim != 1:
                raise InputError(f"{label}: {name} must be one-dimensional (shape {a.shape})")
            arrays[name] = a
        n = len(arrays["time_s"])
        for name, a in arrays.items():
            if len(a) != n:
                raise InputError(f"{label}: {name} has {len(a)} samples, time_s has {n}: give every array "
                                 "one value per time sample")
        if n < 2:
            raise InputError(f"{label}: needs at least two samples (it has {n})")

        def where(i):
            return f"sample {i} (t = {arrays['time_s'][i]:g} s)" if math.isfinite(arrays["time_s"][i]) else f"sample {i}"
        t = check_samples(label, arrays["time_s"], arrays["speed_mps"], arrays.get("grade"),
                          {c: arrays[c] for c in STATE_CODES if c in arrays}, where,
                          {"time": "time_s", "speed": "speed_mps", "grade": "grade"})
        self.time_s = t
        self.speed_mps = arrays["speed_mps"]
        self.grade = arrays["grade"] if "grade" in arrays else np.zeros(n)
        for c in STATE_CODES:
            default = {"key": KEY_RUN, "shifter": SHIFT_DRIVE, "brake_hold": 0}[c]
            setattr(self, c, arrays[c].astype(np.int64) if c in arrays else np.full(n, default, dtype=np.int64))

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


MAX_SPEED_MPS = 100.0
MAX_GRADE = 0.5


def check_samples(label, t, v, grade, states: dict, where, names: dict):
    """The checks every cycle gets, from a file or from Python: time finite and increasing, speed finite,
    >= 0 and at most 100 m/s, grade finite and within 50 %, state columns whole numbers of their codes.
    ``where(i)`` names sample i (a file's line, an array's index); ``names`` the columns as the user
    wrote them. Returns the time array."""
    for key, a in (("time", t), ("speed", v), ("grade", grade)):
        if a is None:
            continue
        bad = np.flatnonzero(~np.isfinite(a))
        if len(bad):
            raise InputError(f"{label}: {where(bad[0])}: {names[key]} is {a[bad[0]]}, not a finite number")
    for c, x in states.items():
        bad = np.flatnonzero(~np.isfinite(x))
        if len(bad):
            raise InputError(f"{label}: {where(bad[0])}: {c} is {x[bad[0]]}, not a finite number")
    d = np.diff(t)
    bad = np.flatnonzero(d <= 0)
    if len(bad):
        k = bad[0]
        raise InputError(f"{label}: {where(k + 1)}: {names['time']} {t[k + 1]:g} does not increase (previous {t[k]:g})")
    neg = np.flatnonzero(v < 0)
    if len(neg):
        raise InputError(f"{label}: {where(neg[0])}: {names['speed']} is negative ({v[neg[0]]:g} m/s)")
    if v.max() > MAX_SPEED_MPS:
        k = int(np.argmax(v))
        raise InputError(f"{label}: {where(k)}: speed {v[k]:.1f} m/s is beyond any road vehicle (wrong unit?)")
    if grade is not None and np.any(np.abs(grade) > MAX_GRADE):
        k = int(np.argmax(np.abs(grade) > MAX_GRADE))
        g = names["grade"]
        given = (f"{g} {grade[k] * 100:g}" if g in PERCENT_GRADES
                 else f"grade {grade[k]:g} (from {g})" if g == "elevation_m"
                 else f"{g} {grade[k]:g} (a fraction; name the column grade_pct for %)")
        raise InputError(f"{label}: {where(k)}: {given} is steeper than 50 %")
    for c, x in states.items():
        ok = (x == np.round(x)) & np.isin(np.round(x), STATE_CODES[c][0])
        if not ok.all():
            k = int(np.argmin(ok))
            raise InputError(f"{label}: {where(k)}: {c} {x[k]:g} is not one of {STATE_CODES[c][1]}")
    return t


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


TIME_COLUMNS = ("time_s", "time", "t_s", "t")
FRACTION_GRADES = ("grade",)
PERCENT_GRADES = ("grade_pct", "grade_percent")
GRADE_COLUMNS = FRACTION_GRADES + PERCENT_GRADES + ("elevation_m",)
DELIMITERS = {",": "comma", ";": "semicolon", "\t": "tab", "|": "vertical bar"}


def _delimiter(text: str, label: str) -> str:
    """The header line's delimiter: the one of , ; tab | it has most of (a comma when it has none)."""
    first = next((ln for ln in text.splitlines() if ln.strip()), "")
    counts = {d: first.count(d) for d in DELIMITERS}
    best = max(counts, key=counts.get)
    return best if counts[best] > 0 else ","


def known_columns(speed_unit=None) -> set:
    return (set(TIME_COLUMNS) | {"speed"} | {f"speed_{u}" for u in SPEED_UNITS} | set(GRADE_COLUMNS)
            | set(STATE_CODES))


def grade_from_elevation(t, v, elev):
    """Grade (rise/run) at each sample from an elevation profile [m] over the distance the speed trace
    covers: each interval's rise over its horizontal run, sqrt(ds^2 - dh^2), given to the sample that
    starts it (the last sample repeats the one before); an interval with (nearly) no distance, a stop,
    takes the grade of the moving interval before it (the first moving one for stops at the start).
    An elevation change at a standstill is an error (the caller names the line)."""
    ds = 0.5 * (v[1:] + v[:-1]) * np.diff(t)
    dh = np.diff(elev)
    moving = ds > 1e-3
    g = np.zeros(len(ds))
    run = np.sqrt(np.maximum(ds[moving] ** 2 - dh[moving] ** 2, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        g[moving] = np.where(run > 0, dh[moving] / np.maximum(run, 1e-300), np.inf * np.sign(dh[moving]))
    if moving.any():
        idx = np.where(moving, np.arange(len(ds)), -1)
        idx = np.maximum.accumulate(idx)
        first = int(np.argmax(moving))
        idx[idx < 0] = first
        g = g[idx]
    bad = np.flatnonzero(~moving & (np.abs(dh) > 1e-6))
    grade = np.concatenate([g, g[-1:]]) if len(g) else np.zeros(1)
    return grade, (int(bad[0]) + 1 if len(bad) else None)


def _read_table(text: str, label: str, speed_unit: str | None = None, ignore_columns=None) -> Cycle:
    delim = _delimiter(text, label)
    dname = DELIMITERS[delim]
    numbered = [(i + 1, r) for i, r in enumerate(csv.reader(io.StringIO(text), delimiter=delim))
                if any(c.strip() for c in r)]
    lines = [n for n, _ in numbered]
    rows = [r for _, r in numbered]
    if not rows:
        raise InputError(f"{label}: the file is empty (expected a header row: time_s,speed_mps[,grade])")
    header = [h.strip().lower() for h in rows[0]]
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise InputError(f"{label}: column {dup[0]!r} is given twice")
    cols = {h: i for i, h in enumerate(header)}
    tcol = next((c for c in TIME_COLUMNS if c in cols), None)
    if tcol is None:
        seen = ", ".join(repr(h) for h in header[:6])
        hint = ("" if len(header) > 1 else
                "; the header has one column: separate the columns with a comma, semicolon, tab or |")
        raise InputError(f"{label}: header has no time column (time_s); read {len(header)} column(s) split at "
                         f"the {dname}: {seen}{hint}")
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
    ignore = {c.strip().lower() for c in (ignore_columns or ()) if c.strip()}
    missing = sorted(ignore - set(header))
    if missing:
        raise InputError(f"{label}: --ignore-columns {missing[0]}: the file has no such column "
                         f"(its columns: {', '.join(header)})")
    grades = [h for h in header if h in GRADE_COLUMNS and h not in ignore]
    if len(grades) > 1:
        if set(grades) == {"grade", "grade_pct"}:
            raise InputError(f"{label}: header has both grade and grade_pct: keep one")
        raise InputError(f"{label}: header has {len(grades)} grade columns ({', '.join(grades)}): keep one "
                         "(or drop the others with --ignore-columns)")
    gcol = grades[0] if grades else None
    gscale = 0.01 if gcol in PERCENT_GRADES else 1.0
    extra = [c for c in STATE_CODES if c in cols and c not in ignore]
    used = {tcol, scol} | ({gcol} if gcol else set()) | set(extra)
    unknown = [h for h in header if h not in used and h not in ignore]
    if unknown:
        what = ", ".join(repr(h) for h in unknown)
        why = ("not a cycle column" if any(h not in known_columns() for h in unknown)
               else "another column of the same kind is used")
        raise InputError(f"{label}: column(s) {what}: {why} (cycle columns: time_s, speed_mps|speed_mph|speed_kmh|"
                         f"speed, grade|grade_pct|grade_percent|elevation_m, key, shifter, brake_hold); "
                         "drop them with --ignore-columns " + ",".join(unknown) + " (Python: ignore_columns=[...])")
    if len(rows) < 3:
        raise InputError(f"{label}: needs at least two data rows")
    data = {c: [] for c in [tcol, scol] + ([gcol] if gcol else []) + extra}
    width = len(header)
    for lineno, r in zip(lines[1:], rows[1:]):
        if len(r) > width and any(c.strip() for c in r[width:]):
            raise InputError(f"{label}: line {lineno}: {len(r)} fields, the header has {width} "
                             f"(split at the {dname})")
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

    def where(k):
        return f"line {lines[k + 1]}"
    names = {"time": tcol, "speed": scol, "grade": gcol or "grade"}
    check_samples(label, t, v, None, {}, where, names)
    grade = None
    if gcol == "elevation_m":
        grade, stand = grade_from_elevation(t, v, np.asarray(data[gcol]))
        if stand is not None:
            raise InputError(f"{label}: {where(stand)}: elevation_m changes while the vehicle stands still "
                             f"(no distance since the line before): check the elevation or the speed")
    elif gcol:
        grade = np.asarray(data[gcol]) * gscale
    states = {c: np.asarray(data[c]) for c in extra}
    check_samples(label, t, v, grade, states, where, names)
    kw = {c: x.astype(np.int64) for c, x in states.items()}
    return Cycle(label, t - t[0], v, grade, **kw)


def read_csv(path: str | Path, speed_unit: str | None = None, name: str | None = None,
             ignore_columns=None) -> Cycle:
    """A user's cycle CSV. Unknown or unused columns are an error naming them, unless ``ignore_columns``
    (a list of column names; ``--ignore-columns a,b``) drops them."""
    p = Path(path)
    text = read_user_text(p, f"cycle {path}")
    c = _read_table(text, str(p), speed_unit, ignore_columns)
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
    # key-off soak (docs/spec.md, 12): shift to Park, key off, then accessory, run, crank, run, Drive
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


def _wltc1():
    """WLTC class 1: its low phase, its medium phase and the low phase again (UN GTR No. 15, Annex 1);
    the shipped file holds the first two (samples 0-589 low, 590-1022 medium), as the source tabulates it."""
    lm = _shipped("wltc_class1.csv", "wltc1")
    low = lm.slice(0, 589, "low")
    t = np.concatenate([lm.time_s, lm.time_s[-1] + low.time_s[1:]])
    v = np.concatenate([lm.speed_mps, low.speed_mps[1:]])
    end = float(lm.time_s[-1])
    return Cycle("wltc1", t, v, segments=[("low1", 0.0, 589.0), ("medium1", 589.0, end),
                                           ("low1_again", end, float(t[-1]))])


# the performance events' cycle (phevsim.events.performance measures its events)
LAUNCH_T = 20.0
LAUNCH_TARGET_MPH = 70.0
LAUNCH_TARGET_RANGE_MPH = (50.0, 100.0)   # above the pass's steady 50 mph, so the hold ends by a fall


def performance_cycle(launch_target_mph: float = LAUNCH_TARGET_MPH) -> Cycle:
    """The performance events' target trace at 10 Hz (its phases: ``phevsim.events.performance``): rest, the
    sport-mode pulse, the launch to ``launch_target_mph``, the 50-70 mph pass and the stop from 60 mph."""
    lo, hi = LAUNCH_TARGET_RANGE_MPH
    if not (lo < launch_target_mph <= hi):   # also refuses NaN
        raise InputError(f"--launch-target-mph {launch_target_mph!r}: must be above {lo:g} and at most {hi:g} mph")
    v_launch = launch_target_mph * MPH_TO_MPS
    dt = 0.1
    segs = []  # (duration_s, start speed, end speed) piecewise linear

    def hold(dur, v):
        segs.append((dur, v, v))

    def ramp(v0, v1, a=1.0):
        segs.append((abs(v1 - v0) / a, v0, v1))

    hold(7.0, 0.0)
    hold(1.0, 0.5)
    hold(LAUNCH_T - 8.0, 0.0)
    hold(25.0, v_launch)
    ramp(v_launch, 50 * MPH_TO_MPS)
    hold(20.0, 50 * MPH_TO_MPS)
    hold(20.0, 75 * MPH_TO_MPS)
    ramp(75 * MPH_TO_MPS, 60 * MPH_TO_MPS)
    hold(20.0, 60 * MPH_TO_MPS)
    hold(15.0, 0.0)
    t_pts, v_pts = [0.0], [0.0]
    t = 0.0
    for dur, v0, v1 in segs:
        if abs(v_pts[-1] - v0) > 1e-9:   # a step: jump within one sample
            t_pts.append(t + dt)
            v_pts.append(v0)
            t += dt
            dur -= dt
        t += dur
        t_pts.append(t)
        v_pts.append(v1)
    tt = np.arange(0.0, t_pts[-1] + 1e-9, dt)
    vv = np.interp(tt, t_pts, v_pts)
    return Cycle("performance", tt, vv, description="performance events: launch, 50-70 pass, 60-0 stop")


def _performance():
    return performance_cycle()


BUILTIN = {
    "udds": ("EPA Urban Dynamometer Driving Schedule", _udds),
    "hwfet": ("EPA Highway Fuel Economy Test", lambda: _shipped("hwfet.csv", "hwfet")),
    "us06": ("EPA US06 supplemental FTP (aggressive)", _us06),
    "us06_city": ("US06 city part (0-130 s and 495-600 s)", _us06_city),
    "us06_highway": ("US06 highway part (130-495 s)", lambda: _us06().slice(130, 495, "us06_highway")),
    "505": ("First 505 s of the UDDS (bag 1)", lambda: _udds().slice(0, 505, "505")),
    "wltc3b": ("WLTC class 3b", lambda: _shipped("wltc_class3b.csv", "wltc3b")),
    "wltc1": ("WLTC class 1 (power-to-mass <= 22 W/kg): Low1, Medium1, Low1", lambda: _wltc1()),
    "wltc2": ("WLTC class 2 (22-34 W/kg)", lambda: _shipped("wltc_class2.csv", "wltc2")),
    "nedc": ("New European Driving Cycle (ECE-15 x 4 + EUDC)", lambda: _shipped("nedc.csv", "nedc")),
    "eec_to_track": ("E&EC segment: garage to track", lambda: _shipped("eec_to_track.csv", "eec_to_track")),
    "eec_city_highway": ("E&EC segment: one city/highway period",
                         lambda: _shipped("eec_city_highway.csv", "eec_city_highway")),
    "eec_from_track": ("E&EC segment: track to garage", lambda: _shipped("eec_from_track.csv", "eec_from_track")),
    "eec": ("E&EC on-road energy event, assembled from its segments", _eec),
    "performance": ("Performance events: sport pulse, 0-60 launch, 50-70 pass, 60-0 stop", _performance),
}


# where each shipped cycle's data comes from, and under which licence (README, "Cycles")
_EPA = "US EPA dynamometer driving schedule (public domain, US government work)"
_WLTP = ("UN GTR No. 15 (WLTP), as tabulated in the JRC's `wltp` package 0.1.2a0 (PyPI), EUPL 1.1+: "
         "data/cycles/LICENSE-EUPL-1.1.txt")
SOURCES = {
    "udds": _EPA, "hwfet": _EPA, "us06": _EPA, "us06_city": _EPA + ", parts of the US06",
    "us06_highway": _EPA + ", part of the US06", "505": _EPA + ", first 505 s of the UDDS",
    "wltc3b": "UN GTR No. 15 (WLTP) class 3b, 1 Hz", "wltc1": _WLTP, "wltc2": _WLTP,
    "nedc": ("UN ECE R83 (NEDC), as tabulated in the JRC's `wltp` package 0.1.2a0 (PyPI), EUPL 1.1+: "
             "data/cycles/LICENSE-EUPL-1.1.txt"),
    "eec_to_track": "the competition's E&EC route (this project)", "eec_city_highway": "the competition's "
    "E&EC route (this project)", "eec_from_track": "the competition's E&EC route (this project)",
    "eec": "assembled by phevsim from the E&EC segments", "performance": "built by phevsim (performance.py)",
}


def register(name: str, description: str, factory):
    BUILTIN[name] = (description, factory)


def names():
    return list(BUILTIN)


def load_cycle(name_or_path, speed_unit: str | None = None, ignore_columns=None) -> Cycle:
    """A shipped cycle by name, or a user CSV file (time_s, speed_<unit>[, grade | grade_pct |
    grade_percent | elevation_m][, key, shifter, brake_hold]); ``ignore_columns`` drops named columns of a
    CSV file. A Cycle object is validated (:meth:`Cycle.validate`) and returned."""
    if isinstance(name_or_path, Cycle):
        name_or_path.validate()
        return name_or_path
    if ignore_columns is not None and str(name_or_path).lower() in BUILTIN:
        raise InputError(f"--ignore-columns: applies to a CSV file's columns, not to the shipped cycle "
                         f"{str(name_or_path)!r}")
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
        return read_csv(p, speed_unit, ignore_columns=ignore_columns)
    raise InputError(f"cycle {key!r}: not a shipped cycle ({', '.join(BUILTIN)}) nor a CSV file")

