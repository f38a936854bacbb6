"""Error against time step: the figures of a few runs at each step, against the same runs at 0.002 s.

    .venv/bin/python bench/step_convergence.py [--vehicle thesis] [--json]

Cases: UDDS in charge depleting (electric Wh/km, trace miss), UDDS charge sustaining from 15 % SOC
(fuel L/100 km, corrected for the net battery energy), HWFET charge depleting (Wh/km) and the
performance events (0-60 mph, 60-0 mph). The error of a figure is (value - reference) / reference in %;
the trace miss is compared in points. docs/model.md ("Time step") quotes the table this prints and
phevsim.vehicle.plausibility's converged step comes from it.
"""
from __future__ import annotations

import argparse
import json
import sys

import phevsim
from phevsim.events.performance import run_performance

STEPS = (0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5)


def figures(vehicle: str, dt: float) -> dict:
    cd = phevsim.simulate(vehicle, "udds", dt_s=dt, soc0=0.9).summary
    cs = phevsim.simulate(vehicle, "udds", dt_s=dt, soc0=0.15).summary
    hw = phevsim.simulate(vehicle, "hwfet", dt_s=dt, soc0=0.9).summary
    perf, _ = run_performance(vehicle, "hybrid", dt_s=dt)
    return {"udds_cd_wh_per_km": cd["electric_wh_per_km"], "udds_cd_trace_miss_pct": cd["trace_miss_pct"],
            "udds_cs_l_per_100km_corrected": cs.get("fuel_l_per_100km_corrected", cs["fuel_l_per_100km"]),
            "hwfet_cd_wh_per_km": hw["electric_wh_per_km"],
            "accel_0_60_mph_s": perf["accel_0_60_mph_s"], "braking_60_0_mph_m": perf["braking_60_0_mph_m"]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="thesis")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    rows = {dt: figures(a.vehicle, dt) for dt in STEPS}
    ref = rows[STEPS[0]]
    table = []
    for dt in STEPS:
        err = {}
        for k, v in rows[dt].items():
            r = ref[k]
            if v is None or r is None:
                err[k] = None
            elif k.endswith("_pct"):
                err[k] = v - r                     # points
            else:
                err[k] = 100.0 * (v - r) / r
        worst = max((abs(e) for k, e in err.items() if e is not None and not k.endswith("_pct")), default=None)
        table.append({"dt_s": dt, "values": rows[dt], "error_pct": err, "worst_abs_error_pct": worst})
    if a.json:
        json.dump({"vehicle": a.vehicle, "reference_dt_s": STEPS[0], "rows": table}, sys.stdout, indent=2)
        print()
        return
    keys = list(ref)
    print(f"vehicle {a.vehicle}; error against dt = {STEPS[0]} s (% of the figure; trace miss: points)")
    print("dt_s   " + "  ".join(f"{k:>30s}" for k in keys) + "   worst %")
    for r in table:
        cells = []
        for k in keys:
            v, e = r["values"][k], r["error_pct"][k]
            cells.append(f"{'-' if v is None else f'{v:.4g}':>18s} ({'-' if e is None else f'{e:+.2f}':>8s})")
        w = r["worst_abs_error_pct"]
        print(f"{r['dt_s']:<6g} " + "  ".join(f"{c:>30s}" for c in cells) + f"   {'-' if w is None else f'{w:.2f}'}")


if __name__ == "__main__":
    main()
