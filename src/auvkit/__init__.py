"""auvkit: model, identify, control and simulate autonomous underwater vehicles."""

from auvkit.model import ModelOptions, Vehicle, list_vehicles, load_vehicle

__version__ = "0.1.0"

__all__ = ["ModelOptions", "Vehicle", "__version__", "list_vehicles", "load_vehicle"]
