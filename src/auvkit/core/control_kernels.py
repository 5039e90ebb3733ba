"""Compiled controller kernels and their dispatch by an integer kind.

A compiled controller is three functions of ``(t, z, cp)`` where ``z = [x (13), xc (nc)]``
holds the plant state and the controller's own states and ``cp`` its flat parameters:
``output`` writes the commanded wrench, ``derivative`` the controller-state rates (integrated
with the plant in the same RK4 step) and ``signals`` any logged values. Numba cannot cache
functions that take other functions as arguments, so the closed loop dispatches on ``kind``;
a new compiled controller adds its kind here.

Kinds:
  0  CONSTANT  tau = cp[0:6]                                  (no states, no signals)
  1  PD        pose hold, quaternion attitude error, optional g(q) compensation
  2  ADAPTIVE  adaptive trajectory tracking, paper eqs. 19-25 (:mod:`auvkit.core.adaptive_kernels`)
"""

from __future__ import annotations

from numba import njit

from auvkit.core.adaptive_kernels import adaptive_derivative, adaptive_output, adaptive_signals
from auvkit.core.dynamics import generalized_forces  # noqa: F401  (re-exported for kernels)
from auvkit.core.kinematics import quat_error, quat_to_rot

CONSTANT = 0
PD = 1
ADAPTIVE = 2

# PD parameter layout
PD_KP = 0  # 6 gains: position (N/m, body axes) and attitude (N m per unit quaternion vector)
PD_KD = 6  # 6 gains on nu (N s/m, N m s/rad)
PD_POS = 12  # target position NED (m)
PD_QUAT = 15  # target attitude quaternion
PD_GCOMP = 19  # 1.0: add g(q) computed from the plant parameters (W, B, r_G, r_B) at PD_REST
PD_REST = 20  # W, B, r_G (3), r_B (3)
PD_N = 28


@njit(cache=True)
def _pd_output(z, cp, tau, s):  # pragma: no cover - compiled
    R = s[0:9].reshape((3, 3))
    quat_to_rot(z[3:7], R)
    e = s[21:25]
    quat_error(cp[PD_QUAT : PD_QUAT + 4], z[3:7], e)
    d0 = z[0] - cp[PD_POS]
    d1 = z[1] - cp[PD_POS + 1]
    d2 = z[2] - cp[PD_POS + 2]
    for i in range(3):
        eb = R[0, i] * d0 + R[1, i] * d1 + R[2, i] * d2  # R^T (p - p_d)
        tau[i] = -cp[PD_KP + i] * eb - cp[PD_KD + i] * z[7 + i]
        tau[3 + i] = -cp[PD_KP + 3 + i] * e[1 + i] - cp[PD_KD + 3 + i] * z[10 + i]
    if cp[PD_GCOMP] != 0.0:
        Wt = cp[PD_REST]
        Bt = cp[PD_REST + 1]
        k0 = R[2, 0]
        k1 = R[2, 1]
        k2 = R[2, 2]
        xg = cp[PD_REST + 2]
        yg = cp[PD_REST + 3]
        zg = cp[PD_REST + 4]
        xb = cp[PD_REST + 5]
        yb = cp[PD_REST + 6]
        zb = cp[PD_REST + 7]
        fg0, fg1, fg2 = Wt * k0, Wt * k1, Wt * k2
        fb0, fb1, fb2 = -Bt * k0, -Bt * k1, -Bt * k2
        # tau += g(q) = -[f_g + f_b; r_g x f_g + r_b x f_b]
        tau[0] -= fg0 + fb0
        tau[1] -= fg1 + fb1
        tau[2] -= fg2 + fb2
        tau[3] -= (yg * fg2 - zg * fg1) + (yb * fb2 - zb * fb1)
        tau[4] -= (zg * fg0 - xg * fg2) + (zb * fb0 - xb * fb2)
        tau[5] -= (xg * fg1 - yg * fg0) + (xb * fb1 - yb * fb0)


@njit(cache=True)
def control_output(kind, t, z, cp, tau, s):  # pragma: no cover - compiled
    """Commanded wrench of controller ``kind`` into ``tau`` (6)."""
    if kind == CONSTANT:
        for i in range(6):
            tau[i] = cp[i]
    elif kind == PD:
        _pd_output(z, cp, tau, s)
    elif kind == ADAPTIVE:
        adaptive_output(t, z, cp, tau)
    else:
        for i in range(6):
            tau[i] = float("nan")


@njit(cache=True)
def control_derivative(kind, t, z, cp, dxc, s):  # pragma: no cover - compiled
    """Rates of the controller states (none for CONSTANT and PD)."""
    if kind == ADAPTIVE:
        adaptive_derivative(t, z, cp, dxc)
        return
    for i in range(dxc.shape[0]):
        dxc[i] = 0.0


@njit(cache=True)
def control_signals(kind, t, z, cp, out, s):  # pragma: no cover - compiled
    """Logged signals of controller ``kind`` into ``out``."""
    if kind == ADAPTIVE:
        adaptive_signals(t, z, cp, out)
        return
    for i in range(out.shape[0]):
        out[i] = 0.0
