# phevsim preset "stock": the same 2013 mid-size sedan as built, before the conversion - a
# conventional front-wheel-drive car (2.4 L engine, 6-speed automatic), gasoline, 59.8 L tank,
# 1640 kg (SPEC, "a welcome third preset"). It is the thesis preset with data changed only:
# no rear motor (controller.motor_enabled false, no rotor or reducer inertia on the rear axle),
# the engine always running with the key (controller.mode cs), and the 12 V loads on a belt-driven
# alternator instead of the pack's DC-DC. Its measured figures are not in this package; the
# assumptions are listed in docs/model.md ("Stock preset").
base: thesis
name: stock
description: the 2013 mid-size sedan as built (conventional, gasoline, 2.4 L, 6-speed automatic)
chassis:
  mass_kg: 1640
engine:
  fuel:
    name: gasoline
    lower_heating_value_j_per_kg: 43.0e6   # E0 gasoline; 43.0 MJ/kg x 0.745 kg/L = 8.90 kWh/L = 1 Lge
    density_kg_per_l: 0.745
    tank_l: 59.8
controller:
  mode: cs
  motor_enabled: false
motor:
  inertia_kgm2: 0.0     # no rear motor: nothing turns with the rear wheels but the wheels
reducer:
  inertia_in_kgm2: 0.0
  inertia_out_kgm2: 0.0
rear_differential:
  inertia_in_kgm2: 0.0
  inertia_out_kgm2: 0.0
accessories:
  supply: alternator
  load_w: 600           # assumed: the converted car's measured 1150 W less its added pumps, fans and controllers
alternator:
  efficiency: 0.60      # assumed: typical belt + alternator efficiency (0.5-0.7)
