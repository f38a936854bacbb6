# Monte Carlo of the uncertain calibration parameters of docs/calibration.md, for confidence intervals
# on the E&EC figures. Each is drawn around its calibrated value with a spread that is an assumption
# of this example (the calibration gives the value, not its uncertainty): the motor map's scale, the
# trailer's drag area, the cell capacity, the on-road driver's speed bias, the night accessory load,
# and the charger's efficiency.
# 64 Latin-hypercube samples of the whole event at 100 Hz: about 2.5 min on 2 workers.
# phevsim study examples/eec_monte_carlo.yaml --workers 2
name: eec_monte_carlo
description: E&EC figures under the calibration's uncertain parameters
vehicle: thesis
events:
  - {type: eec}
outputs:
  - eec.cd_range_km
  - eec.cd_battery_energy_kwh
  - eec.cd_cs_switch_time_s
  - eec.soc_used_pct[0]
  - eec.cs_fuel_lge_per_100km
  - eec.uf_total_wh_per_km
  - eec.uf_wtw_ghg_g_per_km
inputs:
  motor.efficiency_scale: {dist: normal, mean: 0.8254, sd: 0.015}
  trailer.delta_cda_m2: {dist: normal, mean: 0.2471, sd: 0.02}
  battery.cell_capacity_ah: {dist: normal, mean: 20.55, sd: 0.3}
  driver.speed_bias_pct: {dist: normal, mean: -0.98, sd: 0.25}
  accessories.load_w: {dist: triangular, low: 1000, mode: 1150, high: 1300}
  charger.efficiency: {dist: normal, mean: 0.73, sd: 0.02}
sampling: {method: lhs, samples: 64, seed: 1}
analysis: [monte_carlo]
monte_carlo: {percentiles: [2.5, 50, 97.5]}
