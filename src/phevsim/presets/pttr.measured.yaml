# The measured figures of the car the presets model: the converted PTTR PHEV (a 2013 mid-size sedan with
# its front engine and 6-speed automatic, a rear 115 kW motor and a 19 kWh LFP pack). This is the
# calibration set: every tuned value of thesis.yaml and pttr.yaml was tuned against a figure here
# (docs/calibration.md), and `phevsim validate` (phevsim.calibration.scoreboard) compares every preset with them.
# Read by phevsim.vehicle.measured; phevsim.calibration.scoreboard, phevsim.events.eec and phevsim.calibration take their measured
# numbers from here and nowhere else. Each figure: value (a number, or a list of numbers), unit ("-" for
# a dimensionless one), label (how tables show it) and source (where the figure comes from).
# This file is data, not a vehicle: it is not a preset (`phevsim vehicle list` does not show it).
car: the converted PTTR PHEV (2013 mid-size sedan, front engine + 6-speed automatic, rear 115 kW motor, 19 kWh LFP pack)
figures:
  # ---- acceleration and the rear driveline
  accel_0_60_hybrid_s:
    value: 6.4
    unit: s
    label: "0-60 mph, hybrid (sport mode)"
    source: "the reference work's measured figures: the converted car, both axles driven, sport mode"
  accel_0_60_motor_s:
    value: 11.3
    unit: s
    label: "0-60 mph, motor only"
    source: "the reference work's measured figures: the converted car on the rear motor alone"
  motor_speed_at_60_mph_rpm:
    value: 5439.0
    unit: rpm
    label: "motor speed at 60 mph"
    source: "the reference work's measured figures: the rear motor's speed on the converted car at 60 mph"
  # ---- the on-road Emissions & Energy Consumption event (with the emissions trailer, from 100 % SOC)
  cd_range_km:
    value: 48.7
    unit: km
    label: "CD range (E&EC, trailer)"
    source: "the reference work's measured figures of the E&EC event: distance driven until the switch to charge sustaining"
  cd_range_mi:
    value: 30.3
    unit: mi
    label: "CD range (E&EC, trailer)"
    source: "the reference work's measured figures of the E&EC event: distance driven until the switch to charge sustaining"
  cd_cs_switch_time_s:
    value: 2986.0
    unit: s
    label: "CD -> CS switch"
    source: "the reference work's measured figures of the E&EC event: time from the start of the event to the switch to charge sustaining"
  cd_battery_energy_kwh:
    value: 15.85
    unit: kWh
    label: "battery energy over CD"
    source: "the reference work's measured figures of the E&EC event: net pack energy from 100 % SOC to the switch to charge sustaining"
  cd_battery_wh_per_mi:
    value: 523.1
    unit: Wh/mi
    label: "battery energy over CD"
    source: "the reference work's measured figures of the E&EC event: net pack energy per mile over the CD driving with the trailer"
  cd_battery_wh_per_mi_no_trailer:
    value: 434.7
    unit: Wh/mi
    label: "battery energy over CD, without the trailer (projected)"
    source: "the reference work's projection of the same CD driving without the emissions trailer (not driven)"
  soc_used_period_1_pct:
    value: 36.9
    unit: "%"
    label: "SOC used, period 1"
    source: "the reference work's measured figures of the E&EC event: SOC at the start less SOC at the end of city/highway period 1"
  soc_used_period_2_pct:
    value: 38.9
    unit: "%"
    label: "SOC used, period 2"
    source: "the reference work's measured figures of the E&EC event: SOC at the start less SOC at the end of city/highway period 2"
  distance_mi:
    value: 102.7
    unit: mi
    label: "distance driven (E&EC)"
    source: "the reference work's measured figures of the E&EC event: distance driven over the whole event"
  event_schedule_mi:
    value: 103.7
    unit: mi
    label: "distance scheduled (E&EC)"
    source: "the reference work: the E&EC event's scheduled distance, beside the distance the car drove"
  # ---- electrical
  accessory_load_w:
    value: 1150.0
    unit: W
    label: "accessory load (night)"
    source: "the reference work's measured figures: the converted car's 12 V load at night, headlights on (its added pumps, fans and controllers included)"
  charger_efficiency_pct:
    value: 73.0
    unit: "%"
    label: "AC charging efficiency"
    source: "the reference work's measured figures: AC wall energy to pack energy of the converted car's charger"
  # ---- the motor dyno (rear motor + inverter)
  dyno_combined_efficiency:
    value: [0.80, 0.97]
    unit: "-"
    label: "motor dyno, combined motor + inverter efficiency (lowest, highest)"
    source: "the reference work's motor dyno test of the rear motor and its inverter, at the operating points below"
  dyno_speeds_rpm:
    value: [1000.0, 2000.0]
    unit: rpm
    label: "motor dyno, speeds of the operating points"
    source: "the reference work's motor dyno test"
  dyno_torques_nm:
    value: [10.0, 30.0, 50.0, 70.0]
    unit: N m
    label: "motor dyno, torques of the operating points"
    source: "the reference work's motor dyno test (10-70 N m)"
