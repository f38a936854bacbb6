"""One phevsim measurement in its own process (called by bench/run_bench.py; not a user entry point).

    python bench/_phevsim_worker.py MODE 'JSON-ARGS'

prints one JSON object on its last stdout line. Modes:

- ``first``: import phevsim and simulate UDDS once (100 Hz, 10 Hz output): the time to the first
  result. Run with an empty ``NUMBA_CACHE_DIR`` it measures the cold start (compile); run again with
  the same directory, the second process that loads the cache.
- ``warm``: one (cycle, dt) configuration: a warm-up call, then ``repeats`` timed calls of
  ``phevsim.core.simulate``, each split into phases (vehicle packing, cycle resampling, compiled kernel,
  DataFrame, summary + audit, the rest); the process's peak RSS.
- ``memory``: one call in a fresh process; RSS after import, peak RSS, the output array size.
- ``chassis``: the resolved chassis of a vehicle (for the FASTSim cross-check).
- ``presets``: the complete model (pttr) and the reference model (thesis) on the warm E&EC, interleaved.
- ``crosscheck``: positive tractive energy per km on the same chassis as FASTSim, with a reference
  integration of FASTSim's road-load formula on the schedule and on phevsim's driven trace.
"""
import json
import resource
import sys
import time

T_PROCESS = time.time()          # close enough to the process start: nothing heavy ran before


def rss_now_mb():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def rss_peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0   # Linux: kB


def emit(obj):
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


# ---------------------------------------------------------------------------------------------------
def mode_first(args):
    t0 = time.perf_counter()
    import phevsim
    t_import = time.perf_counter() - t0
    t1 = time.perf_counter()
    res = phevsim.simulate("thesis", args.get("cycle", "udds"), dt_s=args.get("dt", 0.01), output_dt_s=0.1)
    t_first = time.perf_counter() - t1
    t_end = time.time()
    emit({"t_end_epoch": t_end, "t_worker_start_epoch": T_PROCESS, "import_s": t_import,
          "first_simulate_s": t_first, "distance_km": res.summary["distance_km"], "rss_peak_mb": rss_peak_mb(),
          "module_file": phevsim.__file__})


# ---------------------------------------------------------------------------------------------------
class _Timed:
    """Wrap a callable and add up the time of its calls since the last reset (the kernel may be
    called several times per simulation, e.g. in chunks)."""

    def __init__(self, fn):
        self.fn = fn
        self.total = 0.0
        self.calls = 0

    def reset(self):
        self.total = 0.0
        self.calls = 0

    def __call__(self, *a, **kw):
        t = time.perf_counter()
        try:
            return self.fn(*a, **kw)
        finally:
            self.total += time.perf_counter() - t
            self.calls += 1


class _ModuleProxy:
    """A module stand-in whose named attributes are timed wrappers (the rest is delegated)."""

    def __init__(self, mod, names):
        self._mod = mod
        self._timed = {n: _Timed(getattr(mod, n)) for n in names}

    def __getattr__(self, name):
        if name in self._timed:
            return self._timed[name]
        return getattr(self._mod, name)


def _instrument():
    """Per-phase timers around the calls phevsim.core.simulate makes (bench-side only; src untouched)."""
    sim = sys.modules["phevsim.core.simulate"]
    timers = {}
    kproxy = _ModuleProxy(sim.kernel, ["run"])
    sim.kernel = kproxy
    timers["kernel"] = kproxy._timed["run"]
    pproxy = _ModuleProxy(sim.pd, ["DataFrame"])
    sim.pd = pproxy
    timers["dataframe"] = pproxy._timed["DataFrame"]
    for name, attr in (("build", "build"), ("resample", "_uniform_cycle"), ("summary_audit", "Result")):
        t = _Timed(getattr(sim, attr))
        setattr(sim, attr, t)
        timers[name] = t
    return timers


def mode_warm(args):
    import phevsim
    rss_import = rss_now_mb()
    timers = _instrument()
    veh = phevsim.load_vehicle(args.get("vehicle", "thesis"))
    cyc = phevsim.load_cycle(args["cycle"])
    dt, out_dt, soc0 = args["dt"], args["output_dt"], args.get("soc0")
    n_steps = int(round(cyc.duration_s / dt))
    samples = []
    for i in range(args["warmup"] + args["repeats"]):
        for tm in timers.values():
            tm.reset()
        t = time.perf_counter()
        res = phevsim.simulate(veh, cyc, dt_s=dt, output_dt_s=out_dt, soc0=soc0)
        wall = time.perf_counter() - t
        if i < args["warmup"]:
            continue
        ph = {k: v.total for k, v in timers.items()}
        ph["other"] = wall - sum(ph.values())
        samples.append({"wall_s": wall, "kernel_calls": timers["kernel"].calls,
                        **{f"{k}_s": v for k, v in ph.items()}})
        del res
    emit({"cycle": args["cycle"], "dt": dt, "output_dt": out_dt, "n_steps": n_steps,
          "duration_s": cyc.duration_s, "samples": samples, "rss_import_mb": rss_import,
          "rss_peak_mb": rss_peak_mb()})


