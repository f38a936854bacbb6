# phevsim preset "thesis": the PTTR PHEV reference vehicle, the reference team's final model. This file is
# complete: it writes every value of the vehicle (it has no base), with the reference tier's advancements
# on. The values of the parameters the advancements govern are the values with them; without them they
# come from the advancement table (phevsim/vehicle/advancements.py), and `original` is this vehicle with them off.
# The complete model's parameters (torque converter, engine braking, traction limit, motor loss model,
# ratings...) are written here as the thesis vehicle has them, without the complete tier: `pttr` turns
# them on. `phevsim vehicle fields --vehicle thesis` lists every value with its unit, range and meaning.
name: thesis
description: 2013 mid-size sedan converted to a parallel-through-the-road PHEV, all advancements on
chassis:
  mass_kg: 2250.0
  rolling_coefficient: 0.01
  air_density_kgpm3: 1.225
  drag_coefficient: 0.295
  frontal_area_m2: 2.295
  gravity_mps2: 9.81
  parasitic_drag_n: 0.0
trailer:
  enabled: false
  mass_kg: 344.0
  rolling_coefficient: 0.01
  delta_cda_m2: 0.2471   # tuned: with/without-trailer energy ratio 523.1/434.7 (docs/calibration.md)
  include_in_inertia: true
wheels:
  front_radius_m: 0.3281
  rear_radius_m: 0.3262
  free_radius_m: 0.3397
  inertia_per_wheel_kgm2: 1.6
  wheels_per_axle: 2
brakes:
  max_force_n: 20115.0
  front_share: 0.6
  force_to_torque: true
  pedal_free_travel: 0.2
  split_from_load: false
traction:
  enabled: false
  friction_coefficient: 0.9
  wheelbase_m: 2.737
  cg_height_m: 0.56
  front_weight_fraction: 0.56
  pitch_gradient_deg_per_g: 0.0
  slip_stiffness: 20.0
engine:
  displacement_l: 2.4
  idle_speed_rpm: 750.0
  max_speed_rpm: 6700.0
  wot_speed_rpm: [750.0, 1000.0, 2000.0, 3000.0, 4000.0, 4900.0, 5500.0, 6200.0, 6700.0]
  wot_torque_nm: [160.0, 165.0, 190.0, 205.0, 220.0, 230.0, 225.0, 205.0, 185.0]
  inertia_kgm2: 0.25
  launch_speed_rpm: 1000.0
  torque_response_s: 0.0
  engine_braking: false
  fuel_cutoff_resume_rpm: 1100.0
  efficiency_bound: true
  indicated_efficiency: 0.425
  heat_loss_coefficient: 0.12
  enrichment_loss: 0.15
  fmep_bar: [0.75, 0.08, 0.03]
  pmep_bar: 0.55
  fuel:
    name: E85              # its heating value and density follow from the name (29.0 MJ/kg, 0.786 kg/L)
    tank_l: 34.2
transmission:
  ratios: [4.58, 2.96, 1.91, 1.45, 1.0, 0.75]
  efficiency: 0.945
  reverse_flow_loss: true
  inertia_in_kgm2: 0.02
  inertia_out_kgm2: 0.03
  upshift_light_mph: [12.0, 20.0, 28.0, 37.0, 45.0]
  light_pedal: 0.25
  upshift_pedal_exponent: 1.0
  full_pedal_upshift_rpm: 6500.0
  downshift_offset_mph: 4.0
  downshift_pedal_offset: 0.15
  kickdown_pedal: 0.9
  kickdown_max_rpm: 5500.0
  min_gear_time_s: 1.0
  shift_time_s: 0.5
  shift_torque_cut: 0.9
  shift_torque_cut_light: 0.3
  shift_map: normal
  eco_upshift_scale: 0.85
  eco_full_pedal_upshift_rpm: 5500.0
  sport_upshift_scale: 1.25
  sport_full_pedal_upshift_rpm: 6500.0
  anti_hunting: true
  downshift_sync: true
  sport_follows_pedal: false
  upshift_sync: false
torque_converter:
  enabled: false
  speed_ratio: [0.0, 0.2, 0.4, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0]
  torque_ratio: [2.0, 1.82, 1.63, 1.43, 1.32, 1.2, 1.12, 1.05, 1.0, 1.0]
  k_factor_rpm_per_sqrt_nm: [150.0, 150.0, 152.0, 158.0, 165.0, 180.0, 195.0, 225.0, 300.0, 2000.0]
  lockup_min_gear: 3
  lockup_speed_ratio: 0.85
  lockup_max_pedal: 0.9
  lockup_pedal_band: 0.1
  lockup_min_open_s: 1.0
  unlock_speed_factor: 1.1
  unlock_brake_pedal: 0.6
  coast_capacity_factor: 0.5
front_differential:
  ratio: 2.64
  efficiency: 0.97
  reverse_flow_loss: true
  inertia_in_kgm2: 0.01
  inertia_out_kgm2: 0.05
