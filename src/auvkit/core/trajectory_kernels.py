"""Compiled reference trajectories: desired pose, velocity and acceleration at time t.

A trajectory is a flat float vector ``tp`` read from offset ``off`` (so that it can sit inside
a controller's parameter vector). :func:`traj_eval` writes ``N_OUT`` values at ``out[o:]``:

    p_d (3, NED, m), v_d = p_d' (3, NED, m/s), a_d = p_d'' (3, NED, m/s^2),
    q_d (4, unit quaternion body->NED, scalar first),
    omega_d (3, desired body frame, rad/s), omega_d' (3, desired body frame, rad/s^2).

Layout of ``tp[off:]``: ``[pos_kind, att_kind, pos params (12), att params (10), spline data]``.

Position kinds (all C2, the note under paper eq. 44):
  0 CONST     c (3)
  1 HARMONIC  p_i = c_i + A_i sin(w t + phi_i): c (3), A_i cos(phi_i) (3), A_i sin(phi_i) (3),
              w; eq. (44) is A = (5, 5, 0.5), phi = (0, pi/2, 0), w = 0.02 rad/s
  2 HELIX     p = c + [R cos(w t + phi), R sin(w t + phi), v_z t]: c (3), R, w, phi, v_z
  3 LINE      p = p0 + v t: p0 (3), v (3)
  4 SPLINE    natural cubic spline through waypoints, extended linearly outside the knots:
              at SPLINE_DATA: n knots, the n knot times, then (n - 1) x 3 x 4 coefficients
              (segment, axis, ascending powers of t - t_k)
  5 SETPOINT  all N_OUT values stored verbatim at the position parameters (a guidance block
              may overwrite them between steps)

Attitude kinds:
  0 CONST   q0 (4)
  1 ROTATE  q_d = q0 * [cos(a/2), n sin(a/2)], a(t) = rate t + amp sin(freq t) about the body
            axis n: q0 (4), n (3), rate, amp, freq; omega_d = a' n, omega_d' = a'' n
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from auvkit._frame_stack import deep_compile

N_OUT = 19
O_P = 0
O_V = 3
O_A = 6
O_Q = 9
O_W = 13
O_WD = 16

POS_KIND = 0
ATT_KIND = 1
POS = 2  # position parameters (12 slots)
ATT = 14  # attitude parameters (10 slots)
SPLINE_DATA = 24

P_CONST = 0
P_HARMONIC = 1
P_HELIX = 2
P_LINE = 3
P_SPLINE = 4
P_SETPOINT = 5

A_CONST = 0
A_ROTATE = 1


@njit(cache=True, _nrt=False)
def _spline_eval(tp, off, t, out, o):  # pragma: no cover - compiled
    base = off + SPLINE_DATA
    n = int(tp[base])
    knots = base + 1
    coef = knots + n
    t0 = tp[knots]
    tn = tp[knots + n - 1]
    if t <= t0:
        k = 0
        tau = 0.0
        ext = t - t0
    elif t >= tn:
        k = n - 2
        tau = tn - tp[knots + n - 2]
        ext = t - tn
    else:
        lo = 0
        hi = n - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if tp[knots + mid] <= t:
                lo = mid
            else:
                hi = mid
        k = lo
        tau = t - tp[knots + k]
        ext = 0.0
    for ax in range(3):
        c = coef + (k * 3 + ax) * 4
        c0 = tp[c]
        c1 = tp[c + 1]
        c2 = tp[c + 2]
        c3 = tp[c + 3]
        pos = c0 + tau * (c1 + tau * (c2 + tau * c3))
        vel = c1 + tau * (2.0 * c2 + 3.0 * tau * c3)
        acc = 2.0 * c2 + 6.0 * c3 * tau
        if ext != 0.0:
            # natural end conditions: a = 0 at the end knots, so the linear extension is C2
            pos = pos + vel * ext
            acc = 0.0
        out[o + O_P + ax] = pos
        out[o + O_V + ax] = vel
        out[o + O_A + ax] = acc


@njit(cache=True, _nrt=False)
def traj_eval(tp, off, t, out, o):  # pragma: no cover - compiled
    """Desired pose, velocity and acceleration of the trajectory at ``tp[off:]`` at time t (s)."""
    pk = int(tp[off + POS_KIND])
    ak = int(tp[off + ATT_KIND])
    b = off + POS
    if pk == P_SETPOINT:
        for i in range(N_OUT):
            out[o + i] = tp[b + i]
        return
    if pk == P_CONST:
        for i in range(3):
            out[o + O_P + i] = tp[b + i]
            out[o + O_V + i] = 0.0
            out[o + O_A + i] = 0.0
    elif pk == P_HARMONIC:
        # A sin(w t + phi) = (A cos phi) sin(w t) + (A sin phi) cos(w t): one sin and one cos
        w = tp[b + 9]
        sn = math.sin(w * t)
        cs = math.cos(w * t)
        for i in range(3):
            ac = tp[b + 3 + i]
            as_ = tp[b + 6 + i]
            val = ac * sn + as_ * cs
            out[o + O_P + i] = tp[b + i] + val
            out[o + O_V + i] = w * (ac * cs - as_ * sn)
            out[o + O_A + i] = -w * w * val
    elif pk == P_HELIX:
        r = tp[b + 3]
        w = tp[b + 4]
        ph = w * t + tp[b + 5]
        vz = tp[b + 6]
        cs = math.cos(ph)
        sn = math.sin(ph)
        out[o + O_P] = tp[b] + r * cs
        out[o + O_P + 1] = tp[b + 1] + r * sn
        out[o + O_P + 2] = tp[b + 2] + vz * t
        out[o + O_V] = -r * w * sn
        out[o + O_V + 1] = r * w * cs
        out[o + O_V + 2] = vz
        out[o + O_A] = -r * w * w * cs
        out[o + O_A + 1] = -r * w * w * sn
        out[o + O_A + 2] = 0.0
    elif pk == P_LINE:
        for i in range(3):
            out[o + O_P + i] = tp[b + i] + tp[b + 3 + i] * t
            out[o + O_V + i] = tp[b + 3 + i]
            out[o + O_A + i] = 0.0
    elif pk == P_SPLINE:
        _spline_eval(tp, off, t, out, o)
    else:
        for i in range(N_OUT):
            out[o + i] = math.nan
        return
    a = off + ATT
    q0 = tp[a]
    q1 = tp[a + 1]
    q2 = tp[a + 2]
    q3 = tp[a + 3]
    if ak == A_CONST:
        out[o + O_Q] = q0
        out[o + O_Q + 1] = q1
        out[o + O_Q + 2] = q2
        out[o + O_Q + 3] = q3
        for i in range(3):
            out[o + O_W + i] = 0.0
            out[o + O_WD + i] = 0.0
    elif ak == A_ROTATE:
        n0 = tp[a + 4]
        n1 = tp[a + 5]
        n2 = tp[a + 6]
        rate = tp[a + 7]
        amp = tp[a + 8]
        fr = tp[a + 9]
        ang = rate * t + amp * math.sin(fr * t)
        dang = rate + amp * fr * math.cos(fr * t)
        ddang = -amp * fr * fr * math.sin(fr * t)
        c = math.cos(0.5 * ang)
        s = math.sin(0.5 * ang)
        b0 = c
        b1 = s * n0
        b2 = s * n1
        b3 = s * n2
        e0 = q0 * b0 - q1 * b1 - q2 * b2 - q3 * b3
        e1 = q0 * b1 + q1 * b0 + q2 * b3 - q3 * b2
        e2 = q0 * b2 - q1 * b3 + q2 * b0 + q3 * b1
        e3 = q0 * b3 + q1 * b2 - q2 * b1 + q3 * b0
        out[o + O_Q] = e0
        out[o + O_Q + 1] = e1
        out[o + O_Q + 2] = e2
        out[o + O_Q + 3] = e3
        out[o + O_W] = dang * n0
        out[o + O_W + 1] = dang * n1
        out[o + O_W + 2] = dang * n2
        out[o + O_WD] = ddang * n0
        out[o + O_WD + 1] = ddang * n1
        out[o + O_WD + 2] = ddang * n2
    else:
        for i in range(N_OUT):
            out[o + i] = math.nan


@deep_compile
@njit(cache=True)
def traj_eval_many(tp, off, ts, out):  # pragma: no cover - compiled
    """:func:`traj_eval` at each time of ``ts`` into the rows of ``out`` (n, N_OUT)."""
    for k in range(ts.shape[0]):
        traj_eval(tp, off, ts[k], out[k], np.int64(0))  # the signature the controllers compile
