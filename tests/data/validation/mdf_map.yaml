# Channel map of the synthetic MDF logs (units stored in the MDF channels).
format: mdf
channels:
  speed_mps: VehSpd
  gear: GearPos
  battery_current_a:
    signal: BattCurr
    scale: -1
  battery_voltage_v: BattVolt
  soc: BattSOC
  motor_torque_nm: MotTrq
  motor_speed_rpm: MotSpd
  motor_temp_c: MotTemp
  inverter_temp_c: InvTemp
  coolant_temp_c: CoolTemp
  fuel_rate_gps: FuelRate
