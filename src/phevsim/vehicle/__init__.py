"""Vehicles: the configuration, the presets and their advancements, the packing for the loop."""
