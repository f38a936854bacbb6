"""Where the compiled loop spends its time (optional; not part of `make bench`).

    python bench/profile_kernel.py [--vehicle thesis] [--cycle eec] [--repeats 3] [--skip-variants] [--skip-leaves]

numba has no line profiler, so this script answers the question two ways, both without touching src/:

1. Compiler variants: the whole kernel is compiled again with other numba options than the shipped ones
   (``phevsim.core.jit.OPTIONS``): numba's reference counting on (``_nrt=True``, which the loop does
   without), ``error_model`` 'python' instead of 'numpy' (a zero-division check at every float division),
   ``fastmath``, ``inline='always'`` (numba-level inlining, everywhere or in a few modules), by
   swapping the decorator in ``phevsim.core.jit`` before phevsim is imported, each in a fresh process
   with an empty cache. Reports the kernel time, the compile time and how far the summary moved.
2. Leaf costs: each component function the loop calls, timed alone in a compiled loop over the
   operating points of a recorded run (ns per call, less an empty loop), times the number of calls
   per step the kernel makes. In isolation there is no inlining across calls, so this ranks the hot
   spots rather than adding up exactly to the kernel time.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

VARIANTS = {
    "default (phevsim.core.jit.OPTIONS: error_model='numpy', no NRT)": {},
    "with numba's reference counting (_nrt=True)": {"_nrt": True},
    "error_model='python'": {"error_model": "python"},
    "fastmath=True": {"fastmath": True},
    "error_model='numpy' + fastmath": {"error_model": "numpy", "fastmath": True},
    "inline='always' (numba IR inlining), every function": {"inline": "always"},
    "error_model='numpy' + inline='always'": {"error_model": "numpy", "inline": "always"},
    # inlining only where the leaf costs point: the controller and the battery, and the table look-ups
    "inline='always' in controller, battery, interp only": {"inline": "always",
                                                            "only_modules": ["controller", "battery", "interp"]},
    "error_model='numpy' + that partial inlining": {"error_model": "numpy", "inline": "always",
                                                    "only_modules": ["controller", "battery", "interp"]},
}


# ---------------------------------------------------------------------------------------------------
def _import_phevsim_with(options):
    """Import phevsim with ``phevsim.core.jit.kernel`` compiling with extra numba options."""
    import importlib.util
    path = Path(importlib.util.find_spec("phevsim").submodule_search_locations[0])   # not executed
    spec = importlib.util.spec_from_file_location("phevsim.core.jit", path / "jit.py")
    jit = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(jit)
    from numba import njit
    options = dict(options)
    only = options.pop("only_modules", None)
    inline = options.pop("inline", None)

    def kernel(fn):
        opts = dict(options)
        mod = fn.__module__.rsplit(".", 1)[-1]
        if inline and (only is None or mod in only):
            opts["inline"] = inline
        return njit(**{**jit.OPTIONS, **opts})(fn)
    jit.kernel = kernel
    sys.modules["phevsim.core.jit"] = jit
    import phevsim
    return phevsim


def variant_worker(options, cycle, repeats, vehicle="thesis"):
    import time as _t
    t0 = _t.perf_counter()
    phevsim = _import_phevsim_with(options)
    sim = sys.modules["phevsim.core.simulate"]
    real_run = sim.kernel.run
    spent = [0.0]

    class K:
        def __getattr__(self, n):
            return getattr(sys.modules["phevsim.core.kernel"], n)

        def run(self, *a):
            t = _t.perf_counter()
            r = real_run(*a)
            spent[0] += _t.perf_counter() - t
            return r
    sim.kernel = K()
    soc0 = 1.0 if cycle == "eec" else None
    cyc = phevsim.load_cycle(cycle)
    veh = phevsim.load_vehicle(vehicle)
    first = phevsim.simulate(veh, cyc, dt_s=0.01, output_dt_s=0.1, soc0=soc0)
    t_first = _t.perf_counter() - t0
    walls, kern = [], []
    for _ in range(repeats):
        spent[0] = 0.0
        t = _t.perf_counter()
        res = phevsim.simulate(veh, cyc, dt_s=0.01, output_dt_s=0.1, soc0=soc0)
        walls.append(_t.perf_counter() - t)
        kern.append(spent[0])
    keys = ["fuel_kg", "battery_net_kwh", "distance_km", "positive_tractive_wh_per_km", "audit_residual_pct"]
    print(json.dumps({"walls": walls, "kernel": kern, "compile_and_first_s": t_first,
                      "n_steps": int(round(cyc.duration_s / 0.01)),
                      "summary": {k: res.summary[k] for k in keys},
                      "first_equal": all(first.summary[k] == res.summary[k] for k in keys)}))


def run_variants(cycle, repeats, vehicle="thesis"):
    rows, base = [], None
    for name, opts in VARIANTS.items():
        with tempfile.TemporaryDirectory(prefix="phevsim-prof-") as cache:
            print(f"  compiling and timing: {name}", file=sys.stderr, flush=True)
            p = subprocess.run([sys.executable, __file__, "--variant-worker", json.dumps(opts), "--cycle", cycle,
                                "--repeats", str(repeats), "--vehicle", vehicle], capture_output=True, text=True,
                               env=dict(os.environ, NUMBA_CACHE_DIR=cache), timeout=600)
            if p.returncode != 0:
                rows.append((name, None, p.stderr.strip().splitlines()[-1:]))
                continue
            r = json.loads(p.stdout.strip().splitlines()[-1])
            base = base or r
            rows.append((name, r, None))
    print(f"\n## Compiler variants: whole kernel, {vehicle} on {cycle} at 100 Hz, median of {repeats}\n")
    print("| variant | kernel s | µs/step | vs default | compile + first s | summary change vs default |")
    print("|---|---|---|---|---|---|")
    for name, r, err in rows:
        if r is None:
            print(f"| {name} | failed: {err} | | | | |")
            continue
        k = statistics.median(r["kernel"])
        kb = statistics.median(base["kernel"])
        diffs = []
        for key, v in r["summary"].items():
            b = base["summary"][key]
            if v != b:
                diffs.append(f"{key} {b:.6g}→{v:.6g}")
        print(f"| {name} | {k:.3f} | {k / r['n_steps'] * 1e6:.3f} | {100 * (k / kb - 1):+.1f} % | "
              f"{r['compile_and_first_s']:.1f} | {'; '.join(diffs) if diffs else 'identical'} |")


# ---------------------------------------------------------------------------------------------------
def run_leaves(cycle, vehicle="thesis"):
    import numpy as np
    from numba import njit
    import phevsim
    from phevsim.core import plugin
    from phevsim.components import battery, brakes, chassis, controller, driver, engine, inverter, motor, thermal
    from phevsim.components import transmission
    from phevsim.core.interp import lookup1
    from phevsim.vehicle.pack import build

    cfg = phevsim.load_vehicle(vehicle)
    veh = build(cfg)
    cyc = phevsim.load_cycle(cycle)
    soc0 = 1.0 if cycle == "eec" else 0.9
    print(f"  recording the operating points: {cycle} at 100 Hz, every step", file=sys.stderr, flush=True)
    ts = phevsim.simulate(cfg, cyc, dt_s=0.01, output_dt_s=0.01, soc0=soc0).timeseries.iloc[1:]
    n = len(ts)
    rpm = 2.0 * np.pi / 60.0
    col = lambda c: np.ascontiguousarray(ts[c].to_numpy(dtype=float))  # noqa: E731
    t = col("time_s")
    v = col("speed_mps")
    grade = col("grade")
    w_e = col("engine_speed_rpm") * rpm
    t_e = col("engine_torque_nm")
    w_m = col("motor_speed_rpm") * rpm
    t_m = col("motor_torque_nm")
    p_el = col("motor_elec_power_kw") * 1e3
    p_dc = col("inverter_dc_power_kw") * 1e3
    soc = col("soc")
    i_b = -col("battery_current_a")
    accel = col("accel_pedal")
    brake = col("brake_pedal")
    gear = np.ascontiguousarray(ts["gear"].to_numpy(dtype=np.int64))
    mode = np.ascontiguousarray(ts["mode"].to_numpy(dtype=np.int64))
    key = np.ascontiguousarray(ts["key"].to_numpy(dtype=np.int64))
    vt = col("target_speed_mps")
    q_m = np.maximum(p_el - t_m * w_m, 0.0)
    q_i = np.maximum(p_dc - p_el, 0.0)
    c_speed = np.ascontiguousarray(cyc.speed_mps, float)
    cyc_dt = float(cyc.time_s[1] - cyc.time_s[0])
    dt = 0.01
    engine_on = w_e > 0.0
    w_tr_out = v / veh.wheels.front_radius_m * veh.front_differential.ratio
    share_on = float(np.mean(engine_on))

    @njit
    def empty(xs):
        s = 0.0
        for i in range(xs.shape[0]):
            s += xs[i]
        return s

    @njit
    def l_lookup(xs):
        s = 0.0
        for i in range(xs.shape[0]):
            s += lookup1(0.0, cyc_dt, c_speed, xs[i])
        return s

    @njit
    def l_derate(th, st, xs):
        s = 0.0
        for i in range(xs.shape[0]):
            st[0] = 20.0 + xs[i]
            s += thermal.derate(th, st)
        return s

    @njit
    def l_driver(dr, st, vt, v, dt):
        s = 0.0
        for i in range(vt.shape[0]):
            a, b = driver.step(dr, st, vt[i], vt[i], v[i], dt)
            s += a - b
        return s

    @njit
    def l_mode(ct, st, soc, t, v):
        s = 0.0
        for i in range(soc.shape[0]):
            s += controller.update_mode(ct, st, soc[i], t[i], v[i])
        return s

    @njit
    def l_sport(ct, st, accel, v, t, key):
        s = 0.0
        for i in range(v.shape[0]):
            s += 1.0 if controller.update_sport(ct, st, accel[i], v[i], t[i], key[i]) else 0.0
        return s

    @njit
    def l_gear(tr, gear, on, v, accel, w):
        s = 0
        for i in range(v.shape[0]):
            s += transmission.select_gear(tr, gear[i], 10.0, on[i], v[i], accel[i], w[i])
        return s

    @njit
    def l_split(vh, st, ci, co, mode, accel, brake, v, soc, key, gear, w_e, w_m):
        s = 0.0
        i = ci[0]
        o = co[0]
        for k in range(v.shape[0]):   # the inputs the controller step fills, then the shipped controller
            a, b = controller.limits(vh, soc[k], key[k], w_m[k], w_m[k], True, 1.0)
            i.mode = mode[k]
            i.accel_pedal = accel[k]
            i.brake_pedal = brake[k]
            i.speed_mps = v[k]
            i.soc = soc[k]
            i.key = key[k]
            i.shifter = 4
            i.gear = gear[k]
            i.engine_speed_radps = w_e[k]
            i.motor_speed_radps = w_m[k]
            i.motor_available = 1
            i.motor_max_torque_nm = a
            i.motor_min_torque_nm = -b
            i.engine_max_torque_nm = engine.max_torque(vh.engine, w_e[k]) if gear[k] > 0 else 0.0
            i.brake_force_demand_n = brakes.demand_force(vh.brakes, brake[k])
            controller.control(vh, i, o, st)
            s += o.engine_torque_nm + o.motor_torque_nm + o.friction_brake_n
        return s

    @njit
    def l_limits(vh, soc, w_m):
        s = 0.0
        mo, inv, ba, dc = vh.motor, vh.inverter, vh.battery, vh.dcdc
        for i in range(w_m.shape[0]):
            a, b = controller.motor_torque_limits(mo, inv, ba, dc, soc[i], w_m[i], 300.0, 1.0)
            s += a + b
        return s

    @njit
    def l_plim(ba, soc):
        s = 0.0
        for i in range(soc.shape[0]):
            a, b = battery.power_limits(ba, soc[i])
            s += a + b
        return s

    @njit
    def l_eng_max(en, w):
        s = 0.0
        for i in range(w.shape[0]):
            s += engine.max_torque(en, w[i])
        return s

    @njit
    def l_eng_min(en, w):
        s = 0.0
        for i in range(w.shape[0]):
            s += engine.min_torque(en, w[i])
        return s

    @njit
    def l_mot_max(mo, w):
        s = 0.0
        for i in range(w.shape[0]):
            s += motor.max_torque(mo, w[i])
        return s

    @njit
    def l_road(ch, v, g):
        s = 0.0
        for i in range(v.shape[0]):
            a, b, c = chassis.road_load(ch, v[i], g[i])
            s += a + b + c
        return s

    @njit
    def l_chstep(v, f, dt):
        s = 0.0
        for i in range(v.shape[0]):
            a, b = chassis.step(2300.0, v[i], f[i], 300.0, dt)
            s += a + b
        return s

    @njit
    def l_fuel(en, w, tq):
        s = 0.0
        for i in range(w.shape[0]):
            s += engine.fuel_rate(en, w[i], tq[i])
        return s

    @njit
    def l_elec(mo, w, tq):
        s = 0.0
        for i in range(w.shape[0]):
            s += motor.electrical_power(mo, w[i], tq[i])
        return s

    @njit
    def l_dc(inv, p):
        s = 0.0
        for i in range(p.shape[0]):
            s += inverter.dc_power(inv, p[i])
        return s

    @njit
    def l_bcur(ba, soc, p):
        s = 0.0
        for i in range(p.shape[0]):
            a, c = battery.current(ba, soc[i], p[i])
            s += a
        return s

    @njit
    def l_bvolt(ba, soc, i_b):
        s = 0.0
        for i in range(soc.shape[0]):
            s += battery.terminal_voltage(ba, soc[i], i_b[i])
        return s

    @njit
    def l_bloss(ba, soc, i_b):
        s = 0.0
        for i in range(soc.shape[0]):
            s += battery.loss_power(ba, soc[i], i_b[i])
        return s

    @njit
    def l_bocv(ba, soc):
        s = 0.0
        for i in range(soc.shape[0]):
            s += battery.ocv(ba, soc[i])
        return s

    @njit
    def l_bsoc(ba, i_b):
        s = 0.0
        for i in range(i_b.shape[0]):
            s += battery.soc_rate(ba, i_b[i])
        return s

    @njit
    def l_thstep(th, st, qm, qi, dt):
        s = 0.0
        for i in range(qm.shape[0]):
            s += thermal.step(th, st, qm[i], qi[i], True, dt)
        return s

    th_s = thermal.initial_state(veh.thermal, cfg.thermal.initial_c)
    f_net = np.ascontiguousarray((t_m * 0.0) + 500.0 * (accel - brake))
    cases = [
        # name, calls per step, function, args
        ("cycle look-up (lookup1: target, target ahead, grade)", 3.0, l_lookup, (t,)),
        ("thermal.derate", 1.0, l_derate, (veh.thermal, th_s.copy(), soc)),
        ("driver.step", 1.0, l_driver, (veh.driver, driver.initial_state(), vt, v, dt)),
        ("controller.update_mode", 1.0, l_mode, (veh.controller, controller.initial_state(veh.controller, soc0),
                                                 soc, t, v)),
        ("controller.update_sport", 1.0, l_sport, (veh.controller, controller.initial_state(veh.controller, soc0),
                                                   accel, v, t, key)),
        ("transmission.select_gear", 1.0, l_gear, (veh.transmission, gear, engine_on, v, accel, w_tr_out)),
        ("controller step (controller.limits, the inputs, controller.control)", 1.0, l_split,
         (veh, controller.initial_state(veh.controller, soc0), *plugin.records()[:2], mode, accel, brake, v, soc, key,
          gear, w_e, w_m)),
        ("  controller.motor_torque_limits (battery-limited torque search, both directions)", 1.0, l_limits,
         (veh, soc, w_m)),
        ("  battery.power_limits (called by motor_torque_limits)", 1.0, l_plim, (veh.battery, soc)),
        ("engine.max_torque", share_on, l_eng_max, (veh.engine, w_e)),
        ("engine.min_torque", share_on, l_eng_min, (veh.engine, w_e)),
        ("motor.max_torque (math.pow above base speed)", 1.0, l_mot_max, (veh.motor, w_m)),
        ("chassis.road_load (atan, cos, sin)", 1.0, l_road, (veh.chassis, v, grade)),
        ("chassis.step", 1.0, l_chstep, (v, f_net, dt)),
        ("engine.fuel_rate (lookup2)", share_on, l_fuel, (veh.engine, w_e, t_e)),
        ("motor.electrical_power (lookup2)", 1.0, l_elec, (veh.motor, w_m, t_m)),
        ("inverter.dc_power", 1.0, l_dc, (veh.inverter, p_el)),
        ("battery.current (limits, sqrt)", 1.0, l_bcur, (veh.battery, soc, p_dc)),
        ("battery.terminal_voltage", 1.0, l_bvolt, (veh.battery, soc, i_b)),
        ("battery.loss_power", 1.0, l_bloss, (veh.battery, soc, i_b)),
        ("battery.ocv", 1.0, l_bocv, (veh.battery, soc)),
        ("battery.soc_rate", 1.0, l_bsoc, (veh.battery, i_b)),
        ("thermal.step", 1.0, l_thstep, (veh.thermal, th_s.copy(), q_m, q_i, dt)),
    ]

    def timeit(fn, args, reps=5):
        fn(*[a[:10] if isinstance(a, np.ndarray) and a.shape[0] == n else a for a in args])   # compile
        best = []
        for _ in range(reps):
            t0 = time.perf_counter()
            fn(*args)
            best.append(time.perf_counter() - t0)
        return statistics.median(best)

    print("  timing the leaf functions", file=sys.stderr, flush=True)
    t_empty = timeit(empty, (t,))
    rows = []
    for name, per_step, fn, args in cases:
        try:
            tt = timeit(fn, args)
        except Exception as e:   # noqa: BLE001  (a signature changed under us: report and go on)
            rows.append((name, per_step, None, str(e).splitlines()[0][:80]))
            continue
        rows.append((name, per_step, max(tt - t_empty, 0.0) / n * 1e9, None))
    rows.sort(key=lambda r: -(r[2] or 0.0) * r[1])
    total = sum((r[2] or 0.0) * r[1] for r in rows if not r[0].startswith("  "))
    print(f"\n## Leaf costs: {cycle} operating points ({n:,} steps), ns per call less an empty loop "
          f"({t_empty / n * 1e9:.2f} ns)\n")
    print("| function | ns/call | calls/step | ns/step | share of the leaf sum |")
    print("|---|---|---|---|---|")
    for name, per_step, ns, err in rows:
        if ns is None:
            print(f"| {name} | failed: {err} | | | |")
            continue
        print(f"| {name.strip()}{' (part of the controller step)' if name.startswith('  ') else ''} | {ns:.1f} | {per_step:.2f} | "
              f"{ns * per_step:.1f} | {100 * ns * per_step / total:.0f} % |")
    print(f"\nsum of the top-level leaves: {total:.0f} ns/step (engine on {100 * share_on:.0f} % of the steps); "
          "rows marked 'part of the controller step' are inside it and not added again")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="thesis", help="the preset (or vehicle file) to profile")
    ap.add_argument("--cycle", default="eec")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-variants", action="store_true")
    ap.add_argument("--skip-leaves", action="store_true")
    ap.add_argument("--variant-worker", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.variant_worker is not None:
        variant_worker(json.loads(a.variant_worker), a.cycle, a.repeats, a.vehicle)
        return
    if not a.skip_variants:
        run_variants(a.cycle, a.repeats, a.vehicle)
    if not a.skip_leaves:
        run_leaves(a.cycle, a.vehicle)


if __name__ == "__main__":
    main()
