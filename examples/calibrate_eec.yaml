# Fit the motor map's scale and the cell capacity to the E&EC's measured battery energy over CD
# (15.85 kWh, 523.1 Wh/mi), and check the fit on figures it was not fitted to: the CD range, the
# CD -> CS switch time and the SOC used in period 1. 80 evaluations of the whole event at 100 Hz:
# about 2 min on 2 workers of an idle machine.
# phevsim study examples/calibrate_eec.yaml --workers 2
name: calibrate_eec
vehicle: thesis
calibrate:
  parameters:
    motor.efficiency_scale: {low: 0.75, high: 0.9}
    battery.cell_capacity_ah: {low: 19.0, high: 22.0}
  fit: [cd_battery_energy_kwh, cd_battery_wh_per_mi]
  held_out: [cd_range_km, cd_cs_switch_time_s, soc_used_period_1_pct]
  budget: {evaluations: 80, time_s: 1200}
  popsize: 5
  dt_s: 0.01
  seed: 1
