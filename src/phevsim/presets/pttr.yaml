# phevsim preset "pttr": the real car as well as phevsim can model it - the thesis vehicle with every
# advancement of the complete model on (the physics the reference named as missing: torque converter,
# shift execution seen by the controller, upshift synchronisation, engine braking with fuel cut-off,
# traction limit with ABS/EBD/blending, load-based brake split, motor loss model, peak/continuous
# ratings, sport mode as the car uses it, HV wiring), calibrated only on the measured calibration set
# (docs/calibration.md lists every tuned value, its plausible range, the figure and the residual).
# `phevsim vehicle show pttr` prints the fully resolved vehicle.
base: thesis
name: pttr
description: the converted PTTR PHEV as built, complete model (default vehicle)
advancements:
  complete_model: true
# The values below marked "advancement NAME" are the complete tier's values with that advancement (its
# value without it is thesis's); `--set advancements.NAME=false` gives thesis's value back.
# ---- calibration (docs/calibration.md, `phevsim calibrate pttr`): tuned values marked "tuned", the rest assumed
motor:
  peak_torque_nm: 383.26        # tuned: motor-only 0-60 mph 11.3 s (with the tyres' slip)
  base_speed_rpm: 2865.32       # follows: 115 kW / peak torque
  use_loss_map: true            # advancement motor_loss_model
  constant_loss_w: 0.0          # advancement motor_loss_model: no loss at standstill without current
  iron_loss_coefficient: 0.0902 # advancement motor_loss_model; tuned: the motor dyno's lowest point on 80 %
  rating_limit: true            # advancement motor_rating
engine:
  torque_response_s: 0.363      # tuned: hybrid 0-60 mph 6.4 s (the engine's torque rise, intake and throttle)
  engine_braking: true          # advancement engine_braking
chassis:
  parasitic_drag_n: 80.0        # assumed: brake pads, wheel bearings, the idle front transmission, the rear gears' churning
controller:
  regen_torque_fraction: 0.0905 # tuned: 523.1 Wh/mi over the CD driving with the trailer (the rear axle's regeneration)
  cs_shift_torque_fill: true    # advancement shift_torque_fill
trailer:
  delta_cda_m2: 0.2909          # tuned: with/without-trailer energy ratio 523.1 / 434.7
battery:
  cell_capacity_ah: 20.11       # tuned: least squares over the E&EC figures it moves (CD range, switch, CD energy, SOC used in periods 1-2)
  rating_limit: true            # advancement battery_rating
  ocv_step_v: 0.03              # advancement lfp_ocv; assumed: the step between LFP/graphite's plateaus, 20-50 mV
  bus_resistance_ohm: 0.004     # advancement hv_wiring; assumed: cables, contactors, fuse and connectors
traction:
  enabled: true                 # advancement traction_limit
  front_weight_fraction: 0.53   # assumed: the stock car's 61 % front with the conversion's 610 kg mostly aft
  pitch_gradient_deg_per_g: 2.0 # advancement brake_split_from_load; assumed: a mid-size sedan's 1.5-3 deg/g
brakes:
  split_from_load: true         # advancement brake_split_from_load
torque_converter:
  enabled: true                 # advancement torque_converter
transmission:
  upshift_sync: true            # advancement upshift_sync
  sport_follows_pedal: true     # advancement sport_mode_map
