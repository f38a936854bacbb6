"""Turn a validated ``VehicleConfig`` into the plain typed data the compiled kernel takes."""
from typing import NamedTuple

from .components import (alternator, battery, brakes, chassis, controller, dcdc, driver, engine, gearing, inverter, motor,
                         thermal, torque_converter, traction, transmission, wheels)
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


def build(cfg: VehicleConfig) -> Vehicle:
    return Vehicle(
        chassis.pack(cfg.chassis, cfg.trailer),
        wheels.pack(cfg.wheels),
        brakes.pack(cfg.brakes),
        traction.pack(cfg.traction),
        engine.pack(cfg.engine),
        transmission.pack(cfg.transmission, cfg.front_differential.ratio, cfg.wheels.front_radius_m),
        torque_converter.pack(cfg.torque_converter),
        gearing.pack(cfg.front_differential),
        motor.pack(cfg.motor),
        inverter.pack(cfg.inverter),
        gearing.pack(cfg.reducer),
        gearing.pack(cfg.rear_differential),
        battery.pack(cfg.battery),
        dcdc.pack(cfg.dcdc, cfg.accessories),
        alternator.pack(cfg.alternator, cfg.accessories.supply),
        thermal.pack(cfg.thermal),
        driver.pack(cfg.driver),
        controller.pack(cfg.controller),
    )
