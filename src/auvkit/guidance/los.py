"""Line-of-sight (LOS) path following through waypoints, in 3-D (Fossen 2021 sec. 12.4).

The path is the polyline start -> waypoint 1 -> ... -> waypoint m. On segment p_k -> p_{k+1}
with azimuth ``alpha = atan2(dy, dx)`` and elevation ``beta = atan2(-dz, sqrt(dx^2 + dy^2))``
(NED, pitch up positive), the vehicle's offset from p_k in the path frame gives the
horizontal cross-track error e_y (positive to starboard of the path) and the vertical one
e_z (positive below the path). The lookahead-based LOS law (Fossen 2021 eqs. 12.68 and 12.97,
without the integral term) is

    psi_d   = alpha + atan(-e_y / Delta)
    theta_d = beta  + atan( e_z / Delta)

with lookahead distance Delta (m). A segment ends when the vehicle comes within the
acceptance radius of its end point or passes it along the track. Within one lookahead
distance of the last waypoint (or past it along the track) the law homes on that point
(pure pursuit, as the set-point guidance does), so a vehicle that misses the acceptance
sphere turns back instead of following the extended line. The speed is the top speed
times the alignment factor ``max(0, cos(theta_e) cos(psi_e))`` of the corrected eq. (46),
and on the last segment ``k |e|`` saturated, so the vehicle stops at the final waypoint
exactly as :class:`auvkit.guidance.waypoints.WaypointGuidance` does; at intermediate
waypoints it does not slow down.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from auvkit.errors import ConfigError
from auvkit.guidance.waypoints import (
    G_K,
    G_LOOKAHEAD,
    G_RADIUS,
    G_THETA_MAX,
    G_UMAX,
    N_GP,
    O_DIST,
    O_INDEX,
    O_PHI,
    O_PSI,
    O_THETA,
    O_UD,
    S_DONE,
    S_INDEX,
    S_PSI_HOLD,
    S_REACHED,
    GuidanceReference,
    _check_positive,
    wrap_angle,
)

__all__ = ["LOSGuidance", "los_step"]


@njit(cache=True)
def los_step(p, euler, wp, gp, gs, out):  # pragma: no cover - compiled
    """LOS guidance outputs ``out`` at NED position ``p`` (m), Euler angles ``euler`` (rad).

    ``wp`` is the (m + 1, 3) polyline whose first row is the start point; ``gs[S_INDEX]`` is
    the index of the active segment's end point (1..m).
    """
    m = wp.shape[0]
    if gs[S_INDEX] < 1.0:
        gs[S_INDEX] = 1.0
    idx = int(gs[S_INDEX])
    while gs[S_DONE] == 0.0:
        a0 = wp[idx - 1, 0]
        a1 = wp[idx - 1, 1]
        a2 = wp[idx - 1, 2]
        d0 = wp[idx, 0] - a0
        d1 = wp[idx, 1] - a1
        d2 = wp[idx, 2] - a2
        seg = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        r0 = p[0] - wp[idx, 0]
        r1 = p[1] - wp[idx, 1]
        r2 = p[2] - wp[idx, 2]
        dist = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        along = ((p[0] - a0) * d0 + (p[1] - a1) * d1 + (p[2] - a2) * d2) / max(seg, 1e-12)
        last = idx == m - 1
        if dist < gp[G_RADIUS] or (not last and along >= seg):
            gs[S_REACHED] += 1.0
            if last:
                gs[S_DONE] = 1.0
                gs[S_PSI_HOLD] = euler[2]
            else:
                idx += 1
                gs[S_INDEX] = idx
            continue
        break
    out[O_PHI] = 0.0
    out[O_INDEX] = idx - 1  # index into the waypoints proper (without the start point)
    r0 = wp[idx, 0] - p[0]
    r1 = wp[idx, 1] - p[1]
    r2 = wp[idx, 2] - p[2]
    dist = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    out[O_DIST] = dist
    if gs[S_DONE] != 0.0:
        out[O_UD] = 0.0
        out[O_THETA] = 0.0
        out[O_PSI] = gs[S_PSI_HOLD]
        return
    d0 = wp[idx, 0] - wp[idx - 1, 0]
    d1 = wp[idx, 1] - wp[idx - 1, 1]
    d2 = wp[idx, 2] - wp[idx - 1, 2]
    tm = gp[G_THETA_MAX]
    if idx == m - 1:
        seg = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        along = ((p[0] - wp[idx - 1, 0]) * d0 + (p[1] - wp[idx - 1, 1]) * d1
                 + (p[2] - wp[idx - 1, 2]) * d2) / max(seg, 1e-12)
        if dist < gp[G_LOOKAHEAD] or along >= seg:
            # final approach: home on the last waypoint (pure pursuit), as the set-point guidance
            psi_d = math.atan2(r1, r0)
            theta_d = min(max(math.atan2(-r2, math.sqrt(r0 * r0 + r1 * r1)), -tm), tm)
            out[O_PSI] = psi_d
            out[O_THETA] = theta_d
            align = math.cos(theta_d - euler[1]) * math.cos(wrap_angle(psi_d - euler[2]))
            out[O_UD] = min(gp[G_UMAX], gp[G_K] * dist) * max(0.0, align)
            return
    alpha = math.atan2(d1, d0)
    beta = math.atan2(-d2, math.sqrt(d0 * d0 + d1 * d1))
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    cb = math.cos(beta)
    sb = math.sin(beta)
    q0 = p[0] - wp[idx - 1, 0]
    q1 = p[1] - wp[idx - 1, 1]
    q2 = p[2] - wp[idx - 1, 2]
    e_y = -sa * q0 + ca * q1
    e_z = sb * ca * q0 + sb * sa * q1 + cb * q2
    delta = gp[G_LOOKAHEAD]
    psi_d = wrap_angle(alpha + math.atan(-e_y / delta))
    theta_d = beta + math.atan(e_z / delta)
    theta_d = min(max(theta_d, -tm), tm)
    out[O_PSI] = psi_d
    out[O_THETA] = theta_d
    u = gp[G_UMAX]
    if idx == m - 1:
        u = min(u, gp[G_K] * dist)
    align = math.cos(theta_d - euler[1]) * math.cos(wrap_angle(psi_d - euler[2]))
    out[O_UD] = u * max(0.0, align)


class LOSGuidance(GuidanceReference):
    """Lookahead LOS guidance along the polyline ``start -> waypoints``.

    Parameters
    ----------
    waypoints : (m, 3) array
        Waypoints in NED (m), visited in order.
    start : (3,) array or None
        Where the path begins (m, NED), normally the vehicle's start position; None: the
        position where the guidance is first evaluated in a run.
    lookahead : float
        Lookahead distance Delta (m); Fossen recommends 1.5-2.5 vehicle lengths and more.
    k : float
        Final-approach speed gain (1/s): u_d = k |e| near the last waypoint.
    max_speed : float
        Cruise speed (m/s), Table 1's 0.6 m/s.
    acceptance_radius : float
        Waypoint acceptance radius (m).
    theta_max : float
        Largest pitch command (rad).
    """

    def __init__(
        self,
        waypoints: Sequence[Sequence[float]] | np.ndarray,
        start: Sequence[float] | np.ndarray | None,
        *,
        lookahead: float = 2.0,
        k: float = 0.2,
        max_speed: float = 0.6,
        acceptance_radius: float = 0.5,
        theta_max: float = math.radians(45.0),
    ) -> None:
        wp = np.asarray(waypoints, dtype=float)
        gp = np.zeros(N_GP)
        gp[G_K] = _check_positive("k", k)
        gp[G_UMAX] = _check_positive("max_speed", max_speed)
        gp[G_RADIUS] = _check_positive("acceptance_radius", acceptance_radius)
        gp[G_THETA_MAX] = _check_positive("theta_max", theta_max)
        gp[G_LOOKAHEAD] = _check_positive("lookahead", lookahead)
        if theta_max >= math.pi / 2:
            raise ConfigError("guidance theta_max must be below pi/2 (Euler singularity)")
        super().__init__(wp, gp)
        self.fixed_start = start is not None
        self.path: np.ndarray | None = None
        if start is not None:
            self.set_start(start)
        self.state[S_INDEX] = 1.0

    def set_start(self, start: Sequence[float] | np.ndarray) -> None:
        """Begin the polyline at ``start`` (m, NED)."""
        s = np.asarray(start, dtype=float).reshape(-1)
        if s.shape != (3,) or not np.all(np.isfinite(s)):
            raise ConfigError(f"LOS start must be a finite [x, y, z] (m, NED), got {start!r}")
        poly = np.vstack([s, self.waypoints])
        seg = np.linalg.norm(np.diff(poly, axis=0), axis=1)
        if np.any(seg < 1e-9):
            i = int(np.argmin(seg))
            where = "the start point" if i == 0 else f"waypoint {i}"
            raise ConfigError(f"LOS waypoint {i + 1} coincides with {where}: no path direction")
        self.path = poly

    def reset(self) -> None:
        """Back to the first segment (and, without a fixed start, forget the start point)."""
        super().reset()
        self.state[S_INDEX] = 1.0
        if not self.fixed_start:
            self.path = None

    def _kernel(self, p: np.ndarray, euler: np.ndarray, out: np.ndarray) -> None:
        if self.path is None:
            self.set_start(p)
        assert self.path is not None
        los_step(p, euler, self.path, self.gp, self.state, out)
