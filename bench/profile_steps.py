"""Where a step of the compiled loop spends its time, subsystem by subsystem (optional; not part of `make bench`).

    .venv/bin/python bench/profile_steps.py [--vehicles pttr thesis] [--trailer] [--rounds 4]

numba has no line profiler and perf sees the loop as one anonymous block, so this script copies src/phevsim to
a temporary folder, writes into the copy's ``core/kernel.py`` a read of the processor's cycle counter
(``llvm.readcyclecounter``, through a numba intrinsic) between the loop's subsystem steps (driver, supervisor,
gear selection, ..., electrical), accumulating each step's cycles in the plug-in memory array the shipped
controller leaves unused, and runs the E&EC at 100 Hz for each vehicle, interleaved, in a fresh process with its
own numba cache (the first run compiles: about a minute and a half). It prints cycles per step of each
subsystem, the smallest over the rounds after the first, and each vehicle's difference from the last one.

The attribution is approximate: out-of-order execution pays a long-latency result (a division, a sin, a cube
root) in the step that first uses it, and the counter's own read costs about 28 cycles a segment (the
baseline every row carries). src/ itself is never changed.
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# (the loop's statement a segment ends before, its name); the last segment ends at the loop's end
MARKS = (("accel, brake = driver.step", "cycle inputs, fault"), ("mode, sport, engine_on, motor_ok, derate", "driver"),
         ("gear, sync_ok = pt.gear_selection", "supervisor"), ("w_tri, w_e, locked, converting, sync,", "gear_selection"),
         ("t_e_req, t_m_req, f_fric, t_mot_max", "engine_coupling"), ("t_e_req, t_alt, p_acc = pt.engine_response", "controller_requests"),
         ("w_e, w_e0, t_e, t_e_own, t_tri, path_gear", "engine_response"), ("t_m = pt.motor_torque", "engine_path"),
         ("(f_front, f_rear, f_slip, f_bf", "motor_torque"), ("v_new, v_avg, m_eff = pt.chassis_step", "traction_and_brakes"),
         ("w_m_a, p_m, p_fuel, p_alt_in = pt.mean_speed_powers", "chassis_step"), ("p_elec, p_b, i_b = pt.electrical", "mean_speed_powers"),
         ("mode_books(acc", "electrical"), ("trace_statistics(ks", "mode_books"))
LAST = "trace statistics, records"
INTRINSIC = '''
from numba.extending import intrinsic as _intrinsic
from numba import types as _types
from numba.core import cgutils as _cgutils
from llvmlite import ir as _ir


@_intrinsic
def _cycles(typingctx):
    def codegen(context, builder, signature, args):
        fn = _cgutils.get_or_insert_function(builder.module, _ir.FunctionType(_ir.IntType(64), []),
                                             "llvm.readcyclecounter")
        return builder.call(fn, [])
    return _types.int64(), codegen
'''


def instrument(pkg: Path):
    """Write the counter's reads into the copied package's loop; the plug-in records keep the array."""
    p = pkg / "core" / "kernel.py"
    s = p.read_text()
    s = s.replace("from .interp import lookup1\n", "from .interp import lookup1\n" + INTRINSIC, 1)
    a = s.index("    for k in range(k_start, k_end):\n")
    b = s.index("    return ERR_NONE, 0.0\n", a)
    out, n = [], 0
    for line in s[a:b].split("\n"):
        st = line.strip()
        if n < len(MARKS) and st.startswith(MARKS[n][0]):
            out.append(f"        _c1 = _cycles(); cm[{n}] += _c1 - _c0; _c0 = _c1")
            n += 1
        out.append(line)
        if st.startswith("t = k * dt"):
            out.append("        _c0 = _cycles()")
    if n != len(MARKS):
        raise SystemExit(f"profile_steps: the loop no longer has the statement {MARKS[n][0]!r}; update MARKS")
    body = "\n".join(out).replace("            ks.record_n_out += 1\n",
                                  f"            ks.record_n_out += 1\n        _c1 = _cycles(); cm[{n}] += _c1 - _c0\n", 1)
    p.write_text(s[:a] + body + s[b:])
    q = pkg / "core" / "plugin.py"
    t = q.read_text()
    ret = t.index("    return ", t.index("def records():"))   # records()'s return: its memory array kept in LAST
    end = t.index("\n", ret)
    if "np.zeros(controller.MEMORY_SIZE)" not in t[ret:end]:
        raise SystemExit("profile_steps: plugin.records() no longer returns np.zeros(controller.MEMORY_SIZE); update it")
    t = t[:ret] + t[ret:end].replace("np.zeros(controller.MEMORY_SIZE)", "_kept(np.zeros(controller.MEMORY_SIZE))") + t[end:]
    q.write_text(t.replace("def records():", "LAST = []\n\n\ndef _kept(m):\n    LAST.append(m)\n    return m\n\n\n"
                           "def records():", 1))


WORKER = '''
import sys, numpy as np, phevsim
from phevsim.core import plugin
from phevsim.events.eec import eec_vehicle
names, trailer, rounds, n_seg = sys.argv[1].split(","), sys.argv[2] == "1", int(sys.argv[3]), int(sys.argv[4])
c = phevsim.load_cycle("eec")
vs = {k: eec_vehicle(k) if trailer else phevsim.load_vehicle(k) for k in names}
res = {k: [] for k in vs}
for r in range(rounds):
    for k, v in vs.items():
        plugin.LAST.clear()
        phevsim.simulate(v, c, soc0=1.0, summary_only=True)
        res[k].append(plugin.LAST[-1][:n_seg].copy())
n = round(c.duration_s / 0.01)
for k in names:
    print(k, *np.min(np.array(res[k][1:]), axis=0) / n)
'''


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", nargs="+", default=["pttr", "thesis"])
    ap.add_argument("--trailer", action="store_true", help="the E&EC event's vehicle (with its trailer)")
    ap.add_argument("--rounds", type=int, default=4, help="interleaved rounds (the first is not counted)")
    a = ap.parse_args(argv)
    if a.rounds < 2:
        ap.error("--rounds: at least 2 (the first warms up)")
    names = [n for _, n in MARKS] + [LAST]
    with tempfile.TemporaryDirectory(prefix="phevsim-profile-steps-") as tmp:
        src = Path(tmp) / "src"
        shutil.copytree(ROOT / "src" / "phevsim", src / "phevsim", ignore=shutil.ignore_patterns("__pycache__"))
        instrument(src / "phevsim")
        env = {"PYTHONPATH": str(src), "NUMBA_CACHE_DIR": str(Path(tmp) / "cache"), "PATH": "/usr/bin:/bin"}
        r = subprocess.run([sys.executable, "-c", WORKER, ",".join(a.vehicles), "1" if a.trailer else "0",
                            str(a.rounds), str(len(names))], capture_output=True, text=True, env=env)
    if r.returncode:
        print(r.stderr[-2000:], file=sys.stderr)
        return 1
    rows = {ln.split()[0]: [float(x) for x in ln.split()[1:]] for ln in r.stdout.strip().splitlines()}
    ref = a.vehicles[-1]
    print(f"cycles per step, E&EC at 100 Hz{' with the trailer' if a.trailer else ''}, the least of rounds 2-{a.rounds}")
    print(f"{'':26s}" + "".join(f"{v:>10s}" for v in a.vehicles) + "".join(f"{v + '-' + ref:>14s}" for v in a.vehicles[:-1]))
    for i, n in enumerate(names + ["total"]):
        vals = [sum(rows[v]) if n == "total" else rows[v][i] for v in a.vehicles]
        print(f"{n:26s}" + "".join(f"{x:10.1f}" for x in vals) + "".join(f"{x - vals[-1]:14.1f}" for x in vals[:-1]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
