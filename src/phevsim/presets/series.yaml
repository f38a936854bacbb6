# phevsim preset "series": a series hybrid of the same car, to show that the loop composes another
# topology from the same components. Not calibrated, and not a car that was built.
# The engine drives a generator on the high-voltage bus and never the wheels (no gear is engaged; the
# transmission and the front differential turn idle with the front wheels); the rear motor alone drives
# the car. Everything else is pttr's: body, tyres, brakes, pack, motor, controller and its modes. In charge
# sustaining the genset follows the bus's demand with a correction toward the CS target SOC, at the
# engine's best-efficiency speed for its power (components/generator.py; docs/model.md, Series hybrid).
# Assumed, not measured: the generator's rating (about the engine's power at its best-efficiency line),
# its efficiency with its inverter (a permanent-magnet machine's 93-95 % times an inverter's 96-97 %),
# how fast the genset changes speed, and over how long the power follower works off a SOC error.
base: pttr
name: series
description: a series hybrid of the PTTR (engine and generator on the bus, the rear motor drives); not calibrated
generator:
  enabled: true
  max_power_kw: 75.0            # assumed: near the engine's power on its best-efficiency line
  efficiency: 0.90              # assumed: machine 93-95 % x inverter 96-97 %, shaft to bus
  speed_rate_rpm_per_s: 1000.0  # assumed: the genset's speed moves at most 1000 rpm a second
  soc_recovery_s: 300.0         # assumed: a SOC error is worked off over about 5 minutes
