"""phevsim benchmark suite: speed, start-up, memory, side by side with NREL FASTSim 3 (`make bench`).

    python bench/run_bench.py [--quick] [--skip-cold] [--repeats N] [--max-wait S] [--strict]

Every figure is measured in a process of its own (bench/_phevsim_worker.py with this interpreter,
bench/_fastsim_worker.py with the interpreter of bench/.env, a venv this script creates and fills
with FASTSim from PyPI, so that FASTSim's dependencies never touch the project's). Timings are the
median of several runs after warm-up runs, with the spread (min-max). The report goes to stdout and
to bench/results/latest.txt (and .json); docs/performance.md explains it. The exit code is 0 unless
--strict is given and a target is missed.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
ENV = HERE / ".env"
RESULTS = HERE / "results"
FASTSIM_REQ = "fastsim==3.1.0"
PHEV_WORKER = HERE / "_phevsim_worker.py"
FS_WORKER = HERE / "_fastsim_worker.py"

CYCLES = [("udds", None), ("hwfet", None), ("us06", None), ("eec", 1.0)]   # (cycle, soc0)
RATES = [(0.1, "10 Hz"), (0.01, "100 Hz")]

TARGET_US_PER_STEP = 1.0
TARGET_EEC_S = 1.5
TARGET_RATIO = 1.0
TARGET_COLD_S = 30.0
TARGET_CACHED_S = 3.0
TARGET_RSS_MB = 500.0
TARGET_PTTR_RATIO = 1.2   # the complete model's E&EC against the reference model's, interleaved
CROSSCHECK_TOL_PCT = 2.0
DISTURBED_CPUS = 0.25     # other processes busier than this (CPUs, averaged) disturb the timings


def log(msg):
    print(f"[bench {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def run_json(cmd, env=None, timeout=900):
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd[:3]))} failed ({p.returncode}):\n{p.stderr[-3000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def stats(xs):
    xs = sorted(xs)
    return {"median": statistics.median(xs), "min": xs[0], "max": xs[-1], "n": len(xs)}


def fmt(s, scale=1.0, nd=2):
    return f"{s['median'] * scale:.{nd}f} ({s['min'] * scale:.{nd}f}-{s['max'] * scale:.{nd}f})"


def table(headers, rows):
    w = [max(len(str(h)), *(len(str(r[i])) for r in rows)) for i, h in enumerate(headers)]
    line = lambda cells: "| " + " | ".join(str(c).ljust(w[i]) for i, c in enumerate(cells)) + " |"  # noqa: E731
    return "\n".join([line(headers), "|" + "|".join("-" * (x + 2) for x in w) + "|"] + [line(r) for r in rows])


# ---------------------------------------------------------------------------------------------------
def machine_info():
    def sh(cmd):
        try:
            return subprocess.run(cmd, capture_output=True, text=True, timeout=20).stdout.strip()
        except Exception:   # noqa: BLE001
            return ""
    lscpu = sh(["lscpu"])
    info = {k.strip(): v.strip() for k, v in (ln.split(":", 1) for ln in lscpu.splitlines() if ":" in ln)}
    mem = sh(["free", "-m"]).splitlines()
    total_mb = next((ln.split()[1] for ln in mem if ln.startswith("Mem:")), "?")
    git = lambda *a: sh(["git", "-C", str(ROOT), *a])  # noqa: E731
    dirty = [ln for ln in git("status", "--porcelain", "--", "src").splitlines() if ln.strip()]
    try:
        import numba
        import numpy
        versions = f"numba {numba.__version__}, numpy {numpy.__version__}"
    except Exception:   # noqa: BLE001
        versions = ""
    return {"cpu": info.get("Model name", platform.processor()), "nproc": sh(["nproc"]),
            "threads_per_core": info.get("Thread(s) per core", "?"), "l2": info.get("L2 cache", "?"),
            "l3": info.get("L3 cache", "?"), "mem_total_mb": total_mb, "kernel": platform.release(),
            "python": platform.python_version(), "versions": versions,
            "commit": git("rev-parse", "--short", "HEAD"), "src_dirty_files": len(dirty),
            "date": time.strftime("%Y-%m-%d %H:%M:%S %Z")}


def ensure_fastsim_env():
    py = ENV / "bin" / "python"
    stamp = ENV / ".bench-installed"
    if py.exists() and stamp.exists() and stamp.read_text().strip() == FASTSIM_REQ:
        return py, 0.0, True
    t = time.perf_counter()
    if ENV.exists():
        shutil.rmtree(ENV)
    log(f"creating {ENV.relative_to(ROOT)} and installing {FASTSIM_REQ} from PyPI")
    base = getattr(sys, "_base_executable", sys.executable) or sys.executable
    subprocess.run([base, "-m", "venv", str(ENV)], check=True)
    subprocess.run([str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", FASTSIM_REQ],
                   check=True)
    stamp.write_text(FASTSIM_REQ + "\n")
    return py, time.perf_counter() - t, False


# ---------------------------------------------------------------------------------------------------
SNAPSHOT = None     # a copy of src/ taken at the start: every worker runs the same code


def snapshot_src(tmp):
    """Copy src/phevsim so that edits made while the bench runs do not mix two versions in one report
    (and do not invalidate the compiled-kernel cache between the cold and the cached runs)."""
    global SNAPSHOT
    dst = tmp / "src"
    shutil.copytree(ROOT / "src" / "phevsim", dst / "phevsim",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "*.pyc"))
    h = hashlib.sha1()
    for p in sorted((dst / "phevsim").rglob("*")):
        if p.is_file():
            h.update(p.relative_to(dst).as_posix().encode())
            h.update(p.read_bytes())
    SNAPSHOT = dst
    return h.hexdigest()[:12]


def _env(cache_dir):
    pp = os.pathsep.join(x for x in (str(SNAPSHOT), os.environ.get("PYTHONPATH", "")) if x)
    return dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir), PYTHONPATH=pp)


def phev(mode, args, cache_dir, timeout=900):
    return run_json([sys.executable, str(PHEV_WORKER), mode, json.dumps(args)], env=_env(cache_dir), timeout=timeout)


def first_result(cache_dir):
    env = _env(cache_dir)
    t0 = time.time()
    r = run_json([sys.executable, str(PHEV_WORKER), "first", "{}"], env=env, timeout=600)
    r["to_first_result_s"] = r["t_end_epoch"] - t0
    if not Path(r["module_file"]).resolve().is_relative_to(SNAPSHOT.resolve()):
        raise RuntimeError(f"the worker imported {r['module_file']}, not the snapshot under {SNAPSHOT}")
    return r


def loadavg():
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def cpu_busy_s():
    """(CPU-seconds all processes have used since boot, CPU-seconds of this bench and its workers)."""
    import resource
    try:
        with open("/proc/stat") as f:
            ticks = [int(x) for x in f.readline().split()[1:]]
        busy = (sum(ticks[:8]) - ticks[3] - ticks[4]) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        busy = float("nan")
    own = sum(getattr(resource.getrusage(w), a) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
              for a in ("ru_utime", "ru_stime"))
    return busy, own


class Interference:
    """CPU time other processes used while the timed measurements of a section ran (in CPUs,
    averaged over those measurements only; the waits for a quiet machine are not counted)."""
    seen = {}      # section -> [foreign CPU-seconds, wall seconds]

    @classmethod
    def add(cls, section, cpu_s, wall_s):
        acc = cls.seen.setdefault(section, [0.0, 0.0])
        acc[0] += cpu_s
        acc[1] += wall_s

    @classmethod
    def cpus(cls, section):
        acc = cls.seen.get(section)
        return acc[0] / acc[1] if acc and acc[1] > 0 else None


def note(name):
    x = Interference.cpus(name)
    if x is None:
        return ""
    return f" — other processes: {x:.2f} CPUs" + (" (DISTURBED)" if x > DISTURBED_CPUS else "")


class Quiet:
    """Waits, before each timed measurement, until other processes use less than DISTURBED_CPUS of the
    machine; all the waits together are bounded by ``budget_s`` (so the bench still ends in time)."""

    def __init__(self, budget_s):
        self.left = budget_s
        self.waited = 0.0
        self.retried = 0

    def wait(self, what=""):
        while True:
            b0, o0 = cpu_busy_s()
            time.sleep(1.0)
            b1, o1 = cpu_busy_s()
            busy = max(0.0, (b1 - b0) - (o1 - o0))
            if busy < DISTURBED_CPUS or self.left <= 0.0:
                return busy
            log(f"other processes use {busy:.2f} CPUs: waiting before {what} ({self.left:.0f} s of waiting left)")
            time.sleep(4.0)
            self.left -= 5.0
            self.waited += 5.0

    def measure(self, section, what, fn, attempts=2):
        """Run ``fn`` (one timed measurement) on a quiet machine; if other processes got busy meanwhile,
        run it again (up to ``attempts`` in all, while the waiting budget lasts)."""
        for attempt in range(attempts):
            self.wait(what)
            log(what + (f" (again: attempt {attempt + 1})" if attempt else ""))
            b0, o0 = cpu_busy_s()
            t0 = time.perf_counter()
            r = fn()
            wall = time.perf_counter() - t0
            b1, o1 = cpu_busy_s()
            foreign = max(0.0, (b1 - b0) - (o1 - o0))
            if foreign / wall <= DISTURBED_CPUS or attempt == attempts - 1 or self.left <= 0.0:
                Interference.add(section, foreign, wall)
                return r
            log(f"  other processes used {foreign / wall:.2f} CPUs during it: measuring again")
            self.retried += 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats (for a smoke test; not for the docs)")
    ap.add_argument("--skip-cold", action="store_true", help="skip the cold-start (compile) runs")
    ap.add_argument("--repeats", type=int, default=None, help="timed runs per phevsim configuration")
    ap.add_argument("--strict", action="store_true", help="exit with code 1 if a target is missed")
    ap.add_argument("--max-wait", type=float, default=300.0,
                    help="wait, in all, up to this many seconds for other processes to leave the CPUs before "
                         "the timed measurements (default 300)")
    a = ap.parse_args()
    reps = a.repeats or (2 if a.quick else 9)
    warmups = 1 if a.quick else 2
    fs_reps = 3 if a.quick else 15
    n_cold = 1 if a.quick else 3
    n_cached = 2 if a.quick else 5
    t_start = time.perf_counter()
    report = {"machine": machine_info(), "settings": {"repeats": reps, "warmups": warmups, "fastsim_repeats": fs_reps,
                                                      "cold_runs": n_cold, "cached_runs": n_cached}}
    out = []
    P = out.append

    # ---- FASTSim environment ----------------------------------------------------------------------
    fs_py, t_install, cached_env = ensure_fastsim_env()
    report["fastsim_install_s"] = t_install

    tmp = Path(tempfile.mkdtemp(prefix="phevsim-bench-"))
    report["src_snapshot_sha1"] = snapshot_src(tmp)
    report["load_start"] = loadavg()
    quiet = Quiet(a.max_wait)
    busy0, own0, wall0 = *cpu_busy_s(), time.perf_counter()
    try:
        # ---- cold and cached start --------------------------------------------------------------
        cold, cached, cache = [], [], None
        fresh = iter(range(1000))

        def cold_start():
            nonlocal cache
            cache = tmp / f"cold{next(fresh)}"      # a new, empty cache folder for every attempt
            cache.mkdir()
            return first_result(cache)
        if not a.skip_cold:
            for i in range(n_cold):
                cold.append(quiet.measure("start-up", f"cold start {i + 1}/{n_cold} (empty NUMBA_CACHE_DIR: "
                                                      "compiles the kernel)", cold_start))
        else:
            cache = tmp / "cache"
            cache.mkdir()
            log("populating a bench cache (no timing)")
            first_result(cache)
        for i in range(n_cached):
            cached.append(quiet.measure("start-up", f"second process with the cache {i + 1}/{n_cached}",
                                        lambda: first_result(cache), attempts=3))
        report["cold"], report["cached"] = cold, cached

        # ---- warm -------------------------------------------------------------------------------
        warm = {}
        for cyc, soc0 in CYCLES:
            for dt, label in RATES:
                args = {"cycle": cyc, "dt": dt, "output_dt": max(dt, 0.1), "soc0": soc0, "warmup": warmups, "repeats": reps}
                warm[(cyc, dt)] = quiet.measure("warm", f"warm phevsim {cyc} {label} ({reps} runs after a warm-up)",
                                                lambda: phev("warm", args, cache), attempts=3)
        report["warm"] = {f"{c}@{dt}": r for (c, dt), r in warm.items()}

        # ---- the complete model beside the reference model ---------------------------------------
        pr = quiet.measure("warm", f"pttr and thesis E&EC 100 Hz interleaved ({reps} runs each)",
                           lambda: phev("presets", {"presets": ["pttr", "thesis"], "dt": 0.01, "repeats": reps},
                                        cache), attempts=3)
        report["presets"] = pr

        # ---- memory -----------------------------------------------------------------------------
        mem = []
        for out_dt in (0.1, 0.01, 1.0):
            log(f"memory: eec 100 Hz, output every {out_dt} s (fresh process)")
            mem.append(phev("memory", {"cycle": "eec", "dt": 0.01, "output_dt": out_dt, "soc0": 1.0}, cache))
        report["memory"] = mem

        # ---- FASTSim ----------------------------------------------------------------------------
        fs = quiet.measure("fastsim", f"FASTSim 3 timing ({fs_reps} runs after a warm-up per configuration)",
                           lambda: run_json([str(fs_py), str(FS_WORKER), "timing",
                                             json.dumps({"warmup": 2, "repeats": fs_reps})]), attempts=3)
        report["fastsim"] = fs

        # ---- physics cross-check ----------------------------------------------------------------
        log("physics cross-check: same chassis in both tools")
        chassis = phev("chassis", {"vehicle": "thesis"}, cache)
        xfs = run_json([str(fs_py), str(FS_WORKER), "crosscheck",
                        json.dumps({"chassis": chassis, "cycles": ["udds", "hwfet"]})])
        chassis.update(rho_fastsim=xfs["rho_kgpm3"], g_fastsim=xfs["g_mps2"])
        xph = phev("crosscheck", {"chassis": chassis, "cycles": ["udds", "hwfet"], "dt": 0.01}, cache)
        report["crosscheck"] = {"chassis": chassis, "fastsim": xfs, "phevsim": xph}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    busy1, own1 = cpu_busy_s()
    report["foreign_cpus"] = max(0.0, ((busy1 - busy0) - (own1 - own0)) / (time.perf_counter() - wall0))
    report["interference_cpus"] = {k: Interference.cpus(k) for k in Interference.seen}
    report["waited_s"] = quiet.waited
    report["retried"] = quiet.retried

    # =================================================================================================
    m = report["machine"]
    P("# phevsim benchmark report")
    P("")
    P(f"- machine: {m['cpu']}, {m['nproc']} CPUs ({m['threads_per_core']} thread/core), L2 {m['l2']}, "
      f"L3 {m['l3']}, {m['mem_total_mb']} MiB RAM, Linux {m['kernel']}")
    P(f"- software: Python {m['python']}, {m['versions']}, FASTSim {fs['fastsim_version']} (bench/.env)")
    P(f"- phevsim: commit {m['commit']}" + (f" + {m['src_dirty_files']} uncommitted file(s) under src/"
                                           if m["src_dirty_files"] else "")
      + f" (measured: a copy of src/ taken at the start, sha1 {report['src_snapshot_sha1']}); run {m['date']}")
    worst_sec = max((v for v in report["interference_cpus"].values() if v is not None), default=0.0)
    P(f"- other processes on the machine: 1-min load average {report['load_start']:.2f} at the start; during the "
      "timed measurements " + ", ".join(f"{k} {v:.2f}" for k, v in report["interference_cpus"].items())
      + f" CPUs on average (whole bench, waits included: {report['foreign_cpus']:.2f}); the bench waited "
      f"{report['waited_s']:.0f} s for quiet moments and repeated {report['retried']} disturbed measurement(s)"
      + ("  ** other work was running: timings are disturbed **" if worst_sec > DISTURBED_CPUS else ""))
    P(f"- figures: median (min-max) of {reps} runs after {warmups} warm-up(s) (phevsim), {fs_reps} after 2 (FASTSim); "
      f"cold: {len(cold)} fresh processes with an empty NUMBA_CACHE_DIR; cached: {len(cached)} processes")
    P("- FASTSim environment: " + ("already installed" if cached_env else f"installed in {t_install:.1f} s"))
    P("")

    P("## phevsim, warm (compiled), one `phevsim.simulate` call, output every 0.1 s" + note("warm"))
    P("")
    rows = []
    for cyc, soc0 in CYCLES:
        for dt, label in RATES:
            r = warm[(cyc, dt)]
            n = r["n_steps"]
            wall = stats([s["wall_s"] for s in r["samples"]])
            kern = stats([s["kernel_s"] for s in r["samples"]])
            ovh = stats([s["wall_s"] - s["kernel_s"] for s in r["samples"]])
            rows.append([cyc + (" (soc0 1.0)" if soc0 else ""), label, f"{n:,}", fmt(wall, 1e3, 1),
                         fmt(wall, 1e6 / n, 3), fmt(kern, 1e6 / n, 3), fmt(ovh, 1e3, 1),
                         f"{r['duration_s'] / wall['median']:,.0f}", f"{r['rss_peak_mb']:.0f}"])
    P(table(["cycle", "rate", "steps", "wall ms", "µs/step", "kernel µs/step", "outside kernel ms",
             "sim s / wall s", "peak RSS MB"], rows))
    P("")
    P("`wall` is the whole call (vehicle packing, cycle resampling, compiled loop, DataFrame, summary and "
      "audit); `kernel` is the compiled loop alone; peak RSS is the whole process (interpreter, numpy, "
      "pandas, numba/LLVM, the loaded kernel) after the warm-up and the timed runs.")
    P("")

    # phases
    P("### Where the time of a warm call goes (median ms)")
    P("")
    phase_names = ["build", "resample", "kernel", "dataframe", "summary_audit", "other"]
    prow = []
    for key in [("udds", 0.1), ("udds", 0.01), ("eec", 0.1), ("eec", 0.01)]:
        r = warm[key]
        prow.append([f"{key[0]} {dict(RATES)[key[1]]}"] +
                    [f"{statistics.median(s[p + '_s'] for s in r['samples']) * 1e3:.2f}" for p in phase_names])
    P(table(["run", "pack vehicle", "resample cycle", "kernel", "DataFrame", "summary+audit", "rest"], prow))
    P("")
    P("`rest`: output allocation (np.zeros), the first-row vstack, integer-column casts and speed_mph columns.")
    P("")

    P("## phevsim start-up: time to the first result (UDDS, 100 Hz) from process start" + note("start-up"))
    P("")
    srows = []
    if cold:
        srows.append(["cold: empty NUMBA_CACHE_DIR (compile)", fmt(stats([c["to_first_result_s"] for c in cold]), 1, 2),
                      fmt(stats([c["import_s"] for c in cold]), 1, 2),
                      fmt(stats([c["first_simulate_s"] for c in cold]), 1, 2),
                      f"{statistics.median(c['rss_peak_mb'] for c in cold):.0f}"])
    srows.append(["second process, cache filled", fmt(stats([c["to_first_result_s"] for c in cached]), 1, 2),
                  fmt(stats([c["import_s"] for c in cached]), 1, 2),
                  fmt(stats([c["first_simulate_s"] for c in cached]), 1, 2),
                  f"{statistics.median(c['rss_peak_mb'] for c in cached):.0f}"])
    P(table(["process", "to first result s", "import phevsim s", "first simulate s", "peak RSS MB"], srows))
    P("")

    P("## Memory: full E&EC event (eec, soc0 1.0) at 100 Hz, fresh process each")
    P("")
    mrows = []
    for r in mem:
        mrows.append([f"{r['output_dt']} s ({1 / r['output_dt']:.0f} Hz)", f"{r['rows']:,}", r["channels"],
                      f"{r['out_array_mb']:.0f}", f"{r['dataframe_mb']:.0f}", f"{r['rss_import_mb']:.0f}",
                      f"{r['rss_peak_mb']:.0f}"])
    P(table(["output every", "rows", "kernel channels", "output array MB", "DataFrame MB",
             "RSS after import MB", "peak RSS MB"], mrows))
    P("")

    P("## FASTSim 3 at its native 1 Hz: `SimDrive(veh, cyc)` + `run()`" + note("fastsim"))
    P("")
    frows = []
    fsd = {}
    for r in fs["results"]:
        s = stats(r["samples"])
        fsd[(r["vehicle"], r["cycle"], r["save_interval"])] = s
        frows.append([r["vehicle_name"], r["cycle"], "off (None)" if r["save_interval"] is None else "on (1)",
                      f"{r['n_steps']:,}", fmt(s, 1e3, 2), fmt(s, 1e6 / r["n_steps"], 2),
                      f"{r['duration_s'] / s['median']:,.0f}",
                      "" if r["soc_balance_iterations"] is None else r["soc_balance_iterations"]])
    P(table(["vehicle", "cycle", "save_interval", "steps", "wall ms", "µs/step", "sim s / wall s",
             "SOC-balance passes"], frows))
    P("")
    P("FASTSim's `run()` on an HEV repeats the cycle until the battery is charge-balanced (the passes "
      "column); the conventional Fusion runs once.")
    P("")

    P("## Ratio phevsim / FASTSim, whole-cycle wall time (< 1: phevsim faster)")
    P("")
    rrows = []
    ratios = {}
    for r in fs["results"]:
        key = (r["vehicle"], r["cycle"], r["save_interval"])
        f = fsd[key]["median"]
        r10 = statistics.median(s["wall_s"] for s in warm[(r["cycle"], 0.1)]["samples"]) / f
        r100 = statistics.median(s["wall_s"] for s in warm[(r["cycle"], 0.01)]["samples"]) / f
        ratios[key] = (r10, r100)
        rrows.append([r["vehicle_name"], r["cycle"], "off" if r["save_interval"] is None else "on",
                      f"{f * 1e3:.2f}", f"{r10:.2f}", f"{r100:.2f}"])
    P(table(["FASTSim vehicle", "cycle", "save_interval", "FASTSim ms", "phevsim 10 Hz / FASTSim",
             "phevsim 100 Hz / FASTSim"], rrows))
    P("")

    # ---- cross-check
    xc = report["crosscheck"]
    ch = xc["chassis"]
    P("## Physics cross-check: positive tractive energy at the wheels, Wh/km, same chassis")
    P("")
    P(f"Chassis given to both (phevsim `thesis` values): mass {ch['mass_kg']:.0f} kg, Cd {ch['drag_coefficient']}, "
      f"A {ch['frontal_area_m2']} m², Cd·A {ch['drag_coefficient'] * ch['frontal_area_m2']:.4f} m², "
      f"μ_roll {ch['rolling_coefficient']}, {ch['wheels']} wheels × {ch['wheel_inertia_kgm2']} kg·m², "
      f"radius {ch['radius_m']} m (phevsim: both axles), no trailer. FASTSim's air density "
      f"{ch['rho_fastsim']:.4f} kg/m³ and gravity {ch['g_fastsim']:.4f} m/s² (recovered from its own "
      f"history; fixed in FASTSim) are given to phevsim too (its defaults: {ch['air_density_kgpm3']}, "
      f"{ch['gravity_mps2']}). FASTSim carrier: 2012 Fusion (conventional) with that chassis, trace met "
      f"exactly. phevsim at 100 Hz; reference = FASTSim's road-load formula integrated by this script "
      f"with m_eff = m + n·J/r² = {xph['m_eff_reference']:.1f} kg.")
    P("")
    xrows = []
    lines = [("FASTSim 3 (schedule, 1 Hz)", lambda c: xfs["cycles"][c]["pos_wh_per_km"]),
             ("reference, schedule at 1 Hz", lambda c: xph["cycles"][c]["schedule_1hz"]),
             ("reference, schedule interpolated at 100 Hz", lambda c: xph["cycles"][c]["schedule_fine"]),
             ("reference, phevsim's driven trace at 100 Hz", lambda c: xph["cycles"][c]["driven_fine"]),
             ("phevsim, driveline inertia set to 0 (m_eff as FASTSim)", lambda c: xph["cycles"][c]["phevsim_zero_inertia"]),
             ("phevsim thesis driveline (engine/gearbox/motor/gears reflected)", lambda c: xph["cycles"][c]["phevsim"])]
    xcyc = ["udds", "hwfet"]
    for name, fn in lines:
        row = [name]
        for c in xcyc:
            base = xfs["cycles"][c]["pos_wh_per_km"]
            v = fn(c)
            row += [f"{v:.2f}", f"{100 * (v / base - 1):+.2f}"]
        xrows.append(row)
    P(table(["", "UDDS", "Δ vs FASTSim %", "HWFET", "Δ vs FASTSim %"], xrows))
    P("")
    xpass = {}
    for c in xcyc:
        r = xph["cycles"][c]
        base = xfs["cycles"][c]["pos_wh_per_km"]
        d = 100 * (r["phevsim"] / base - 1)
        xpass[c] = abs(d) <= CROSSCHECK_TOL_PCT
        P(f"- {c.upper()}: phevsim {r['phevsim']:.2f} vs FASTSim {base:.2f} Wh/km ({d:+.2f} %); "
          f"of which 1 Hz → 100 Hz integration {100 * (r['schedule_fine'] / r['schedule_1hz'] - 1):+.2f} %, "
          f"driver-model trace vs schedule {100 * (r['driven_fine'] / r['schedule_fine'] - 1):+.2f} %, "
          f"phevsim's force booking vs the reference {100 * (r['phevsim_zero_inertia'] / r['driven_fine'] - 1):+.2f} %, "
          f"driveline inertia {100 * (r['phevsim'] / r['phevsim_zero_inertia'] - 1):+.2f} % "
          f"(phevsim m_eff {r['phevsim_m_eff_min']:.0f}-{r['phevsim_m_eff_max']:.0f} kg over the run); "
          f"distance driven {r['phevsim_km']:.3f} vs {xfs['cycles'][c]['distance_km']:.3f} km, "
          f"mean |v - v_target| {r['mean_abs_speed_error_mph']:.3f} mph, mean v - v_target "
          f"{r['mean_signed_speed_error_mps']:+.3f} m/s")
    P("")
    P("What each road-load term contributes to the positive tractive energy (reference formula, Wh/km, over "
      "the steps with positive power), schedule vs phevsim's driven trace, both at 100 Hz:")
    P("")
    trows = []
    for c in xcyc:
        r = xph["cycles"][c]
        for name, d in (("schedule", r["schedule_fine_terms"]), ("driven", r["driven_terms"])):
            trows.append([c.upper(), name, f"{d['wh_per_km']:.2f}", f"{d['inertia']:.2f}", f"{d['aero']:.2f}",
                          f"{d['rolling']:.2f}", f"{100 * d['positive_time_share']:.1f}", f"{d['km']:.3f}"])
    P(table(["cycle", "trace", "positive total", "inertia (m_eff·a·v)", "aero", "rolling",
             "time with P > 0 %", "km"], trows))
    P("")

    # ---- design studies (bench/study_bench.py: its own processes and clusters)
    log("design studies: per-sample cost and samples/s at 1 and 2 workers (bench/study_bench.py)")
    sp = subprocess.run([sys.executable, str(HERE / "study_bench.py"), "--json"] + (["--quick"] if a.quick else []),
                        capture_output=True, text=True, timeout=3600)
    study = json.loads(sp.stdout.strip().splitlines()[-1]) if sp.returncode == 0 else None
    report["studies"] = study
    P("## Design studies (`phevsim study`, bench/study_bench.py)")
    P("")
    P("```")
    P("\n".join(sp.stdout.strip().splitlines()[:-1]) if study else f"study bench failed:\n{sp.stderr[-2000:]}")
    P("```")
    P("")

    # ---- targets
    P("## Targets")
    P("")
    tl = []

    def target(ok, text):
        tl.append(ok)
        P(f"{'PASS' if ok else 'FAIL'}  {text}")
    worst = max(((c, statistics.median(s["wall_s"] for s in warm[(c, 0.01)]["samples"]) / warm[(c, 0.01)]["n_steps"] * 1e6,
                  min(s["wall_s"] for s in warm[(c, 0.01)]["samples"]) / warm[(c, 0.01)]["n_steps"] * 1e6)
                 for c, _ in CYCLES), key=lambda x: x[1])
    worst_k = max(statistics.median(s["kernel_s"] for s in warm[(c, 0.01)]["samples"]) / warm[(c, 0.01)]["n_steps"] * 1e6
                  for c, _ in CYCLES)
    target(worst[1] <= TARGET_US_PER_STEP,
           f"warm 100 Hz ≤ {TARGET_US_PER_STEP} µs/step (whole call, worst of the 4 cycles): median {worst[1]:.3f} "
           f"µs/step ({worst[0]}; its fastest run {worst[2]:.3f}); compiled loop alone: worst median {worst_k:.3f} µs/step")
    eec = statistics.median(s["wall_s"] for s in warm[("eec", 0.01)]["samples"])
    eec_min = min(s["wall_s"] for s in warm[("eec", 0.01)]["samples"])
    target(eec <= TARGET_EEC_S, f"E&EC at 100 Hz warm ≤ {TARGET_EEC_S} s: median {eec:.3f} s, fastest run "
                                f"{eec_min:.3f} s ({warm[('eec', 0.01)]['n_steps']:,} steps)")
    r_off, r_on = ratios[("prius", "udds", None)][0], ratios[("prius", "udds", 1)][0]
    target(max(r_off, r_on) <= TARGET_RATIO,
           f"phevsim UDDS 10 Hz / FASTSim Prius UDDS 1 Hz ≤ {TARGET_RATIO}: {r_off:.2f} (save_interval off), "
           f"{r_on:.2f} (on)")
    if cold:
        cmed = statistics.median(c["to_first_result_s"] for c in cold)
        target(cmed <= TARGET_COLD_S, f"cold start (compile) to first result ≤ {TARGET_COLD_S:.0f} s: {cmed:.1f} s")
    else:
        P("SKIP  cold start (--skip-cold)")
    cm = statistics.median(c["to_first_result_s"] for c in cached)
    target(cm <= TARGET_CACHED_S, f"second process with the cache to first result ≤ {TARGET_CACHED_S:.0f} s: {cm:.2f} s")
    pp = report["presets"]["presets"]
    p_cpu, t_cpu = statistics.median(pp["pttr"]["cpu_s"]), statistics.median(pp["thesis"]["cpu_s"])
    target(p_cpu / t_cpu <= TARGET_PTTR_RATIO,
           f"pttr's E&EC at 100 Hz ≤ {TARGET_PTTR_RATIO} × thesis's (interleaved, CPU time, median of {len(pp['pttr']['cpu_s'])}): "
           f"{p_cpu:.3f} s / {t_cpu:.3f} s = {p_cpu / t_cpu:.2f} (wall {statistics.median(pp['pttr']['wall_s']):.3f} / "
           f"{statistics.median(pp['thesis']['wall_s']):.3f} s)")
    m01 = next(r for r in mem if r["output_dt"] == 0.1)
    target(m01["rss_peak_mb"] <= TARGET_RSS_MB,
           f"E&EC 100 Hz with 10 Hz output ≤ {TARGET_RSS_MB:.0f} MB peak RSS: {m01['rss_peak_mb']:.0f} MB")
    if study:
        ov = study["overhead"]["study sample (summary only, cached)"]["outside_ms"]
        target(ov <= 2.0, f"study sample (UDDS, dt 0.1 s, summary only) outside the compiled loop ≤ 2 ms: {ov:.2f} ms")
        for k in ("udds", "eec"):
            target(study[k]["ratio"] >= 1.8, f"{k.upper()} study, 2 workers ≥ 1.8 × 1 worker: {study[k]['ratio']:.2f} "
                   f"(the machine's own 2-process ratio then: {study['machine']['ratio']:.2f})")
    for c in xcyc:
        d = 100 * (xph["cycles"][c]["phevsim"] / xfs["cycles"][c]["pos_wh_per_km"] - 1)
        P(f"{'OK  ' if xpass[c] else 'NOTE'}  cross-check {c.upper()} positive tractive Wh/km within "
          f"±{CROSSCHECK_TOL_PCT:.0f} % of FASTSim: {d:+.2f} %" + ("" if xpass[c] else " (explained in docs/performance.md)"))
    P("")
    total = time.perf_counter() - t_start
    P(f"{sum(tl)} of {len(tl)} targets met; bench wall time {total:.0f} s"
      + (" (includes the FASTSim install)" if not cached_env else ""))
    report["total_s"] = total
    report["targets_met"] = [sum(tl), len(tl)]

    text = "\n".join(out)
    print(text)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "latest.txt").write_text(text + "\n")
    (RESULTS / "latest.json").write_text(json.dumps(report, indent=1, default=str) + "\n")
    log(f"wrote {(RESULTS / 'latest.txt').relative_to(ROOT)} and latest.json")
    if a.strict and sum(tl) < len(tl):
        sys.exit(1)


if __name__ == "__main__":
    main()
