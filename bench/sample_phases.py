"""Where a study sample's time goes outside the compiled loop, phase by phase.

    .venv/bin/python bench/sample_phases.py [--samples 300] [--rounds 3]

Runs the summary-only UDDS samples at dt 0.1 s of bench/study_bench.py's overhead measurement (thesis,
mass and motor efficiency drawn) through ``studies.events.run_sample`` in this process, with timers
wrapped around the compiled loop and the phases around it: the sample's vehicle (``Context.vehicle``),
the peak figures of the plausibility checks (``plausibility.peaks``), the other run warnings, and the
summary. Prints, per round, the mean milliseconds per sample of each, and the total outside the loop.
The timers add a few microseconds a sample.
"""
import argparse
import collections
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()

    from phevsim.core import kernel
    from phevsim.core import simulate as simmod
    from phevsim.studies.events import Context, run_sample
    from phevsim.studies.spec import load_study
    from phevsim.vehicle import plausibility
    spent = collections.defaultdict(float)

    def timed(obj, name, label):
        f = getattr(obj, name)

        def w(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return f(*args, **kwargs)
            finally:
                spent[label] += time.perf_counter() - t0
        setattr(obj, name, w)
    timed(kernel, "run", "compiled loop")
    timed(Context, "vehicle", "vehicle")
    timed(plausibility, "peaks", "peaks")
    timed(plausibility, "run_warnings", "run warnings")
    timed(simmod, "make_summary", "summary")
    study = load_study({"name": "bench", "vehicle": "thesis",
                        "events": [{"type": "cycle", "cycle": "udds", "dt_s": 0.1}],
                        "outputs": ["udds.electric_wh_per_km"],
                        "inputs": {"chassis.mass_kg": {"low": 2100, "high": 2400},
                                   "motor.efficiency_scale": {"low": 0.75, "high": 0.9}}})
    ctx = Context(study.worker_payload())
    rng = np.random.default_rng(0)
    samples = [{"chassis.mass_kg": float(m), "motor.efficiency_scale": float(e)}
               for m, e in zip(rng.uniform(2100, 2400, a.samples), rng.uniform(0.75, 0.9, a.samples))]
    for s in samples[:5]:
        run_sample(ctx, s)   # warm: the compiled loop and the caches
    for r in range(a.rounds):
        spent.clear()
        t0 = time.perf_counter()
        for s in samples:
            run_sample(ctx, s)
        total = time.perf_counter() - t0
        per = {k: 1e3 * v / a.samples for k, v in spent.items()}
        outside = 1e3 * total / a.samples - per["compiled loop"]
        print(f"round {r + 1}: {1e3 * total / a.samples:.2f} ms a sample, outside the loop {outside:.2f} ms ("
              + ", ".join(f"{k} {v:.3f}" for k, v in per.items() if k != "compiled loop")
              + f"; compiled loop {per['compiled loop']:.2f})")


if __name__ == "__main__":
    main()
