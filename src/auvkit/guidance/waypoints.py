"""Set-point (waypoint) guidance of paper Sec. 5.1, eqs. (45)-(50), with its geometry corrected.

The vehicle at A steers its nose at set-point B and sets its surge speed from the distance:

    e = eta_1B - eta_1A                                              (45)
    u_d = sat_{u_max}(k |e|) * max(0, cos(theta_e) cos(psi_e))^p     (46), corrected (p = 1)
    phi_d = 0                                                        (47)
    theta_d = atan2(-e_3, sqrt(e_1^2 + e_2^2)), |theta_d| <= theta_max (48), corrected
    psi_d = atan2(e_2, e_1)                                          (49)

Corrections (see docs/guidance.md):

* (46) uses the norm |e| of the error vector, and the printed division by
  ``cos(theta_e) cos(psi_e)`` (singular at pi/2, and full speed when the nose points away
  from B) is replaced by a multiplication: the vehicle slows down while it turns toward B and
  its along-line speed never exceeds ``k |e|``. The speed saturates at the 0.6 m/s of Table 1.
  ``speed_law="paper"`` keeps the printed division, saturated, for comparison.
* (48) ``atan(e_3 / e_1)`` ignores the sway distance and the NED sign (z is down, pitch up is
  positive): the pitch that points the nose at B is ``atan2(-e_3, horizontal distance)``.
* Yaw errors are wrapped to (-pi, pi] instead of taking psi_d mod 2 pi (eq. 49).

Switching: when |e| drops below the acceptance radius the next set-point becomes B
(Sec. 5.3: "automatically selects the next set point"). At the last set-point the guidance
holds: u_d = 0, theta_d = 0 and the heading it had on arrival, so the vehicle does not orbit.
The speed command ``k |e|`` is itself the final-approach slow-down: the vehicle arrives at
``k * acceptance_radius``, slow enough to stop inside the radius.

The kernel :func:`waypoint_step` is compiled (numba) and works on plain arrays, so that the
same code serves the Python block and a compiled loop.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from auvkit.core.kinematics import quat_to_euler
from auvkit.errors import ConfigError

__all__ = ["GuidanceReference", "WaypointGuidance", "waypoint_step"]

# guidance parameter vector gp
G_K = 0  # k of eq. (46) (1/s)
G_UMAX = 1  # top speed (m/s), Table 1
G_RADIUS = 2  # acceptance radius (m)
G_THETA_MAX = 3  # pitch command limit (rad)
G_LAW = 4  # 0: corrected (aligned) speed law, 1: the paper's division, saturated
G_LOOKAHEAD = 5  # LOS lookahead distance (m) (LOS only)
G_ALIGN_POW = 6  # exponent p of the alignment factor max(0, cos theta_e cos psi_e)^p
N_GP = 7

# guidance state gs (a discrete state latched by the kernel)
S_INDEX = 0  # active set-point
S_DONE = 1  # 1.0 once the last set-point is reached
S_PSI_HOLD = 2  # heading held at the last set-point (rad)
S_REACHED = 3  # number of set-points reached
N_GS = 4

# output vector
O_UD = 0  # u_d (m/s)
O_PHI = 1  # phi_d (rad)
O_THETA = 2  # theta_d (rad)
O_PSI = 3  # psi_d (rad)
O_DIST = 4  # |e| to the active set-point (m)
O_INDEX = 5  # active set-point index
N_OUT = 6


@njit(cache=True)
def wrap_angle(a):  # pragma: no cover - compiled
    """Angle wrapped to (-pi, pi] (rad)."""
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


@njit(cache=True)
def speed_command(dist, theta_e, psi_e, gp):  # pragma: no cover - compiled
    """u_d (m/s) of the corrected eq. (46) (or the printed one, saturated, when G_LAW = 1)."""
    align = math.cos(theta_e) * math.cos(psi_e)
    u = gp[G_K] * dist
    if gp[G_LAW] == 1.0:
        if align > 1e-6:
            u = u / align
        else:
            u = gp[G_UMAX]
        return min(u, gp[G_UMAX])
    return min(u, gp[G_UMAX]) * max(0.0, align) ** gp[G_ALIGN_POW]


@njit(cache=True)
def waypoint_step(p, euler, wp, gp, gs, out):  # pragma: no cover - compiled
    """Guidance outputs ``out`` (N_OUT) at NED position ``p`` (m) and Euler angles ``euler`` (rad).

    ``wp`` is the (m, 3) array of set-points (NED, m), ``gp`` the parameters and ``gs`` the
    latched state (updated in place: switching to the next set-point, completion).
    """
    m = wp.shape[0]
    idx = int(gs[S_INDEX])
    e0 = wp[idx, 0] - p[0]
    e1 = wp[idx, 1] - p[1]
    e2 = wp[idx, 2] - p[2]
    dist = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    while gs[S_DONE] == 0.0 and dist < gp[G_RADIUS]:
        gs[S_REACHED] += 1.0
        if idx + 1 < m:
            idx += 1
            gs[S_INDEX] = idx
            e0 = wp[idx, 0] - p[0]
            e1 = wp[idx, 1] - p[1]
            e2 = wp[idx, 2] - p[2]
            dist = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        else:
            gs[S_DONE] = 1.0
            gs[S_PSI_HOLD] = euler[2]
    out[O_PHI] = 0.0
    out[O_DIST] = dist
    out[O_INDEX] = idx
    if gs[S_DONE] != 0.0:
        out[O_UD] = 0.0
        out[O_THETA] = 0.0
        out[O_PSI] = gs[S_PSI_HOLD]
        return
    h = math.sqrt(e0 * e0 + e1 * e1)
    theta_d = math.atan2(-e2, h)
    tm = gp[G_THETA_MAX]
    theta_d = min(max(theta_d, -tm), tm)
    psi_d = math.atan2(e1, e0)
    out[O_THETA] = theta_d
    out[O_PSI] = psi_d
    out[O_UD] = speed_command(dist, theta_d - euler[1], wrap_angle(psi_d - euler[2]), gp)


class GuidanceReference:
    """Shared machinery of a guidance law: parameters, latched state, evaluation on a plant state."""

    def __init__(self, waypoints: Sequence[Sequence[float]] | np.ndarray, gp: np.ndarray) -> None:
        wp = np.asarray(waypoints, dtype=float)
        if wp.ndim != 2 or wp.shape[1] != 3 or wp.shape[0] == 0:
            raise ConfigError(f"waypoints must be a list of [x, y, z] points (m, NED), got shape {wp.shape}")
        bad = np.argwhere(~np.isfinite(wp))
        if bad.size:
            i = int(bad[0, 0])
            raise ConfigError(f"waypoint {i + 1} is not finite: {wp[i].tolist()}")
        self.waypoints = wp
        self.gp = gp
        self.state = np.zeros(N_GS)

    def reset(self) -> None:
        """Back to the first set-point (start of a run)."""
        self.state = np.zeros(N_GS)

    @property
    def done(self) -> bool:
        """True once the last set-point is reached."""
        return bool(self.state[S_DONE])

    def _kernel(self, p: np.ndarray, euler: np.ndarray, out: np.ndarray) -> None:
        waypoint_step(p, euler, self.waypoints, self.gp, self.state, out)

    def reference(self, x: np.ndarray) -> np.ndarray:
        """Outputs [u_d (m/s), phi_d, theta_d, psi_d (rad), |e| (m), index] at plant state ``x``."""
        x = np.asarray(x, dtype=float)
        if not np.all(np.isfinite(x[:7])):
            raise ConfigError("guidance: the vehicle position or attitude is not finite")
        eul = np.empty(3)
        quat_to_euler(x[3:7], eul)
        out = np.empty(N_OUT)
        self._kernel(x[:3], eul, out)
        return out


def _check_positive(name: str, value: float) -> float:
    if not (np.isfinite(value) and value > 0):
        raise ConfigError(f"guidance {name} must be a positive number, got {value!r}")
    return float(value)


class WaypointGuidance(GuidanceReference):
    """The paper's set-point guidance (eqs. 45-50, corrected) through a list of set-points.

    Parameters
    ----------
    waypoints : (m, 3) array
        Set-points B in NED (m), visited in order (Table 7).
    k : float
        Speed gain of eq. (46) (1/s): u_d = k |e| below saturation.
    max_speed : float
        Saturation of the speed command (m/s); 0.6 m/s in Table 1.
    acceptance_radius : float
        Distance (m) at which a set-point counts as reached (the paper gives none).
    theta_max : float
        Largest pitch command (rad).
    speed_law : {"aligned", "paper"}
        The corrected eq. (46) or the printed one with saturation.
    align_power : float
        Exponent p of the alignment factor ``max(0, cos theta_e cos psi_e)^p`` (1: the corrected
        eq. 46; larger values slow the vehicle more while it turns).
    """

    def __init__(
        self,
        waypoints: Sequence[Sequence[float]] | np.ndarray,
        *,
        k: float = 0.2,
        max_speed: float = 0.6,
        acceptance_radius: float = 0.5,
        theta_max: float = math.radians(45.0),
        speed_law: str = "aligned",
        align_power: float = 1.0,
    ) -> None:
        if speed_law not in ("aligned", "paper"):
            raise ConfigError(f"speed_law must be 'aligned' or 'paper', got {speed_law!r}")
        gp = np.zeros(N_GP)
        gp[G_K] = _check_positive("k", k)
        gp[G_UMAX] = _check_positive("max_speed", max_speed)
        gp[G_RADIUS] = _check_positive("acceptance_radius", acceptance_radius)
        gp[G_THETA_MAX] = _check_positive("theta_max", theta_max)
        if theta_max >= math.pi / 2:
            raise ConfigError("guidance theta_max must be below pi/2 (Euler singularity)")
        gp[G_LAW] = 1.0 if speed_law == "paper" else 0.0
        gp[G_ALIGN_POW] = _check_positive("align_power", align_power)
        super().__init__(waypoints, gp)
