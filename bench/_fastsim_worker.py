"""FASTSim 3 measurements, run with the interpreter of bench/.env (its own venv) by bench/run_bench.py.

    bench/.env/bin/python bench/_fastsim_worker.py MODE 'JSON-ARGS'

prints one JSON object on its last stdout line. Modes:

- ``timing``: for each shipped vehicle and cycle, ``save_interval`` off (None) and on (1): a warm-up,
  then ``repeats`` timed whole-cycle runs: ``SimDrive(veh, cyc)`` + ``run()`` (``run`` is FASTSim's
  default entry point; for an HEV it repeats the cycle until the battery is charge-balanced).
- ``crosscheck``: the 2012 Fusion (conventional: no SOC iteration, ample power to meet the trace)
  given phevsim's chassis; the positive part of its tractive power ``pwr_tractive`` integrated over
  the cycle, per km; and the air density and gravity FASTSim used (recovered from its own history).
"""
import json
import resource
import sys
import time

import numpy as np
import fastsim as fsim

VEHICLES = {"prius": "2016_TOYOTA_Prius_Two.yaml", "fusion": "2012_Ford_Fusion.yaml"}
CYCLES = {"udds": "udds.csv", "hwfet": "hwfet.csv"}


def emit(obj):
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def _hev_iters(sd):
    pt = sd.to_dict()["veh"]["pt_type"]
    hev = pt.get("HEV")
    return int(hev["soc_bal_iters"]) if hev and hev.get("soc_bal_iters") is not None else None


def mode_timing(args):
    out = []
    for vkey in args.get("vehicles", list(VEHICLES)):
        for ckey in args.get("cycles", list(CYCLES)):
            cyc = fsim.Cycle.from_resource(CYCLES[ckey])
            for save in (None, 1):
                veh = fsim.Vehicle.from_resource(VEHICLES[vkey])
                veh.set_save_interval(save)
                samples, runs = [], []
                for i in range(args["warmup"] + args["repeats"]):
                    t0 = time.perf_counter()
                    sd = fsim.SimDrive(veh, cyc)
                    t1 = time.perf_counter()
                    sd.run()
                    t2 = time.perf_counter()
                    if i >= args["warmup"]:
                        samples.append(t2 - t0)
                        runs.append(t2 - t1)
                out.append({"vehicle": vkey, "vehicle_name": veh.to_dict()["name"], "cycle": ckey,
                            "save_interval": save, "n_steps": cyc.len() - 1,
                            "duration_s": float(cyc.to_dict()["time_seconds"][-1]),
                            "samples": samples, "run_only": runs, "soc_balance_iterations": _hev_iters(sd)})
    emit({"fastsim_version": fsim.__version__, "results": out,
          "rss_peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0})


def mode_crosscheck(args):
    ch = args["chassis"]
    d = fsim.Vehicle.from_resource(VEHICLES["fusion"]).to_dict()
    d["mass_kilograms"] = ch["mass_kg"]
    d["chassis"].update(drag_coef=ch["drag_coefficient"], frontal_area_square_meters=ch["frontal_area_m2"],
                        wheel_rr_coef=ch["rolling_coefficient"],
                        wheel_inertia_kilogram_square_meters=ch["wheel_inertia_kgm2"],
                        num_wheels=ch["wheels"], wheel_radius_meters=ch["radius_m"])
    veh = fsim.Vehicle.from_dict(d)
    veh.set_save_interval(1)
    out = {}
    rho = g = None
    for ckey in args["cycles"]:
        cyc = fsim.Cycle.from_resource(CYCLES[ckey])
        sd = fsim.SimDrive(veh, cyc)
        sd.run()
        dd = sd.to_dict()
        h, st = dd["veh"]["history"], dd["veh"]["state"]
        t = np.asarray(h["time_seconds"])
        v = np.asarray(h["speed_ach_meters_per_second"])
        p = np.asarray(h["pwr_tractive_watts"])
        dt = np.diff(t, prepend=t[0])
        dist = float(st["dist_meters"])
        va = 0.5 * (v[1:] + v[:-1])
        moving = va > 1.0
        rho_i = np.asarray(h["pwr_drag_watts"])[1:][moving] / (
            0.5 * ch["drag_coefficient"] * ch["frontal_area_m2"] * va[moving] ** 3)
        g_i = np.asarray(h["pwr_rr_watts"])[1:][moving] / (ch["mass_kg"] * ch["rolling_coefficient"] * va[moving])
        rho, g = float(np.median(rho_i)), float(np.median(g_i))
        out[ckey] = {"pos_wh_per_km": float(np.sum(np.clip(p, 0.0, None) * dt)) / 3600.0 / (dist / 1000.0),
                     "distance_km": dist / 1000.0, "mass_kg": float(st["mass_kilograms"]),
                     "cyc_met_overall": bool(st["cyc_met_overall"]),
                     "max_trace_error_mps": float(np.max(np.abs(v - np.asarray(dd["cyc"]["speed_meters_per_second"]))))}
    emit({"fastsim_version": fsim.__version__, "cycles": out, "rho_kgpm3": rho, "g_mps2": g})


MODES = {"timing": mode_timing, "crosscheck": mode_crosscheck}

if __name__ == "__main__":
    MODES[sys.argv[1]](json.loads(sys.argv[2]) if len(sys.argv) > 2 else {})
