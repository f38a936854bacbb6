"""The engine rotor's energy at gear changes: what downshifts take, and who pays for it.

    .venv/bin/python bench/shift_rotor_energy.py

Per case, with the downshift synchronisation on (shipped) and off (``transmission.downshift_sync``
false: a locked downshift jumps the engine to its new speed):

* the rotor energy the downshifts take, 1/2 J (w_after^2 - w_before^2), from the 100 Hz time series
  (the engine speed one step before the gear change and ``shift_time_s`` after it), and how many of
  them were powered (accelerator pressed at the gear change) or coasting;
* the inertia exchange the audit booked (upshifts release the rotor's energy into it as a loss; without
  the sync the downshifts take theirs out of it unpaid, a negative entry);
* the clutch's slip loss (the synchronising clutch's, with the launch clutch's) and the fuel energy.

docs/model.md, "Downshift synchronisation", quotes these figures.
"""
import numpy as np

import phevsim
from phevsim.units import J_PER_KWH, RPM_TO_RADPS

CASES = (("stock", "udds", {}), ("stock", "hwfet", {}), ("thesis", "udds", {"controller.mode": "cs"}))


def downshift_energy_kj(cfg, ts):
    j = cfg.engine.inertia_kgm2
    n_after = int(round(cfg.transmission.shift_time_s / 0.01)) + 1
    g = ts.gear.to_numpy()
    w = ts.engine_speed_rpm.to_numpy() * RPM_TO_RADPS
    pedal = ts.accel_pedal.to_numpy()
    e, powered, coasting = 0.0, 0, 0
    for i in np.nonzero(np.diff(g))[0]:
        if 0 < g[i + 1] < g[i] and i + n_after < len(w):
            e += 0.5 * j * (w[i + n_after] ** 2 - w[i] ** 2)
            if pedal[i + 1] > 0.0:
                powered += 1
            else:
                coasting += 1
    return e / 1e3, powered, coasting


for veh, cyc, over in CASES:
    for sync in (True, False):
        cfg = phevsim.load_vehicle(veh, {**over, "transmission.downshift_sync": sync})
        r = phevsim.simulate(cfg, cyc, output_dt_s=0.01)
        a = r.audit.as_dict()
        kj = J_PER_KWH / 1e3
        e_down, powered, coasting = downshift_energy_kj(cfg, r.timeseries)
        print(f"{veh} {cyc} sync {'on ' if sync else 'off'}: downshifts ({powered} powered, {coasting} coasting) "
              f"take {e_down:6.1f} kJ; "
              f"exchange booked {a['road']['shift_inertia_exchange_kwh'] * kj:6.1f} kJ; "
              f"clutch loss {a['losses_kwh']['clutch'] * kj:6.1f} kJ; "
              f"fuel {a['sources_kwh'].get('fuel', 0.0) * kj:7.0f} kJ; "
              f"{r.summary['fuel_mpg']:.2f} mpg; residual {a['audit_residual_pct']:.1e} %")
