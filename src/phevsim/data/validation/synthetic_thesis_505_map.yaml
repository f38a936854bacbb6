# Channel map of the SYNTHETIC measured log synthetic_thesis_505_log.csv (not a measurement: a phevsim
# run of the thesis vehicle on the 505 seen by an imaginary logger; phevsim.validation.synthetic).
time:
  column: "Time [s]"
  unit: s
channels:
  speed_mps: "Speed [mph]"
  battery_current_a:
    signal: "Pack current [A]"
    scale: -1                           # the logger: discharge positive
  battery_voltage_v: "Pack voltage [V]"
  soc: "SOC [%]"
  motor_torque_nm:
    signal: "Motor torque"
    unit: lbft
  motor_speed_rpm: "Motor speed [1/min]"
  motor_temp_c: "Motor temp [degC]"
  inverter_temp_c: "Inverter temp [degF]"
