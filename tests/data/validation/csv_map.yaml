# Channel map of the synthetic CSV log (units in the headers).
time:
  column: "Time [s]"
  unit: s
channels:
  speed_mps: "Speed [mph]"
  gear: "Gear"
  battery_current_a:
    signal: "Pack current [A]"
    scale: -1                           # logger: discharge positive
  battery_voltage_v: "Pack voltage [V]"
  soc: "SOC [%]"
  motor_torque_nm:
    signal: "Motor torque"
    unit: lbft
  motor_speed_rpm: "Motor speed [1/min]"
  motor_temp_c: "Motor temp [degC]"
  inverter_temp_c: "Inverter temp [degF]"
  coolant_temp_c: "Coolant temp [degC]"
  fuel_rate_gps: "Fuel rate [kg/h]"
