# Fit the motor's peak torque to the measured motor-only 0-60 mph (11.3 s) and check the fit on the
# hybrid 0-60 mph (6.4 s), which is not fitted. About 30 s on 2 workers.
# phevsim study examples/calibrate_motor.yaml --workers 2
# then: phevsim performance --vehicle results/calibrate_motor/_vehicle.yaml --mode motor
name: calibrate_motor
vehicle: thesis
calibrate:
  parameters:
    motor.peak_torque_nm: {low: 300, high: 400}
  fit: [accel_0_60_motor_s]
  held_out: [accel_0_60_hybrid_s]
  budget: {evaluations: 24, time_s: 300}
  popsize: 6
  dt_s: 0.01
  seed: 1
