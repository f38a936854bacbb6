# Channel map of the synthetic CAN logs (decoded with phevsim_test.dbc).
format: can
dbc: phevsim_test.dbc
options:
  rate_hz: 10
channels:
  speed_mps: VehSpd                     # km/h from the DBC
  gear: GearPos
  battery_current_a:                    # the BMS reports discharge as positive: flip to phevsim's sign (> 0 charging)
    signal: BMS_Status.PackCurrent
    scale: -1
  battery_voltage_v: PackVoltage
  soc: PackSOC                          # % from the DBC -> fraction
  motor_torque_nm: MotorTorque
  motor_speed_rpm: MotorSpeed
  motor_temp_c: MotorTemp
  inverter_temp_c: InverterTemp         # multiplexed (MuxId 0)
  coolant_temp_c: CoolantTemp           # multiplexed (MuxId 1)
  fuel_rate_gps: EngineFuel.FuelRate    # extended identifier
