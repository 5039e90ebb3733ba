"""Compiled 6-DOF plant: Fossen's equations of motion as an allocation-free right-hand side.

The plant (paper eq. 4 with Fossen 2021 eq. 10.x for currents) is

    M_RB nu' + C_RB(nu) nu + M_A nu_r' + C_A(nu_r) nu_r + D(nu_r) nu_r + g(q) = tau + tau_hull(nu_r)

with nu_r = nu - nu_c, nu_c = [R^T v_c; 0] for a constant, irrotational NED current v_c,
so that nu_c' = [-omega x (R^T v_c); 0]. Both Coriolis matrices use Fossen's
parametrisation from a symmetric mass matrix (Fossen 2021 eq. 6.43 / 3.63), which is
skew-symmetric for any r_G and any symmetric M_A, so nu^T C(nu) nu = 0 exactly.
tau_hull (:func:`hull_forces`: hull lift and drag, cross-flow drag, the faded surge damping)
is the slender-body model of a torpedo AUV; it is gated by the flag ``F_HULL`` of the
parameter vector, so a vehicle without it (bandara) runs exactly the code it ran before.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from auvkit._frame_stack import deep_compile
from auvkit.core import layout as L
from auvkit.core.kinematics import quat_normalize, quat_to_rot

N_SCRATCH = 32


@njit(cache=True, _nrt=False)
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


@njit(cache=True, inline="always", _nrt=False)
def _strip_integrals(v, r, a, b):  # pragma: no cover - compiled
    """(I0, I1) = (int_a^b |v + x r| (v + x r) dx, int_a^b x |v + x r| (v + x r) dx), exactly.

    The integrand changes sign at most once, at x0 = -v / r: on each piece it is a signed
    polynomial, integrated in closed form (m^3/s^2 and m^4/s^2).
    """
    i0 = 0.0
    i1 = 0.0
    lo = a
    for piece in range(2):
        hi = b
        # a root inside (a, b) only if the ends differ in sign: no division otherwise
        if piece == 0 and (v + a * r) * (v + b * r) < 0.0:
            hi = -v / r
        if hi <= lo:
            break
        xm = 0.5 * (lo + hi)
        sg = 1.0 if v + xm * r >= 0.0 else -1.0
        d1 = hi - lo
        d2 = hi * hi - lo * lo
        d3 = hi * hi * hi - lo * lo * lo
        d4 = hi * hi * hi * hi - lo * lo * lo * lo
        i0 += sg * (v * v * d1 + v * r * d2 + r * r * d3 / 3.0)
        i1 += sg * (0.5 * v * v * d2 + 2.0 * v * r * d3 / 3.0 + 0.25 * r * r * d4)
        lo = hi
    return i0, i1


@njit(cache=True, _nrt=False)
def hull_forces(p, n0, n1, n2, wp, wq, wr, a0, a1, a2):  # pragma: no cover - compiled
    """Slender-hull terms added to f (N, N m) for the relative velocity nu_r = [n0..n2, wp, wq, wr].

    ``(a0, a1, a2)`` are the first three rows of M_A nu_r (the caller's C_A(nu_r) nu_r has them;
    they are read only when the Munk entries are dropped).

    * hull lift and drag against the angle of attack alpha = atan2(w_r, u_r) (Fossen 2021
      Sec. 8.4.2 after Beard & McLain 2012 eqs. 4.6-4.10): CL = CL_alpha alpha,
      CD = CD_0 + k CL^2, F = 1/2 rho S U_r^2 C, rotated from flow to body axes;
    * cross-flow drag by strip theory (Fossen 2021 Sec. 6.7): per unit length
      -1/2 rho Cd_2D D |v(x)| v(x) with v(x) = v + x r (horizontal) and w(x) = w - x q
      (vertical), integrated exactly over the hull's length;
    * the surge linear damping faded as exp(-FADE U_r) (it models laminar low-speed drag;
      Fossen's remus100.m): the plant's D_l[0, 0] u_r is given back by (1 - exp(-FADE U_r));
    * with F_NOMUNK the C_A terms that carry the Munk moments are taken back out of
      C_A(nu_r) nu_r (Fossen's remus100: "CA-terms in roll, pitch and yaw can destabilize the
      model if quadratic rotational damping is missing").
    """
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    f3 = 0.0
    f4 = 0.0
    f5 = 0.0
    ur2 = n0 * n0 + n1 * n1 + n2 * n2
    qs = p[L.HL_Q]
    if qs != 0.0 and ur2 > 0.0:
        alpha = math.atan2(n2, n0)
        cl = p[L.HL_CLA] * alpha
        cd = p[L.HL_CD0] + p[L.HL_K] * cl * cl
        uxz = math.sqrt(n0 * n0 + n2 * n2)
        ca = n0 / uxz if uxz > 0.0 else 1.0
        sa = n2 / uxz if uxz > 0.0 else 0.0
        fd = qs * ur2 * cd
        fl = qs * ur2 * cl
        f0 += -ca * fd + sa * fl
        f2 += -sa * fd - ca * fl
    xa = p[L.CF_XA]
    xf = p[L.CF_XF]
    ch = p[L.CF_H]
    if ch != 0.0:
        i0, i1 = _strip_integrals(n1, wr, xa, xf)
        f1 -= ch * i0
        f5 -= ch * i1
    cv = p[L.CF_V]
    if cv != 0.0:
        i0, i1 = _strip_integrals(n2, -wq, xa, xf)
        f2 -= cv * i0
        f4 += cv * i1
    fade = p[L.FADE]
    if fade != 0.0:
        f0 += (1.0 - math.exp(-fade * math.sqrt(ur2))) * p[L.DL] * n0
    if p[L.F_NOMUNK] != 0.0 and p[L.F_CA] != 0.0:
        # the entries C_A[0,4], C_A[0,5], C_A[1,5], C_A[2,4], C_A[4,0], C_A[4,2], C_A[5,0], C_A[5,1]
        f0 += a2 * wq - a1 * wr
        f1 += a0 * wr
        f2 -= a0 * wq
        f4 += -a2 * n0 + a0 * n2
        f5 += a1 * n0 - a0 * n1
    return f0, f1, f2, f3, f4, f5


@njit(cache=True, _nrt=False)
def generalized_forces(x, tau, p, R, nur, f):  # pragma: no cover - compiled
    """f = tau + tau_e - C nu - D nu_r - g + M_A nu_c' (all but M nu'), N and N m.

    ``R`` (3x3) receives R_b^n(q / |q|), ``nur`` (6) the relative velocity; writes ``f`` (6).
    The readable form; :func:`plant_rhs` computes the same on scalars (a test holds them equal).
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
    if p[L.F_HULL] != 0.0:
        o = L.MA
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for j in range(6):
            a0 += p[o + j] * nur[j]
            a1 += p[o + 6 + j] * nur[j]
            a2 += p[o + 12 + j] * nur[j]
        h0, h1, h2, h3, h4, h5 = hull_forces(p, nur[0], nur[1], nur[2], nur[3], nur[4], nur[5], a0, a1, a2)
        f[0] += h0
        f[1] += h1
        f[2] += h2
        f[3] += h3
        f[4] += h4
        f[5] += h5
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


@njit(cache=True, _nrt=False)
def plant_rhs_current(x, tau, p, vc0, vc1, vc2, ac0, ac1, ac2, xdot, s):  # pragma: no cover - compiled
    """x' of the 13-state plant for body wrench ``tau`` (N, N m) in the current ``vc`` (NED, m/s).

    ``ac`` (NED, m/s^2) is the current's rate along the vehicle's path, dv_c/dt = partial_t v_c +
    (grad v_c) p' (Fossen 2021 Sec. 10.3), so that nu_c' = [R^T a_c - omega x (R^T v_c); 0] enters
    the added-mass term M_A nu_c'. :func:`plant_rhs` is this function with the constant current
    of ``p`` and a_c = 0. Writes ``xdot``.

    ``s`` is scratch of length >= ``N_SCRATCH``; only ``s[0:21]`` is touched: on return it
    holds R_b^n(q) (row-major, ``s[0:9]``), nu_r (``s[9:15]``) and the generalized force
    f = M nu' (``s[15:21]``), exactly as :func:`generalized_forces` computes them. Nothing
    is allocated. This is :func:`generalized_forces` followed by the kinematics and
    nu' = M^-1 f, written out on scalars (no array views, no per-call reshape): the hot path.
    """
    # rotation of q / |q| (Fossen 2021 eq. 2.72), as core.kinematics.quat_to_rot
    e0 = x[3]
    e1 = x[4]
    e2 = x[5]
    e3 = x[6]
    c = 2.0 / (e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
    r00 = 1.0 - c * (e2 * e2 + e3 * e3)
    r01 = c * (e1 * e2 - e3 * e0)
    r02 = c * (e1 * e3 + e2 * e0)
    r10 = c * (e1 * e2 + e3 * e0)
    r11 = 1.0 - c * (e1 * e1 + e3 * e3)
    r12 = c * (e2 * e3 - e1 * e0)
    r20 = c * (e1 * e3 - e2 * e0)
    r21 = c * (e2 * e3 + e1 * e0)
    r22 = 1.0 - c * (e1 * e1 + e2 * e2)
    s[0] = r00
    s[1] = r01
    s[2] = r02
    s[3] = r10
    s[4] = r11
    s[5] = r12
    s[6] = r20
    s[7] = r21
    s[8] = r22
    u = x[7]
    v = x[8]
    w = x[9]
    wp = x[10]
    wq = x[11]
    wr = x[12]
    # current in body axes c_b = R^T v_c and nu_r = nu - [c_b; 0]
    cb0 = r00 * vc0 + r10 * vc1 + r20 * vc2
    cb1 = r01 * vc0 + r11 * vc1 + r21 * vc2
    cb2 = r02 * vc0 + r12 * vc1 + r22 * vc2
    n0 = u - cb0
    n1 = v - cb1
    n2 = w - cb2
    s[9] = n0
    s[10] = n1
    s[11] = n2
    s[12] = wp
    s[13] = wq
    s[14] = wr
    f0 = tau[0] + p[L.TAUE]
    f1 = tau[1] + p[L.TAUE + 1]
    f2 = tau[2] + p[L.TAUE + 2]
    f3 = tau[3] + p[L.TAUE + 3]
    f4 = tau[4] + p[L.TAUE + 4]
    f5 = tau[5] + p[L.TAUE + 5]
    if p[L.F_CRB] != 0.0:
        # C_RB(nu) nu = [w x a; v1 x a + w x b], a = M11 v1 + M12 w, b = M21 v1 + M22 w (eq. 6.43)
        o = L.MRB
        a0 = p[o] * u + p[o + 1] * v + p[o + 2] * w + p[o + 3] * wp + p[o + 4] * wq + p[o + 5] * wr
        a1 = p[o + 6] * u + p[o + 7] * v + p[o + 8] * w + p[o + 9] * wp + p[o + 10] * wq + p[o + 11] * wr
        a2 = p[o + 12] * u + p[o + 13] * v + p[o + 14] * w + p[o + 15] * wp + p[o + 16] * wq + p[o + 17] * wr
        b0 = p[o + 18] * u + p[o + 19] * v + p[o + 20] * w + p[o + 21] * wp + p[o + 22] * wq + p[o + 23] * wr
        b1 = p[o + 24] * u + p[o + 25] * v + p[o + 26] * w + p[o + 27] * wp + p[o + 28] * wq + p[o + 29] * wr
        b2 = p[o + 30] * u + p[o + 31] * v + p[o + 32] * w + p[o + 33] * wp + p[o + 34] * wq + p[o + 35] * wr
        f0 -= wq * a2 - wr * a1
        f1 -= wr * a0 - wp * a2
        f2 -= wp * a1 - wq * a0
        f3 -= v * a2 - w * a1 + wq * b2 - wr * b1
        f4 -= w * a0 - u * a2 + wr * b0 - wp * b2
        f5 -= u * a1 - v * a0 + wp * b1 - wq * b0
    a0 = 0.0  # the first rows of M_A nu_r, kept for the hull terms (Munk entries)
    a1 = 0.0
    a2 = 0.0
    if p[L.F_CA] != 0.0:
        # C_A(nu_r) nu_r, the same parametrisation on M_A
        o = L.MA
        a0 = p[o] * n0 + p[o + 1] * n1 + p[o + 2] * n2 + p[o + 3] * wp + p[o + 4] * wq + p[o + 5] * wr
        a1 = p[o + 6] * n0 + p[o + 7] * n1 + p[o + 8] * n2 + p[o + 9] * wp + p[o + 10] * wq + p[o + 11] * wr
        a2 = (
            p[o + 12] * n0 + p[o + 13] * n1 + p[o + 14] * n2
            + p[o + 15] * wp + p[o + 16] * wq + p[o + 17] * wr
        )
        b0 = (
            p[o + 18] * n0 + p[o + 19] * n1 + p[o + 20] * n2
            + p[o + 21] * wp + p[o + 22] * wq + p[o + 23] * wr
        )
        b1 = (
            p[o + 24] * n0 + p[o + 25] * n1 + p[o + 26] * n2
            + p[o + 27] * wp + p[o + 28] * wq + p[o + 29] * wr
        )
        b2 = (
            p[o + 30] * n0 + p[o + 31] * n1 + p[o + 32] * n2
            + p[o + 33] * wp + p[o + 34] * wq + p[o + 35] * wr
        )
        f0 -= wq * a2 - wr * a1
        f1 -= wr * a0 - wp * a2
        f2 -= wp * a1 - wq * a0
        f3 -= n1 * a2 - n2 * a1 + wq * b2 - wr * b1
        f4 -= n2 * a0 - n0 * a2 + wr * b0 - wp * b2
        f5 -= n0 * a1 - n1 * a0 + wp * b1 - wq * b0
    # damping on the relative velocity: D_l nu_r + D_q (|nu_r| nu_r)
    q0 = abs(n0) * n0
    q1 = abs(n1) * n1
    q2 = abs(n2) * n2
    q3 = abs(wp) * wp
    q4 = abs(wq) * wq
    q5 = abs(wr) * wr
    for i in range(6):
        o = L.DL + 6 * i
        k = L.DQ + 6 * i
        s[15 + i] = (
            p[o] * n0 + p[o + 1] * n1 + p[o + 2] * n2 + p[o + 3] * wp + p[o + 4] * wq + p[o + 5] * wr
            + p[k] * q0 + p[k + 1] * q1 + p[k + 2] * q2 + p[k + 3] * q3 + p[k + 4] * q4 + p[k + 5] * q5
        )
    f0 -= s[15]
    f1 -= s[16]
    f2 -= s[17]
    f3 -= s[18]
    f4 -= s[19]
    f5 -= s[20]
    if p[L.F_HULL] != 0.0:
        h0, h1, h2, h3, h4, h5 = hull_forces(p, n0, n1, n2, wp, wq, wr, a0, a1, a2)
        f0 += h0
        f1 += h1
        f2 += h2
        f3 += h3
        f4 += h4
        f5 += h5
    # M_A nu_c' with nu_c' = [R^T a_c - (omega x c_b); 0] (irrotational current)
    if vc0 != 0.0 or vc1 != 0.0 or vc2 != 0.0 or ac0 != 0.0 or ac1 != 0.0 or ac2 != 0.0:
        d0 = -(wq * cb2 - wr * cb1)
        d1 = -(wr * cb0 - wp * cb2)
        d2 = -(wp * cb1 - wq * cb0)
        if ac0 != 0.0 or ac1 != 0.0 or ac2 != 0.0:
            d0 += r00 * ac0 + r10 * ac1 + r20 * ac2
            d1 += r01 * ac0 + r11 * ac1 + r21 * ac2
            d2 += r02 * ac0 + r12 * ac1 + r22 * ac2
        o = L.MA
        f0 += p[o] * d0 + p[o + 1] * d1 + p[o + 2] * d2
        f1 += p[o + 6] * d0 + p[o + 7] * d1 + p[o + 8] * d2
        f2 += p[o + 12] * d0 + p[o + 13] * d1 + p[o + 14] * d2
        f3 += p[o + 18] * d0 + p[o + 19] * d1 + p[o + 20] * d2
        f4 += p[o + 24] * d0 + p[o + 25] * d1 + p[o + 26] * d2
        f5 += p[o + 30] * d0 + p[o + 31] * d1 + p[o + 32] * d2
    if p[L.F_G] != 0.0:
        # -g(q) = [f_g + f_b; r_g x f_g + r_b x f_b], f_g = R^T [0,0,W], f_b = -R^T [0,0,B] (Fossen eq. 4.6)
        Wt = p[L.W]
        Bt = p[L.B]
        fg0 = Wt * r20
        fg1 = Wt * r21
        fg2 = Wt * r22
        fb0 = -Bt * r20
        fb1 = -Bt * r21
        fb2 = -Bt * r22
        xg = p[L.RG]
        yg = p[L.RG + 1]
        zg = p[L.RG + 2]
        xb = p[L.RB]
        yb = p[L.RB + 1]
        zb = p[L.RB + 2]
        f0 += fg0 + fb0
        f1 += fg1 + fb1
        f2 += fg2 + fb2
        f3 += (yg * fg2 - zg * fg1) + (yb * fb2 - zb * fb1)
        f4 += (zg * fg0 - xg * fg2) + (zb * fb0 - xb * fb2)
        f5 += (xg * fg1 - yg * fg0) + (xb * fb1 - yb * fb0)
    s[15] = f0
    s[16] = f1
    s[17] = f2
    s[18] = f3
    s[19] = f4
    s[20] = f5
    # kinematics: p_n' = R v1 (Fossen eq. 2.40), q' = T(q) omega (eq. 2.85)
    xdot[0] = r00 * u + r01 * v + r02 * w
    xdot[1] = r10 * u + r11 * v + r12 * w
    xdot[2] = r20 * u + r21 * v + r22 * w
    xdot[3] = 0.5 * (-e1 * wp - e2 * wq - e3 * wr)
    xdot[4] = 0.5 * (e0 * wp - e3 * wq + e2 * wr)
    xdot[5] = 0.5 * (e3 * wp + e0 * wq - e1 * wr)
    xdot[6] = 0.5 * (-e2 * wp + e1 * wq + e0 * wr)
    # nu' = M^-1 f
    for i in range(6):
        o = L.MINV + 6 * i
        xdot[7 + i] = (
            p[o] * f0 + p[o + 1] * f1 + p[o + 2] * f2
            + p[o + 3] * f3 + p[o + 4] * f4 + p[o + 5] * f5
        )


@njit(cache=True, _nrt=False)
def plant_rhs(x, tau, p, xdot, s):  # pragma: no cover - compiled
    """x' of the 13-state plant for body wrench ``tau`` (N, N m); writes ``xdot``.

    ``s`` is scratch of length >= ``N_SCRATCH``; only ``s[0:21]`` is touched: on return it
    holds R_b^n(q) (row-major, ``s[0:9]``), nu_r (``s[9:15]``) and the generalized force
    f = M nu' (``s[15:21]``), exactly as :func:`generalized_forces` computes them. Nothing
    is allocated. This is :func:`generalized_forces` followed by the kinematics and
    nu' = M^-1 f, written out on scalars (no array views, no per-call reshape): the hot path
    (:func:`plant_rhs_current` with the constant current ``p[VC]``).
    """
    plant_rhs_current(x, tau, p, p[L.VC], p[L.VC + 1], p[L.VC + 2], 0.0, 0.0, 0.0, xdot, s)


@njit(cache=True, _nrt=False)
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


@njit(cache=True, _nrt=False)
def state_is_sane(x, max_speed, max_rate):  # pragma: no cover - compiled
    """False when x holds NaN/inf or |nu| leaves the physical bounds."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    for i in range(3):
        if abs(x[7 + i]) > max_speed or abs(x[10 + i]) > max_rate:
            return False
    return True


@deep_compile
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
