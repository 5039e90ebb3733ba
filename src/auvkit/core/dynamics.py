"""Compiled 6-DOF plant: Fossen's equations of motion as an allocation-free right-hand side.

The plant (paper eq. 4 with Fossen 2021 eq. 10.x for currents) is

    M_RB nu' + C_RB(nu) nu + M_A nu_r' + C_A(nu_r) nu_r + D(nu_r) nu_r + g(q) = tau

with nu_r = nu - nu_c, nu_c = [R^T v_c; 0] for a constant, irrotational NED current v_c,
so that nu_c' = [-omega x (R^T v_c); 0]. Both Coriolis matrices use Fossen's
parametrisation from a symmetric mass matrix (Fossen 2021 eq. 6.43 / 3.63), which is
skew-symmetric for any r_G and any symmetric M_A, so nu^T C(nu) nu = 0 exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from auvkit.core import layout as L
from auvkit.core.kinematics import quat_normalize, quat_rate, quat_to_rot

N_SCRATCH = 32


@njit(cache=True)
def _coriolis_times(mflat, off, v, out, sign):  # pragma: no cover - compiled
    """out += sign * C(v) v for the mass matrix stored at mflat[off:off+36] (Fossen eq. 6.43).

    With a = M11 v1 + M12 v2 and b = M21 v1 + M22 v2, C(v) v = [v2 x a; v1 x a + v2 x b].
    """
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    b0 = 0.0
    b1 = 0.0
    b2 = 0.0
    for j in range(6):
        vj = v[j]
        a0 += mflat[off + j] * vj
        a1 += mflat[off + 6 + j] * vj
        a2 += mflat[off + 12 + j] * vj
        b0 += mflat[off + 18 + j] * vj
        b1 += mflat[off + 24 + j] * vj
        b2 += mflat[off + 30 + j] * vj
    u0 = v[0]
    u1 = v[1]
    u2 = v[2]
    w0 = v[3]
    w1 = v[4]
    w2 = v[5]
    out[0] += sign * (w1 * a2 - w2 * a1)
    out[1] += sign * (w2 * a0 - w0 * a2)
    out[2] += sign * (w0 * a1 - w1 * a0)
    out[3] += sign * (u1 * a2 - u2 * a1 + w1 * b2 - w2 * b1)
    out[4] += sign * (u2 * a0 - u0 * a2 + w2 * b0 - w0 * b2)
    out[5] += sign * (u0 * a1 - u1 * a0 + w0 * b1 - w1 * b0)


@njit(cache=True)
def generalized_forces(x, tau, p, R, nur, f):  # pragma: no cover - compiled
    """f = tau + tau_e - C nu - D nu_r - g + M_A nu_c' (all but M nu'), N and N m.

    ``R`` (3x3) receives R_b^n(q), ``nur`` (6) the relative velocity; writes ``f`` (6).
    """
    quat_to_rot(x[3:7], R)
    nu = x[7:13]
    vc0 = p[L.VC]
    vc1 = p[L.VC + 1]
    vc2 = p[L.VC + 2]
    # current in body axes: R^T v_c
    cb0 = R[0, 0] * vc0 + R[1, 0] * vc1 + R[2, 0] * vc2
    cb1 = R[0, 1] * vc0 + R[1, 1] * vc1 + R[2, 1] * vc2
    cb2 = R[0, 2] * vc0 + R[1, 2] * vc1 + R[2, 2] * vc2
    nur[0] = nu[0] - cb0
    nur[1] = nu[1] - cb1
    nur[2] = nu[2] - cb2
    nur[3] = nu[3]
    nur[4] = nu[4]
    nur[5] = nu[5]
    for i in range(6):
        f[i] = tau[i] + p[L.TAUE + i]
    if p[L.F_CRB] != 0.0:
        _coriolis_times(p, L.MRB, nu, f, -1.0)
    if p[L.F_CA] != 0.0:
        _coriolis_times(p, L.MA, nur, f, -1.0)
    # damping on the relative velocity
    for i in range(6):
        s = 0.0
        for j in range(6):
            vj = nur[j]
            s += p[L.DL + 6 * i + j] * vj + p[L.DQ + 6 * i + j] * abs(vj) * vj
        f[i] -= s
    # M_A nu_c' with nu_c' = [-(omega x c_b); 0]
    if vc0 != 0.0 or vc1 != 0.0 or vc2 != 0.0:
        d0 = -(nu[4] * cb2 - nu[5] * cb1)
        d1 = -(nu[5] * cb0 - nu[3] * cb2)
        d2 = -(nu[3] * cb1 - nu[4] * cb0)
        for i in range(6):
            f[i] += p[L.MA + 6 * i] * d0 + p[L.MA + 6 * i + 1] * d1 + p[L.MA + 6 * i + 2] * d2
    if p[L.F_G] != 0.0:
        # g = -[R^T (f_g + f_b); r_g x R^T f_g + r_b x R^T f_b], f_g = [0,0,W], f_b = [0,0,-B]
        Wt = p[L.W]
        Bt = p[L.B]
        k0 = R[2, 0]
        k1 = R[2, 1]
        k2 = R[2, 2]
        fg0 = Wt * k0
        fg1 = Wt * k1
        fg2 = Wt * k2
        fb0 = -Bt * k0
        fb1 = -Bt * k1
        fb2 = -Bt * k2
        xg = p[L.RG]
        yg = p[L.RG + 1]
        zg = p[L.RG + 2]
        xb = p[L.RB]
        yb = p[L.RB + 1]
        zb = p[L.RB + 2]
        f[0] += fg0 + fb0
        f[1] += fg1 + fb1
        f[2] += fg2 + fb2
        f[3] += (yg * fg2 - zg * fg1) + (yb * fb2 - zb * fb1)
        f[4] += (zg * fg0 - xg * fg2) + (zb * fb0 - xb * fb2)
        f[5] += (xg * fg1 - yg * fg0) + (xb * fb1 - yb * fb0)


@njit(cache=True)
def plant_rhs(x, tau, p, xdot, s):  # pragma: no cover - compiled
    """x' of the 13-state plant for body wrench ``tau`` (N, N m); writes ``xdot``.

    ``s`` is scratch of length >= ``N_SCRATCH`` (nothing is allocated here).
    """
    R = s[0:9].reshape((3, 3))
    f = s[15:21]
    generalized_forces(x, tau, p, R, s[9:15], f)
    for i in range(3):
        xdot[i] = R[i, 0] * x[7] + R[i, 1] * x[8] + R[i, 2] * x[9]
    quat_rate(x[3:7], x[10:13], xdot[3:7])
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += p[L.MINV + 6 * i + j] * f[j]
        xdot[7 + i] = s


@njit(cache=True)
def rk4_step(x, tau, p, dt, out, k, s):  # pragma: no cover - compiled
    """One classical RK4 step with zero-order-hold ``tau``; quaternion renormalised.

    ``k`` is a (5, 13) work array, ``s`` scratch (``N_SCRATCH``); ``out`` may not alias ``x``.
    """
    n = x.shape[0]
    plant_rhs(x, tau, p, k[0], s)
    for i in range(n):
        k[4, i] = x[i] + 0.5 * dt * k[0, i]
    plant_rhs(k[4], tau, p, k[1], s)
    for i in range(n):
        k[4, i] = x[i] + 0.5 * dt * k[1, i]
    plant_rhs(k[4], tau, p, k[2], s)
    for i in range(n):
        k[4, i] = x[i] + dt * k[2, i]
    plant_rhs(k[4], tau, p, k[3], s)
    h6 = dt / 6.0
    for i in range(n):
        out[i] = x[i] + h6 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
    quat_normalize(out[3:7])


@njit(cache=True)
def state_is_sane(x, max_speed, max_rate):  # pragma: no cover - compiled
    """False when x holds NaN/inf or |nu| leaves the physical bounds."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    for i in range(3):
        if abs(x[7 + i]) > max_speed or abs(x[10 + i]) > max_rate:
            return False
    return True


@njit(cache=True)
def rk4_open_loop(x0, taus, p, dt, max_speed, max_rate, out):  # pragma: no cover - compiled
    """Integrate the plant under a piecewise-constant wrench sequence ``taus`` (n, 6).

    Writes ``out`` (n + 1, 13); returns the number of valid rows (< n + 1 if it diverged).
    """
    k = np.empty((5, x0.shape[0]))
    s = np.empty(N_SCRATCH)
    out[0] = x0
    n = taus.shape[0]
    for i in range(n):
        rk4_step(out[i], taus[i], p, dt, out[i + 1], k, s)
        if not state_is_sane(out[i + 1], max_speed, max_rate):
            return i + 1
    return n + 1
