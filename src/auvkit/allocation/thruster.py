"""The force <-> shaft-speed map of a propeller thruster (Fossen 2021 eq. 9.4 in its simplest form).

The bollard-pull thrust of a fixed-pitch propeller is quadratic in its speed,
``F = k n |n|`` with ``n`` in rev/s, and the coefficient differs between forward (k_f) and
reverse (k_r) rotation. Units: N and rev/s in the core, rpm only at this boundary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auvkit.errors import ConfigError

__all__ = ["ThrusterMap"]


@dataclass(frozen=True)
class ThrusterMap:
    """F = k_f n^2 (n >= 0), F = -k_r n^2 (n < 0).

    Parameters
    ----------
    k_forward : float
        Forward thrust coefficient (N s^2 / rev^2).
    k_reverse : float
        Reverse thrust coefficient (N s^2 / rev^2).
    """

    k_forward: float
    k_reverse: float

    def __post_init__(self) -> None:
        for name in ("k_forward", "k_reverse"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"thruster map {name} must be a positive number, got {v!r}")

    @classmethod
    def from_limits(cls, max_forward: float, max_reverse: float, max_rpm: float) -> ThrusterMap:
        """The map that reaches ``max_forward`` / ``max_reverse`` (N) at ``max_rpm`` (rev/min)."""
        if not (np.isfinite(max_rpm) and max_rpm > 0):
            raise ConfigError(f"max_rpm must be a positive number, got {max_rpm!r}")
        n = max_rpm / 60.0
        return cls(k_forward=max_forward / n**2, k_reverse=max_reverse / n**2)

    def rpm_to_force(self, rpm: np.ndarray | float) -> np.ndarray:
        """Thrust (N) at shaft speed ``rpm`` (rev/min, signed)."""
        n = np.asarray(rpm, dtype=float) / 60.0
        return np.where(n >= 0, self.k_forward * n * n, -self.k_reverse * n * n)

    def force_to_rpm(self, force: np.ndarray | float) -> np.ndarray:
        """Shaft speed (rev/min, signed) that gives thrust ``force`` (N); inverse of :meth:`rpm_to_force`."""
        f = np.asarray(force, dtype=float)
        if not np.all(np.isfinite(f)):
            raise ConfigError("thrust must be finite to convert to rpm")
        n = np.where(f >= 0, np.sqrt(np.abs(f) / self.k_forward), -np.sqrt(np.abs(f) / self.k_reverse))
        return 60.0 * n