motor:
  peak_torque_nm: 343.4
  base_speed_rpm: 3198.0
  torque_falloff_exponent: 1.0
  max_power_kw: 115.0
  continuous_torque_nm: 288.0
  continuous_power_kw: 95.0
  max_speed_rpm: 12000.0
  inertia_kgm2: 0.069
  efficiency_scale: 0.8254
  min_efficiency: 0.02
  copper_loss_w_per_nm2: 0.0667
  iron_loss_coefficient: 0.095
  windage_loss_coefficient: 0.00076
  constant_loss_w: 200.0
  use_loss_map: false
  regen_cut_off_rpm: 200.0
  regen_resume_rpm: 400.0
  rating_limit: false
  peak_duration_s: 30.0
inverter:
  efficiency: 0.92
  loss_always_positive: true
reducer:
  ratio: 2.474
  efficiency: 0.97
  reverse_flow_loss: true
  inertia_in_kgm2: 0.004
  inertia_out_kgm2: 0.01
rear_differential:
  ratio: 2.77
  efficiency: 0.97
  reverse_flow_loss: true
  inertia_in_kgm2: 0.01
  inertia_out_kgm2: 0.04
battery:
  cells_series: 103
  cells_parallel: 3
  cell_capacity_ah: 20.55   # tuned: 15.85 kWh over CD on the E&EC (docs/calibration.md)
  ocv_plateau_v: 3.28
  ocv_slope_v: 0.04
  ocv_low_knee_v: 0.35
  ocv_low_knee_width: 0.035
  ocv_high_knee_v: 0.18
  ocv_high_knee_width: 0.025
  ocv_step_v: 0.0
  ocv_step_soc: 0.65
  ocv_step_width: 0.03
  cell_resistance_discharge_ohm: 0.0025
  cell_resistance_charge_ohm: 0.0028
  resistance_low_soc_factor: 1.5
  resistance_low_soc_width: 0.1
  coulombic_efficiency: 0.99
  max_discharge_current_a: 600.0
  max_charge_current_a: 300.0
  continuous_discharge_current_a: 300.0
  cell_voltage_min_v: 2.5
  cell_voltage_max_v: 3.65
  taper_soc_width: 0.03
  bus_resistance_ohm: 0.0
  rating_limit: false
  peak_duration_s: 10.0
dcdc:
  efficiency: 0.9
accessories:
  load_w: 1150.0
  supply: dcdc
alternator:                # used by the stock car (accessories.supply: alternator)
  efficiency: 0.6          # assumed: typical belt + alternator efficiency (0.5-0.7)
  rated_output_w: 2100.0
generator:                 # none: the engine drives the front axle (the series preset turns it on)
  enabled: false
  max_power_kw: 0.0
charger:
  power_kw: 3.3
  efficiency: 0.73
thermal:
  enabled: true
  ambient_c: 20.0
  motor:
    heat_capacity_j_per_k: 20000.0
    conductance_w_per_k: 120.0
    min_above_ambient_k: 5.0
    derate_start_c: 150.0
    shutdown_c: 170.0
    soak_conductance_w_per_k: 5.0
  inverter:
    heat_capacity_j_per_k: 6000.0
    conductance_w_per_k: 100.0
    min_above_ambient_k: 5.0
    derate_start_c: 95.0
    shutdown_c: 105.0
    soak_conductance_w_per_k: 5.0
  coolant_heat_capacity_j_per_k: 25000.0
  radiator_ua_w_per_k: [25.0, 250.0, 400.0, 600.0]
  fan_on_c: [45.0, 55.0, 65.0]
  pump_min_duty: 0.1
  feed_pump_full_at_c: [40.0, 90.0]
  inverter_pump_full_at_c: [35.0, 70.0]
  scavenge_pump_duty: 0.1
  motor_cooled_by: feed
driver:
  kp_pct_per_mps: 50.0
  ki_pct_per_m: 0.3
  integral_limit_pct: 15.0
  kp_lookahead_pct_per_mps: 100.0
  lookahead_s: 0.35
  speed_feedforward_pct_per_mps: 1.1
  dead_zone_pct: 1.0
  pedal_full_travel_s: 0.3
  reset_integral_when_stopped: true
  hold_at_stop: true
  anti_windup: true
  stopped_speed_mps: 0.05
  hold_speed_mps: 0.5
controller:
  mode: auto
  cs_switch_soc: 0.2
  cs_target_soc: 0.385
  cs_charge_power_per_soc_w: 3000000.0
  cs_max_charge_power_kw: 40.0
  cs_max_discharge_power_kw: 40.0
  cs_min_charge_speed_mps: 3.0
  cs_soc_floor: 0.15
  cs_floor_band: 0.03
  cs_regen_band: 0.005
  cs_assist_band: 0.005
  cs_shift_torque_fill: false
  pedal_exponent: 1.46
  regen_torque_fraction: 1.0
  creep_force_n: 500.0
  creep_speed_mps: 1.5
  sport_mode: false
  sport_pulse_enable: true
  sport_pulse_max_s: 1.5
  sport_pulse_max_speed_mps: 1.5
  sport_pulse_min_pedal: 0.3
  motor_enabled: true
advancements:
  all: true
