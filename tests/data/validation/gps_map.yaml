# A GPS logger's CSV: speed over ground in knots.
time: {column: utc_time, unit: datetime}
channels:
  speed_mps: {signal: sog, unit: knots}
