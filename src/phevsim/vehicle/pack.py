"""Turn a validated ``VehicleConfig`` into the plain typed data the compiled kernel takes."""
from collections import OrderedDict
from typing import NamedTuple

from pydantic import BaseModel

from ..components import (alternator, battery, brakes, chassis, controller, dcdc, driver, engine, gearing, generator,
                          inverter, motor, thermal, torque_converter, traction, transmission, wheels)
from .config import VehicleConfig


class Vehicle(NamedTuple):
    chassis: chassis.Chassis
    wheels: wheels.Wheels
    brakes: brakes.Brakes
    traction: traction.Traction
    engine: engine.Engine
    transmission: transmission.Transmission
    torque_converter: torque_converter.TorqueConverter
    front_differential: gearing.GearStage
    motor: motor.Motor
    inverter: inverter.Inverter
    reducer: gearing.GearStage
    rear_differential: gearing.GearStage
    battery: battery.Battery
    dcdc: dcdc.Dcdc
    alternator: alternator.Alternator
    thermal: thermal.Thermal
    driver: driver.Driver
    controller: controller.Controller
    generator: generator.Generator


class PackCache:
    """Packed components kept between builds of vehicles that share them (a study's samples): a packed
    section is reused when the pack function and its arguments (the sections' values) are the same.
    Least recently used entries go first beyond ``max_entries``."""

    def __init__(self, max_entries: int = 512):
        self.max_entries = max_entries
        self._packs: OrderedDict = OrderedDict()
        self.hits = 0
        self.misses = 0

    def __call__(self, fn, *args):
        key = (fn.__module__, fn.__qualname__) + tuple(
            (type(a).__name__, a.model_dump_json()) if isinstance(a, BaseModel) else a for a in args)
        hit = self._packs.get(key)
        if hit is not None:
            self._packs.move_to_end(key)
            self.hits += 1
            return hit
        self.misses += 1
        packed = self._packs[key] = fn(*args)
        if len(self._packs) > self.max_entries:
            self._packs.popitem(last=False)
        return packed


def _no_cache(fn, *args):
    return fn(*args)


def build(cfg: VehicleConfig, cache: PackCache | None = None) -> Vehicle:
    """The kernel data of ``cfg``; with ``cache``, sections packed before with the same values are reused."""
    p = _no_cache if cache is None else cache
    return Vehicle(
        p(chassis.pack, cfg.chassis, cfg.trailer),
        p(wheels.pack, cfg.wheels),
        p(brakes.pack, cfg.brakes),
        p(traction.pack, cfg.traction),
        p(engine.pack, cfg.engine),
        p(transmission.pack, cfg.transmission, cfg.front_differential.ratio, cfg.wheels.front_radius_m),
        p(torque_converter.pack, cfg.torque_converter),
        p(gearing.pack, cfg.front_differential),
        p(motor.pack, cfg.motor),
        p(inverter.pack, cfg.inverter),
        p(gearing.pack, cfg.reducer),
        p(gearing.pack, cfg.rear_differential),
        p(battery.pack, cfg.battery),
        p(dcdc.pack, cfg.dcdc, cfg.accessories),
        p(alternator.pack, cfg.alternator, cfg.accessories.supply),
        p(thermal.pack, cfg.thermal),
        p(driver.pack, cfg.driver),
        p(controller.pack, cfg.controller),
        p(generator.pack, cfg.generator, cfg.engine, cfg.battery),
    )
