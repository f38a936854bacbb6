# A Latin hypercube of four parameters on UDDS at 10 Hz (200 samples; about 10 ms each).
# phevsim study examples/udds_lhs.yaml --workers 2
# Any sample is the same as `phevsim run --vehicle thesis --cycle udds --dt 0.1 --set ...` of its inputs.
name: udds_lhs
description: UDDS electric energy (charge depleting from 90 % SOC) over mass, drag, the motor map scale and the cell capacity
vehicle: thesis
events:
  - {type: cycle, cycle: udds, dt_s: 0.1, soc0: 0.9}
outputs:
  - udds.electric_wh_per_km
  - udds.battery_energy_out_kwh
  - udds.soc_end
  - udds.positive_tractive_wh_per_km
inputs:
  chassis.mass_kg: {low: 2100, high: 2400}
  chassis.drag_coefficient: {low: 0.27, high: 0.33}
  motor.efficiency_scale: {low: 0.75, high: 0.9}
  battery.cell_capacity_ah: {low: 18, high: 23}
sampling: {method: lhs, samples: 200, seed: 1}
analysis: [monte_carlo]
