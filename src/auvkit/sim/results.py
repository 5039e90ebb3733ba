"""The results of a simulation: what plotting, reports and files read."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvkit.core import layout as L
from auvkit.model.kinematics import quat_to_euler_rows

__all__ = ["SimulationResult"]

_DOF = ("surge", "sway", "heave", "roll", "pitch", "yaw")


@dataclass
class SimulationResult:
    """Time series of one run (grid points ``t``); arrays are views of preallocated storage.

    Attributes
    ----------
    t : (n,) time (s)
    x : (n, 13) plant state [p_n (m), q, nu (m/s, rad/s)]
    xc : (n, nc) controller states
    xa : (n, na) actuator states (e.g. the lagged thruster forces, N)
    tau_cmd : (n, 6) commanded wrench (N, N m)
    tau : (n, 6) applied wrench (N, N m)
    forces : (n, nf) thruster forces (N)
    signals : name -> (n,) logged controller signals
    status : "ok" or "diverged" (or another failure word); message explains it
    """

    t: np.ndarray
    x: np.ndarray
    xc: np.ndarray
    tau_cmd: np.ndarray
    tau: np.ndarray
    forces: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    force_names: tuple[str, ...] = ()
    status: str = "ok"
    message: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    xa: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def ok(self) -> bool:
        """True when the run reached its final time."""
        return self.status == "ok"

    @property
    def position(self) -> np.ndarray:
        """(n, 3) NED position (m)."""
        return self.x[:, L.POS : L.POS + 3]

    @property
    def quaternion(self) -> np.ndarray:
        """(n, 4) unit quaternion body->NED, scalar first."""
        return self.x[:, L.QUAT : L.QUAT + 4]

    @property
    def nu(self) -> np.ndarray:
        """(n, 6) body velocity (m/s, rad/s)."""
        return self.x[:, L.NU : L.NU + 6]

    @property
    def euler(self) -> np.ndarray:
        """(n, 3) ZYX Euler angles (rad) computed from the quaternion."""
        return quat_to_euler_rows(self.quaternion)

    @property
    def eta(self) -> np.ndarray:
        """(n, 6) pose [x, y, z, phi, theta, psi] (m, rad)."""
        return np.hstack([self.position, self.euler])

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def to_xarray(self) -> Any:
        """An ``xarray.Dataset`` with units and long names (see :mod:`auvkit.io.netcdf`)."""
        from auvkit.io.netcdf import result_to_dataset

        return result_to_dataset(self)
