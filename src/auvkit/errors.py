"""Exceptions of auvkit. Each carries a one-line message meant for the user."""

from __future__ import annotations

__all__ = [
    "AuvkitError",
    "ConfigError",
    "DivergenceError",
    "KinematicSingularityError",
    "MissingExtraError",
    "VehicleFileError",
]


class AuvkitError(Exception):
    """Base class: an error whose message is a complete, one-line explanation."""


class ConfigError(AuvkitError, ValueError):
    """A configuration (scenario, study, vehicle) file or object is invalid."""


class VehicleFileError(ConfigError):
    """A vehicle file is invalid; the message names the file, the field and the problem."""


class KinematicSingularityError(AuvkitError, ValueError):
    """Euler-angle kinematics evaluated at (or too near) theta = +-90 deg."""


class MissingExtraError(AuvkitError, ImportError):
    """An optional dependency group is not installed."""


class DivergenceError(AuvkitError, RuntimeError):
    """A simulation produced NaN or left the physical bounds."""

    def __init__(self, message: str, time: float, state: object = None) -> None:
        super().__init__(message)
        self.time = time
        self.state = state
