"""Driver pedal chatter around the dead zone: how often a pedal flickers on and off.

    .venv/bin/python bench/pedal_chatter.py [--vehicle thesis] [--cycles udds,hwfet,us06] [--dt 0.01]

A flicker is an episode in which a pedal is pressed for less than ``--max-s`` (1 s) and never beyond
``--max-pedal`` (3 %): the chatter the driver's dead zone is there to prevent (docs/spec.md, 10, change 6).
Counted per minute of driving (target speed above zero), recorded at every step. Accelerator <->
brake changes of a normal drive are not flickers. Prints one line per cycle.
"""
from __future__ import annotations

import argparse

import numpy as np

import phevsim


def flickers(pedal: np.ndarray, dt_s: float, max_s: float, max_pedal: float) -> int:
    on = (pedal > 0).astype(np.int8)
    d = np.diff(on)
    starts = np.flatnonzero(d == 1) + 1
    ends = np.flatnonzero(d == -1) + 1
    n = 0
    for s in starts:
        later = ends[ends > s]
        if len(later) == 0:
            break
        e = later[0]
        if (e - s) * dt_s < max_s and pedal[s:e].max() < max_pedal:
            n += 1
    return n


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="thesis")
    ap.add_argument("--cycles", default="udds,hwfet,us06")
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--max-s", type=float, default=1.0)
    ap.add_argument("--max-pedal", type=float, default=0.03)
    a = ap.parse_args()
    for cyc in a.cycles.split(","):
        r = phevsim.simulate(a.vehicle, cyc, dt_s=a.dt, output_dt_s=a.dt)
        df = r.timeseries
        minutes = float((df.target_speed_mps > 0).sum()) * a.dt / 60.0
        acc = flickers(df.accel_pedal.to_numpy(), a.dt, a.max_s, a.max_pedal)
        brk = flickers(df.brake_pedal.to_numpy(), a.dt, a.max_s, a.max_pedal)
        print(f"{a.vehicle} {cyc}: accelerator {acc / minutes:.2f} and brake {brk / minutes:.2f} flickers per "
              f"minute of driving (< {a.max_s:g} s, < {100 * a.max_pedal:g} % pedal)")


if __name__ == "__main__":
    main()