# ---------------------------------------------------------------------------------------------------
def mode_memory(args):
    import numpy as np
    import phevsim
    from phevsim.core import accounts as ac
    rss_import = rss_now_mb()
    cyc = phevsim.load_cycle(args["cycle"])
    dt, out_dt = args["dt"], args["output_dt"]
    res = phevsim.simulate("thesis", cyc, dt_s=dt, output_dt_s=out_dt, soc0=args.get("soc0"))
    n_steps = int(round(cyc.duration_s / dt))
    n_rows = n_steps // max(1, int(round(out_dt / dt)))
    emit({"cycle": args["cycle"], "dt": dt, "output_dt": out_dt, "n_steps": n_steps, "rows": n_rows,
          "channels": int(ac.N_CHANNELS), "out_array_mb": n_rows * ac.N_CHANNELS * 8 / 2**20,
          "dataframe_mb": float(res.timeseries.memory_usage(deep=True).sum()) / 2**20,
          "columns": int(res.timeseries.shape[1]), "rss_import_mb": rss_import,
          "rss_after_mb": rss_now_mb(), "rss_peak_mb": rss_peak_mb(),
          "dtype_bytes": int(np.dtype(float).itemsize)})


# ---------------------------------------------------------------------------------------------------
def mode_chassis(args):
    import phevsim
    v = phevsim.load_vehicle(args.get("vehicle", "thesis"))
    ch, wh = v.chassis, v.wheels
    emit({"mass_kg": ch.mass_kg, "drag_coefficient": ch.drag_coefficient, "frontal_area_m2": ch.frontal_area_m2,
          "rolling_coefficient": ch.rolling_coefficient, "air_density_kgpm3": ch.air_density_kgpm3,
          "gravity_mps2": ch.gravity_mps2, "wheel_inertia_kgm2": wh.inertia_per_wheel_kgm2,
          "wheels": 2 * wh.wheels_per_axle, "radius_m": wh.front_radius_m, "rear_radius_m": wh.rear_radius_m,
          "trailer": bool(v.trailer.enabled)})


DRIVELINE_INERTIA_FIELDS = [
    "engine.inertia_kgm2", "transmission.inertia_in_kgm2", "transmission.inertia_out_kgm2",
    "front_differential.inertia_in_kgm2", "front_differential.inertia_out_kgm2", "motor.inertia_kgm2",
    "reducer.inertia_in_kgm2", "reducer.inertia_out_kgm2", "rear_differential.inertia_in_kgm2",
    "rear_differential.inertia_out_kgm2",
]


def reference(t, v, grade, m_eff, m, cda, rho, g, crr):
    """FASTSim 3's road-load power, step i-1 -> i (accel from the kinetic-energy difference, drag at
    the cube of the mean speed, rolling and ascent at the mean speed), positive part integrated, per
    km; and what each term contributes to it (over the steps with positive power)."""
    import numpy as np
    dt = np.diff(t)
    vp, vn = v[:-1], v[1:]
    va = 0.5 * (vp + vn)
    gr = grade[1:]
    p_in = m_eff / (2.0 * dt) * (vn * vn - vp * vp)
    p_aero = 0.5 * rho * cda * va ** 3
    p_roll = m * g * crr * np.cos(np.arctan(gr)) * va
    p_grade = g * gr * m * va
    p = p_in + p_aero + p_roll + p_grade
    km = float(np.sum(va * dt)) / 1000.0
    pos = p > 0.0
    wh_km = lambda q: float(np.sum(q[pos] * dt[pos])) / 3600.0 / km  # noqa: E731
    return {"wh_per_km": wh_km(p), "km": km, "inertia": wh_km(p_in), "aero": wh_km(p_aero), "rolling": wh_km(p_roll),
            "grade": wh_km(p_grade), "positive_time_share": float(np.sum(dt[pos]) / np.sum(dt))}


