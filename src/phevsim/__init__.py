"""phevsim: a forward-looking simulator of plug-in hybrid electric vehicles."""
from .vehicle.config import DEFAULT_VEHICLE, VehicleConfig, preset_names
from .cycles import Cycle
from .errors import InputError, SimulationError
from .core.simulate import Fault, Result, load_cycle, load_vehicle, simulate

__all__ = ["load_vehicle", "load_cycle", "simulate", "Result", "Fault", "Cycle", "VehicleConfig",
           "preset_names", "InputError", "SimulationError", "DEFAULT_VEHICLE"]
__version__ = "0.1.0"
