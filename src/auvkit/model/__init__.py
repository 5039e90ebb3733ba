"""The validated vehicle description and its Fossen model."""

from auvkit.model.config import VehicleConfig
from auvkit.model.loader import list_vehicles, load_vehicle, load_vehicle_config, save_vehicle_config
from auvkit.model.vehicle import ModelOptions, Vehicle

__all__ = [
    "ModelOptions",
    "Vehicle",
    "VehicleConfig",
    "list_vehicles",
    "load_vehicle",
    "load_vehicle_config",
    "save_vehicle_config",
]
