# phevsim preset "thesis": the PTTR PHEV reference vehicle with every model advancement applied.
# Parameters governed by an advancement (mass, radii, brake force, efficiencies, driver gains, ...)
# come from the advancement table (phevsim/advancements.py); `phevsim vehicle show thesis` prints
# the fully resolved vehicle. Units are in the field names.
name: thesis
description: 2013 mid-size sedan converted to a parallel-through-the-road PHEV, all advancements on
advancements:
  all: true
chassis:
  rolling_coefficient: 0.010
  air_density_kgpm3: 1.225
  drag_coefficient: 0.295
  frontal_area_m2: 2.295
  gravity_mps2: 9.81
trailer:
  enabled: false
  rolling_coefficient: 0.010
  delta_cda_m2: 0.2471   # tuned: with/without-trailer energy ratio 523.1/434.7 (docs/calibration.md)
engine:
  displacement_l: 2.4
  idle_speed_rpm: 750
  max_speed_rpm: 6700
transmission:
  ratios: [4.58, 2.96, 1.91, 1.45, 1.00, 0.75]
  efficiency: 0.945
front_differential:
  ratio: 2.64
  inertia_in_kgm2: 0.01
  inertia_out_kgm2: 0.05
motor:
  max_power_kw: 115
  continuous_power_kw: 95
  max_speed_rpm: 12000
reducer:
  inertia_in_kgm2: 0.004
  inertia_out_kgm2: 0.01
rear_differential:
  ratio: 2.77
  inertia_in_kgm2: 0.01
  inertia_out_kgm2: 0.04
inverter: {}
battery:
  cells_series: 103
  cells_parallel: 3
  cell_capacity_ah: 20.55   # tuned: 15.85 kWh over CD on the E&EC (docs/calibration.md)
dcdc:
  efficiency: 0.90
charger:
  power_kw: 3.3
