"""Study throughput (`make bench` runs it; or alone):

    .venv/bin/python bench/study_bench.py [--quick] [--json]

1. The cost of a sample outside the compiled loop: a UDDS run at dt 0.1 s returning the summary only,
   through the study's own sample path (``events.Context``: the sample's vehicle resolved from the base
   vehicle's files with its inputs, the kernel data built with the shared cache, the run, the summary),
   minus the time spent in the compiled loop itself (``kernel.run``, timed around each call). Beside
   it, the same for ``phevsim.load_vehicle(name, overrides)`` + ``phevsim.simulate`` with its time
   series, the way a hand-written loop does it.
2. Samples per second of a UDDS study (dt 0.1 s, a Latin hypercube of 4 inputs) and an E&EC study
   (dt 0.01 s, 2 inputs) on a LocalCluster of 1 and of 2 workers, rounds interleaved (1, 2, 1, 2, ...);
   the rate is over the samples' run (first batch sent to last part written), without the cluster's
   start-up, and the best round of each is kept; the ratio is 2 workers over 1. "in samples": the
   share of the workers' time spent running samples (the sum of the samples' own times over workers x
   the run's time): what the pipeline (task dispatch, the part files) leaves idle. Beside them, the same
   UDDS loop in 1 plain process and in 2 at once: the share of a second core the machine gives at the
   time, the ceiling of the workers' ratio.

The machine is shared: the load average before and after is printed, and a busy machine lowers the
2-worker ratio.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

TARGET_OVERHEAD_MS = 2.0
TARGET_RATIO = 1.8


def overhead(n: int) -> dict:
    import numpy as np

    import phevsim
    from phevsim.core import kernel
    from phevsim.studies.events import Context, run_sample
    from phevsim.studies.spec import load_study
    study = load_study({"name": "bench", "vehicle": "thesis", "events": [{"type": "cycle", "cycle": "udds",
                                                                         "dt_s": 0.1}],
                        "outputs": ["udds.electric_wh_per_km"],
                        "inputs": {"chassis.mass_kg": {"low": 2100, "high": 2400},
                                   "motor.efficiency_scale": {"low": 0.75, "high": 0.9}}})
    ctx = Context(study.worker_payload())
    real_run = kernel.run
    spent = [0.0]

    def timed_run(*a):
        t0 = time.perf_counter()
        r = real_run(*a)
        spent[0] += time.perf_counter() - t0
        return r
    rng = np.random.default_rng(0)
    samples = [{"chassis.mass_kg": float(m), "motor.efficiency_scale": float(e)}
               for m, e in zip(rng.uniform(2100, 2400, n), rng.uniform(0.75, 0.9, n))]
    cyc = phevsim.load_cycle("udds")

    def study_path(inp):
        out, status, err = run_sample(ctx, inp)
        assert status == "ok", err

    def hand_loop(inp):
        phevsim.simulate(phevsim.load_vehicle("thesis", inp), cyc, dt_s=0.1)
    res = {}
    kernel.run = timed_run
    try:
        for name, fn in (("study sample (summary only, cached)", study_path),
                         ("load_vehicle + simulate (time series)", hand_loop)):
            for inp in samples[:3]:
                fn(inp)   # warm: the kernel and the caches
            per, inside = [], []
            for rnd in range(5):
                spent[0] = 0.0
                t0 = time.perf_counter()
                for inp in samples:
                    fn(inp)
                total = time.perf_counter() - t0
                per.append(total / n)
                inside.append(spent[0] / n)
            k = int(np.argmin(per))
            res[name] = {"sample_ms": 1e3 * per[k], "kernel_ms": 1e3 * inside[k],
                         "outside_ms": 1e3 * (per[k] - inside[k]), "samples": n}
    finally:
        kernel.run = real_run
    return res


def _loop(n: int) -> float:
    """Seconds for n summary-only UDDS runs at dt 0.1 s in this process (after a warm-up)."""
    import phevsim
    veh, cyc = phevsim.load_vehicle("thesis"), phevsim.load_cycle("udds")
    phevsim.simulate(veh, cyc, dt_s=0.1, summary_only=True)
    t0 = time.perf_counter()
    for _ in range(n):
        phevsim.simulate(veh, cyc, dt_s=0.1, summary_only=True)
    return time.perf_counter() - t0


def machine_ratio(n: int) -> dict:
    """The same loop in 1 process, then in 2 at once: how much of a second core the machine gives now
    (the ceiling of any 2-worker ratio measured at the same time)."""
    import subprocess
    cmd = [sys.executable, __file__, "--loop", str(n)]

    def run(k):
        ps = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) for _ in range(k)]
        return [float(p.communicate()[0].strip().splitlines()[-1]) for p in ps]
    one = run(1)[0]
    two = run(2)
    rate1, rate2 = n / one, 2 * n / max(two)
    return {"one_per_s": rate1, "two_per_s": rate2, "ratio": rate2 / rate1}


def throughput(kind: str, samples: int, rounds: int) -> dict:
    from phevsim.studies import run_study
    if kind == "udds":
        spec = {"name": "bench_udds", "vehicle": "thesis",
                "events": [{"type": "cycle", "cycle": "udds", "dt_s": 0.1}],
                "outputs": ["udds.electric_wh_per_km", "udds.soc_end"],
                "inputs": {"chassis.mass_kg": {"low": 2100, "high": 2400},
                           "chassis.drag_coefficient": {"low": 0.27, "high": 0.33},
                           "motor.efficiency_scale": {"low": 0.75, "high": 0.9},
                           "battery.cell_capacity_ah": {"low": 18, "high": 23}},
                "sampling": {"method": "lhs", "samples": samples, "seed": 1}}
    else:
        spec = {"name": "bench_eec", "vehicle": "thesis", "events": [{"type": "eec", "dt_s": 0.01}],
                "outputs": ["eec.cd_range_km", "eec.uf_total_wh_per_km"],
                "inputs": {"battery.cell_capacity_ah": {"low": 18, "high": 23},
                           "motor.efficiency_scale": {"low": 0.75, "high": 0.9}},
                "sampling": {"method": "lhs", "samples": samples, "seed": 1}}
    rates = {1: [], 2: []}
    busy = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix="phevsim-study-bench-") as tmp:
        for r in range(rounds):
            for w in (1, 2):
                res = run_study(spec, workers=w, out=Path(tmp) / f"{kind}-{w}-{r}", force=True)
                assert res.computed == samples and res.failed == 0
                rates[w].append(res.computed / res.compute_s)
                # the share of the workers' time spent in samples: what the pipeline leaves idle
                busy[w].append(float(res.table["run_time_s"].sum()) / (w * res.compute_s))
    best = {w: max(v) for w, v in rates.items()}
    k = {w: rates[w].index(best[w]) for w in rates}
    return {"samples": samples, "rounds": rates, "best_1": best[1], "best_2": best[2],
            "ratio": best[2] / best[1], "median_ratio": statistics.median(b / a for a, b in zip(rates[1], rates[2])),
            "busy_1": busy[1][k[1]], "busy_2": busy[2][k[2]]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer samples and rounds (a smoke test)")
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    ap.add_argument("--loop", type=int, default=None, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.loop is not None:
        print(_loop(a.loop))
        return {"loop": True}
    load0 = os.getloadavg()
    rep = {"load_before": load0}
    rep["overhead"] = overhead(40 if a.quick else 200)
    rep["machine"] = machine_ratio(100 if a.quick else 300)
    rep["udds"] = throughput("udds", 100 if a.quick else 400, 1 if a.quick else 3)
    rep["eec"] = throughput("eec", 4 if a.quick else 8, 1)
    rep["load_after"] = os.getloadavg()
    lines = ["study benchmarks (bench/study_bench.py)",
             f"load average before {load0[0]:.2f}, after {rep['load_after'][0]:.2f} (2 cores, shared)", "",
             f"{'per sample, UDDS at dt 0.1 s':42s} {'total ms':>9s} {'in the loop':>12s} {'outside':>9s}"]
    for name, r in rep["overhead"].items():
        lines.append(f"{name:42s} {r['sample_ms']:9.2f} {r['kernel_ms']:12.2f} {r['outside_ms']:9.2f}")
    ov = rep["overhead"]["study sample (summary only, cached)"]["outside_ms"]
    lines.append(f"target: at most {TARGET_OVERHEAD_MS:g} ms outside the loop: {'PASS' if ov <= TARGET_OVERHEAD_MS else 'FAIL'}")
    lines += ["", f"{'study':30s} {'samples':>8s} {'1 worker /s':>12s} {'2 workers /s':>13s} {'ratio':>6s} "
                  f"{'in samples (1 / 2)':>19s}"]
    for k, label in (("udds", "UDDS, dt 0.1 s, LHS of 4"), ("eec", "E&EC, dt 0.01 s, LHS of 2")):
        r = rep[k]
        lines.append(f"{label:30s} {r['samples']:8d} {r['best_1']:12.2f} {r['best_2']:13.2f} {r['ratio']:6.2f} "
                     f"{100 * r['busy_1']:8.1f} % {100 * r['busy_2']:6.1f} %")
    m = rep["machine"]
    lines.append(f"{'the machine now: 2 plain processes':30s} {'':8s} {m['one_per_s']:12.2f} {m['two_per_s']:13.2f} "
                 f"{m['ratio']:6.2f}")
    lines.append(f"target: 2 workers at least {TARGET_RATIO:g} x 1 worker: "
                 + ", ".join(f"{k} {'PASS' if rep[k]['ratio'] >= TARGET_RATIO else 'FAIL'}" for k in ("udds", "eec")))
    print("\n".join(lines))
    if a.json:
        print(json.dumps(rep))
    return rep


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
