"""Calibration against the measured figures: the scoreboard, the tuning, the advancement study."""
