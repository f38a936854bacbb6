"""The engine-to-battery path efficiency behind the charge-balance correction, measured on the model.

    .venv/bin/python bench/charge_correction.py [--vehicle thesis] [--cycles udds,hwfet]

Runs each cycle charge sustaining (controller forced to CS) from several initial SOCs around the CS
target, and fits fuel energy against net battery energy (SAE J1711's regression of fuel against the
net energy change): the slope is the fuel energy one kWh of battery energy costs, its inverse the
path efficiency from fuel to stored battery energy. phevsim.events.metrics.CHARGE_CORRECTION_EFFICIENCY
is the figure this prints for thesis (docs/model.md, "Charge balance").
"""
from __future__ import annotations

import argparse

import numpy as np

import phevsim

SOC0S = (0.15, 0.25, 0.32, 0.385, 0.45, 0.55)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="thesis")
    ap.add_argument("--cycles", default="udds,hwfet")
    a = ap.parse_args(argv)
    veh = phevsim.load_vehicle(a.vehicle, {"controller.mode": "cs"})
    effs = []
    for cyc in a.cycles.split(","):
        fuel, batt = [], []
        for s0 in SOC0S:
            s = phevsim.simulate(veh, cyc, soc0=s0).summary
            fuel.append(s["fuel_energy_kwh"])
            batt.append(s["battery_net_kwh"])
            print(f"{cyc} soc0 {s0:.3f}: fuel {s['fuel_energy_kwh']:.4f} kWh, net battery {s['battery_net_kwh']:+.4f} kWh")
        slope, icpt = np.polyfit(batt, fuel, 1)
        eff = -1.0 / slope
        effs.append(eff)
        print(f"{cyc}: fuel = {icpt:.4f} kWh {slope:+.3f} x net battery energy; path efficiency {eff:.3f}; "
              f"charge-balanced fuel {icpt:.4f} kWh")
    print(f"mean path efficiency over {a.cycles}: {np.mean(effs):.3f}")


if __name__ == "__main__":
    main()