def mode_crosscheck(args):
    import numpy as np
    import phevsim
    ch = args["chassis"]              # the values FASTSim was given, and its rho and g
    dt = args["dt"]
    common = {"chassis.mass_kg": ch["mass_kg"], "chassis.drag_coefficient": ch["drag_coefficient"],
              "chassis.frontal_area_m2": ch["frontal_area_m2"], "chassis.rolling_coefficient": ch["rolling_coefficient"],
              "chassis.air_density_kgpm3": ch["rho_fastsim"], "chassis.gravity_mps2": ch["g_fastsim"],
              "wheels.inertia_per_wheel_kgm2": ch["wheel_inertia_kgm2"], "wheels.front_radius_m": ch["radius_m"],
              "wheels.rear_radius_m": ch["radius_m"], "trailer.enabled": False}
    zero = dict(common, **{f: 0.0 for f in DRIVELINE_INERTIA_FIELDS})
    m = ch["mass_kg"]
    m_eff = m + ch["wheels"] * ch["wheel_inertia_kgm2"] / ch["radius_m"] ** 2
    cda = ch["drag_coefficient"] * ch["frontal_area_m2"]
    ref = dict(m_eff=m_eff, m=m, cda=cda, rho=ch["rho_fastsim"], g=ch["g_fastsim"], crr=ch["rolling_coefficient"])
    out = {}
    for cname in args["cycles"]:
        cyc = phevsim.load_cycle(cname)
        r = {}
        s1 = reference(cyc.time_s, cyc.speed_mps, cyc.grade, **ref)
        r["schedule_1hz"], r["schedule_km"] = s1["wh_per_km"], s1["km"]
        tf = np.arange(0.0, cyc.duration_s + 0.5 * dt, dt)
        sf = reference(tf, np.interp(tf, cyc.time_s, cyc.speed_mps), np.interp(tf, cyc.time_s, cyc.grade), **ref)
        r["schedule_fine"], r["schedule_fine_terms"] = sf["wh_per_km"], sf
        res0 = phevsim.simulate(phevsim.load_vehicle("thesis", overrides=zero), cyc, dt_s=dt, output_dt_s=dt)
        ts = res0.timeseries
        v, vt = ts["speed_mps"].to_numpy(), ts["target_speed_mps"].to_numpy()
        dr = reference(ts["time_s"].to_numpy(), v, ts["grade"].to_numpy(), **ref)
        r["driven_fine"], r["driven_km"], r["driven_terms"] = dr["wh_per_km"], dr["km"], dr
        r["mean_signed_speed_error_mps"] = float(np.mean(v[1:] - vt[1:]))
        r["phevsim_zero_inertia"] = res0.summary["positive_tractive_wh_per_km"]
        r["phevsim_zero_inertia_m_eff"] = float(ts["effective_mass_kg"].iloc[1:].median())
        r["trace_miss_s"] = res0.summary["trace_miss_s"]
        r["mean_abs_speed_error_mph"] = res0.summary["mean_abs_speed_error_mph"]
        res1 = phevsim.simulate(phevsim.load_vehicle("thesis", overrides=common), cyc, dt_s=dt, output_dt_s=0.1)
        r["phevsim"] = res1.summary["positive_tractive_wh_per_km"]
        r["phevsim_km"] = res1.summary["distance_km"]
        me = res1.timeseries["effective_mass_kg"].iloc[1:]
        r["phevsim_m_eff_min"], r["phevsim_m_eff_max"] = float(me.min()), float(me.max())
        out[cname] = r
    emit({"dt": dt, "m_eff_reference": m_eff, "cycles": out})


def mode_presets(args):
    """The complete model against the reference model on the same event, interleaved in one process: the
    warm E&EC (with its trailer, 100 % SOC) of each preset in turn, ``repeats`` times after a warm-up; wall
    and CPU time of each call."""
    import phevsim
    from phevsim.events.eec import eec_vehicle
    names = args.get("presets", ["pttr", "thesis"])
    cyc = phevsim.load_cycle(args.get("cycle", "eec"))
    vehs = {n: eec_vehicle(n) for n in names}
    for n in names:
        phevsim.simulate(vehs[n], cyc, dt_s=args.get("dt", 0.01), soc0=1.0)
    out = {n: {"wall_s": [], "cpu_s": []} for n in names}
    for _ in range(args.get("repeats", 5)):
        for n in names:
            t0, c0 = time.perf_counter(), time.process_time()
            phevsim.simulate(vehs[n], cyc, dt_s=args.get("dt", 0.01), soc0=1.0)
            out[n]["wall_s"].append(time.perf_counter() - t0)
            out[n]["cpu_s"].append(time.process_time() - c0)
    emit({"presets": out})


MODES = {"presets": mode_presets, "first": mode_first, "warm": mode_warm, "memory": mode_memory, "chassis": mode_chassis,
         "crosscheck": mode_crosscheck}

if __name__ == "__main__":
    MODES[sys.argv[1]](json.loads(sys.argv[2]) if len(sys.argv) > 2 else {})
