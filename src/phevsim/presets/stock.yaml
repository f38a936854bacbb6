# phevsim preset "stock": the same 2013 mid-size sedan as built, before the conversion - a
# conventional front-wheel-drive car (2.4 L engine, 6-speed automatic with its torque converter),
# gasoline, 59.8 L tank, 1640 kg. It starts from the complete model of the converted car (pttr), so the
# engine, the transmission and its converter, the tyres and the brakes are the same parts, and changes
# data only: no rear motor and no use of the pack, the engine always running with the key, the 12 V
# loads on a belt-driven alternator, and the production car's own accelerator map and fuel-economy
# shift schedule. Nothing here is tuned: its measured figures are not in this package; the assumptions
# are listed in docs/model.md ("Stock preset").
base: pttr
name: stock
description: the 2013 mid-size sedan as built (conventional, gasoline, 2.4 L, 6-speed automatic)
chassis:
  mass_kg: 1640
  parasitic_drag_n: 50     # assumed: brake pads and wheel bearings (the converted car's idle front driveline and
                           # rear reducer are not there)
engine:
  fuel:
    name: gasoline
    lower_heating_value_j_per_kg: 43.0e6   # E0 gasoline; 43.0 MJ/kg x 0.745 kg/L = 8.90 kWh/L = 1 Lge
    density_kg_per_l: 0.745
    tank_l: 59.8
controller:
  mode: cs
  motor_enabled: false
  pedal_exponent: 1.0      # assumed: the production electronic throttle's torque map, linear in the pedal
  sport_pulse_enable: false   # the production car has no sport mode
traction:
  front_weight_fraction: 0.61   # assumed: a front-wheel-drive mid-size sedan's static front share
transmission:
  upshift_pedal_exponent: 3.0   # assumed: a fuel-economy schedule, part-load lines low, steep near full pedal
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
# the alternator's own values (its efficiency, its rated output) are the parts' values in thesis.yaml
