# Battery capacity x motor power: the E&EC figures and the hybrid 0-60 mph over a 3 x 3 grid, with the
# Pareto front of the 0-60 mph time against the UF-weighted total energy. 9 samples, each a whole
# E&EC event at 100 Hz and the performance event: about 25 s on 2 workers.
# phevsim study examples/battery_motor_grid.yaml --workers 2
# The cell capacity scales the pack's energy (103 s x 3 p cells); the vehicle's mass is kept (add
# chassis.mass_kg to the inputs to study both). The motor's power is its inverter-limited peak.
name: battery_motor_grid
description: battery capacity x motor peak power on the E&EC and the 0-60 mph
vehicle: thesis
events:
  - {type: eec}
  - {type: performance, mode: hybrid}
outputs:
  - eec.cd_range_km
  - eec.uf_total_wh_per_km
  - eec.cs_fuel_lge_per_100km
  - eec.uf_wtw_ghg_g_per_km
  - performance.accel_0_60_mph_s
  - performance.accel_50_70_mph_s
inputs:
  battery.cell_capacity_ah: {values: [15.0, 20.55, 26.0]}
  motor.max_power_kw: {values: [75.0, 95.0, 115.0]}
sampling: {method: grid}
analysis: [pareto]
pareto:
  objectives: [performance.accel_0_60_mph_s, eec.uf_total_wh_per_km]
  sense: [min, min]
