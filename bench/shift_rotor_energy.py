"""The engine rotor's energy at locked gear changes: what upshifts release and downshifts take.

    .venv/bin/python bench/shift_rotor_energy.py

A locked gear change jumps the engine to its new speed. Per shift, 1/2 J (w_before^2 - w_after^2) from
the 100 Hz time series (the engine speed one step before and one after): upshifts release it (booked
as a loss in the inertia exchange), downshifts take it unpaid (a known limitation, docs/model.md).
Prints the sums next to the exchange the audit booked and the fuel energy.
"""
import numpy as np

import phevsim
from phevsim.units import J_PER_KWH, RPM_TO_RADPS

CASES = (("stock", "udds", {}), ("stock", "hwfet", {}), ("thesis", "udds", {"controller.mode": "cs"}))

for veh, cyc, over in CASES:
    cfg = phevsim.load_vehicle(veh, over)
    r = phevsim.simulate(cfg, cyc, output_dt_s=0.01)
    ts = r.timeseries
    j = cfg.engine.inertia_kgm2
    g = ts.gear.to_numpy()
    w = ts.engine_speed_rpm.to_numpy() * RPM_TO_RADPS
    up = down = 0.0
    for i in np.nonzero(np.diff(g))[0]:
        if g[i] > 0 and g[i + 1] > 0 and i + 2 < len(w):
            e = 0.5 * j * (w[i] ** 2 - w[i + 2] ** 2)
            if g[i + 1] > g[i]:
                up += e
            else:
                down += e
    a = r.audit.as_dict()
    print(f"{veh} {cyc}: upshifts release {up / 1e3:.1f} kJ, downshifts take {down / 1e3:.1f} kJ; "
          f"exchange booked {a['road']['shift_inertia_exchange_kwh'] * J_PER_KWH / 1e3:.1f} kJ; "
          f"fuel {a['sources_kwh'].get('fuel', 0.0) * J_PER_KWH / 1e3:.0f} kJ")
