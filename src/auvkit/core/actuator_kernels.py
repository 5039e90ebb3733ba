"""Compiled actuator kernels: the map from commanded to applied wrench, by integer kind.

Kinds:
  0  IDEAL  tau_applied = tau_cmd (no thrusters modelled)
"""

from __future__ import annotations

from numba import njit

IDEAL = 0


@njit(cache=True)
def actuate(kind, t, ap, tau_cmd, tau, forces):  # pragma: no cover - compiled
    """Applied wrench ``tau`` (6) and thruster forces ``forces`` for a commanded wrench."""
    for i in range(6):
        tau[i] = tau_cmd[i]
    for i in range(forces.shape[0]):
        forces[i] = 0.0
