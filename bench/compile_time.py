"""The first compile of the kernel, timed, with numba's pass timers (core/numba_compile.py).

    python bench/compile_time.py [--configs all,stock,...] [--vehicle pttr]

Each configuration runs in a fresh process with an empty NUMBA_CACHE_DIR: import phevsim, then the
first ``simulate`` (UDDS at dt 0.01 s: it compiles the loop), then the time numba's passes took on the
loop's function (``kernel.run``'s ``pipeline_times``; typing includes compiling the functions the loop
calls but does not inline). Configurations: ``all`` (phevsim's four faster front-end steps in place),
``stock`` (numba's own: ``PHEVSIM_NUMBA_STOCK=1``), and ``no-copy``, ``no-callees``, ``no-ssa``,
``no-live`` (all but one). They run one after another: on a busy machine the figures move with the load. ``--asm`` also
compares the loop's machine code between the configurations (``kernel.run.inspect_asm()``, instruction
by instruction, with labels and symbol names left out).
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

CONFIGS = {"all": "", "stock": "1", "no-copy": "copy", "no-callees": "callees", "no-ssa": "ssa", "no-live": "live"}

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import phevsim
from phevsim.core import kernel, numba_compile
t1 = time.perf_counter()
phevsim.simulate(sys.argv[1], "udds", dt_s=0.01)
t2 = time.perf_counter()
passes = {}
for cres in kernel.run.overloads.values():
    for name, t in cres.metadata["pipeline_times"]["nopython"].items():
        passes[name.split("_", 1)[1]] = passes.get(name.split("_", 1)[1], 0.0) + t.init + t.run + t.finalize
if len(sys.argv) > 2:
    open(sys.argv[2], "w").write(list(kernel.run.inspect_asm().values())[0])
print(json.dumps({"import_s": t1 - t0, "first_simulate_s": t2 - t1, "in_place": numba_compile.install(),
                  "passes_s": passes}))
"""


def instructions(asm: str) -> list[str]:
    """The machine instructions of an assembly listing, without directives, labels and symbol names."""
    out = []
    for line in asm.splitlines():
        t = line.strip()
        if not t or t.startswith((".", "#")) or t.endswith(":"):
            continue
        t = re.sub(r"\.L\w+", "L", t)
        out.append(re.sub(r"_Z\w+|\w*\$\w*", "SYM", t))
    return out


def measure(config: str, vehicle: str, asm: bool = False) -> dict:
    with tempfile.TemporaryDirectory(prefix="phevsim-compile-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PHEVSIM_NUMBA_STOCK=CONFIGS[config])
        listing = os.path.join(cache, "run.s")
        p = subprocess.run([sys.executable, "-c", CHILD, vehicle] + ([listing] if asm else []), env=env,
                           capture_output=True, text=True, timeout=1800)
        if p.returncode != 0:
            raise SystemExit(f"{config}: failed\n{p.stderr[-2000:]}")
        res = json.loads(p.stdout.strip().splitlines()[-1])
        if asm:
            with open(listing) as f:
                res["instructions"] = instructions(f.read())
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", default="all,stock", help="comma-separated: " + ", ".join(CONFIGS))
    ap.add_argument("--vehicle", default="pttr")
    ap.add_argument("--asm", action="store_true", help="compare the loop's machine code between them")
    a = ap.parse_args()
    names = [c.strip() for c in a.configs.split(",") if c.strip()]
    for c in names:
        if c not in CONFIGS:
            raise SystemExit(f"--configs: unknown configuration {c!r} (known: {', '.join(CONFIGS)})")
    res = {}
    for c in names:
        print(f"[compile_time] {c} ...", file=sys.stderr, flush=True)
        res[c] = measure(c, a.vehicle, a.asm)
    passes = sorted({p for r in res.values() for p in r["passes_s"]},
                    key=lambda p: -max(r["passes_s"].get(p, 0.0) for r in res.values()))[:8]
    print(f"first compile of the loop ({a.vehicle}, UDDS at dt 0.01 s), seconds; load average "
          f"{os.getloadavg()[0]:.2f} at the end")
    print(f"{'':32s}" + "".join(f"{c:>12s}" for c in names))
    print(f"{'import phevsim':32s}" + "".join(f"{res[c]['import_s']:12.1f}" for c in names))
    print(f"{'first simulate (compiles)':32s}" + "".join(f"{res[c]['first_simulate_s']:12.1f}" for c in names))
    for p in passes:
        print(f"{'  pass ' + p:32s}" + "".join(f"{res[c]['passes_s'].get(p, 0.0):12.1f}" for c in names))
    if a.asm:
        first = res[names[0]]["instructions"]
        for c in names[1:]:
            other = res[c]["instructions"]
            print(f"machine code, {names[0]} against {c}: {len(first)} and {len(other)} instructions, "
                  + ("the same sequence" if first == other else "different"))
    print("in place: " + "; ".join(f"{c}: {', '.join(k for k, v in res[c]['in_place'].items() if v) or 'none'}"
                                   for c in names))


if __name__ == "__main__":
    main()
