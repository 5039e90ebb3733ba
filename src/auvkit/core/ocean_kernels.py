"""Compiled ocean: the current at the vehicle and its rate along the vehicle's path.

The current is ``v_c(p, t) = mean(p, t) + b(t) + waves(p, t)`` in NED (m/s):

* **mean**: uniform (a constant vector), a depth profile (piecewise-linear in depth between
  nodes, constant beyond the end nodes) or a gridded ocean-model field (u/v/w on a
  rectilinear x (north) / y (east) / depth / time grid, multilinear interpolation, clamped at
  the grid's edges; the Python layer refuses a grid that does not cover the run);
* **b(t)**: a first-order Gauss-Markov process per axis (Fossen 2021 eq. 8.17 with the white
  noise's intensity chosen for a stationary standard deviation sigma):
  ``b' = -b / T_c + w``, sampled exactly at the grid points,
  ``b_{k+1} = phi b_k + sigma sqrt(1 - phi^2) n_k``, ``phi = exp(-dt / T_c)``, ``n_k`` standard
  normal from the run's counter-based stream (:mod:`auvkit.core.random`, ``STREAM_OCEAN``),
  ``b_0 ~ N(0, sigma^2)`` (stationary start); between grid points b is linear in time, so the
  current is continuous and its rate ``(b_{k+1} - b_k) / dt`` is finite;
* **waves**: linear (Airy) deep-water orbital velocities of a sum of regular components (a
  JONSWAP spectrum discretised by the Python layer, :mod:`auvkit.environment.waves`): for
  component i with amplitude a_i (m), frequency w_i (rad/s), wave number k_i = w_i^2 / g,
  direction beta_i (rad, the direction the wave travels to, from north) and phase e_i,
  ``theta = w_i t - k_i (x cos beta_i + y sin beta_i) + e_i`` and, at depth d (m, down),
  horizontal ``a_i w_i e^{-k_i d} cos(theta)`` along beta_i and vertical (down)
  ``-a_i w_i e^{-k_i d} sin(theta)`` (Faltinsen 1990 Table 2.1, z up converted to NED).

The rate ``a_c = dv_c/dt`` along the vehicle's path is ``partial v_c / partial t + (grad v_c) p'``
with ``p' = R(q) v_1`` the vehicle's NED velocity (Fossen 2021 Sec. 10.3: nu_c' enters the
added-mass term M_A nu_r'); every term's derivative is computed analytically here.

Kinds (the pipeline's ``K_OCEAN`` slot):
  0  CONSTANT  the constant current stored in the plant vector (``p[VC]``, no rate)
  1  FIELD     the model above with the parameter vector ``ep``:

  ep[E_MEAN]   mean kind: 0 uniform, 1 depth profile, 2 grid
  ep[E_GM]     1.0: Gauss-Markov fluctuation on
  ep[E_NWAVE]  number of wave components (0: none)
  ep[E_OMEAN]  offset of the mean's data
  ep[E_OGM]    offset of the Gauss-Markov data: T_c (s), sigma_N, sigma_E, sigma_D (m/s)
  ep[E_OWAVE]  offset of the wave data: 5 numbers per component (a, w, k, beta, phase)
  mean data: uniform: v (3); profile: n, depths (n, increasing, m), then v_N, v_E, v_D (n each);
  grid: nx, ny, nz, nt, the axes x (nx, m), y (ny, m), depth (nz, m), t (nt, s), then v_N,
  v_E, v_D, each (nt, nz, ny, nx) in C order (a missing axis has length 1);
  series: n, t_0 (s), h (s), then v (n x 3, m/s) and its rate (n x 3, m/s^2), row-major: a
  uniform current given as a function of time, tabulated by the Python layer at the times the
  RK4 stages ask for (t_0 + k h, h = dt / 2) and read back at the node nearest to t (so the
  compiled engine sees exactly the values a Python function of time gives at those times).

Sampled state (``d[D_OCEAN:]``, 8 slots): b_k (3), b_{k+1} (3), t_k (s), and a flag set to 1.0
when the vehicle left the grid (the current was clamped).
"""

from __future__ import annotations

import math

from numba import njit

from auvkit.core.random import STREAM_OCEAN, normal_pair, stream_counter

CONSTANT = 0
FIELD = 1

M_UNIFORM = 0
M_PROFILE = 1
M_GRID = 2
M_SERIES = 3

E_MEAN = 0
E_GM = 1
E_NWAVE = 2
E_OMEAN = 3
E_OGM = 4
E_OWAVE = 5
N_EHDR = 8

# sampled state
O_B = 0
O_BN = 3
O_TK = 6
O_OUT = 7


@njit(cache=True, nogil=True)
def _locate(ep, o, n, v):  # pragma: no cover - compiled
    """(i, w, dw) with v between axis nodes i and i+1 at weight w, dw = dw/dv; clamped ends."""
    if n == 1:
        return 0, 0.0, 0.0, False
    if v <= ep[o]:
        return 0, 0.0, 0.0, v < ep[o]
    if v >= ep[o + n - 1]:
        return n - 2, 1.0, 0.0, v > ep[o + n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ep[o + mid] <= v:
            lo = mid
        else:
            hi = mid
    h = ep[o + lo + 1] - ep[o + lo]
    return lo, (v - ep[o + lo]) / h, 1.0 / h, False


@njit(cache=True, nogil=True)
def _profile(ep, o, depth, vz, vc, ac):  # pragma: no cover - compiled
    """Depth profile: v_c at ``depth`` (m) and its rate for the depth rate ``vz`` (m/s)."""
    n = int(ep[o])
    zo = o + 1
    i, w, dw, _ = _locate(ep, zo, n, depth)
    for a in range(3):
        base = zo + n + a * n
        if n == 1:
            vc[a] = ep[base]
            ac[a] = 0.0
            continue
        v0 = ep[base + i]
        v1 = ep[base + i + 1]
        vc[a] = v0 + w * (v1 - v0)
        ac[a] = (v1 - v0) * dw * vz
    return False


@njit(cache=True, nogil=True)
def _grid(ep, o, x, y, depth, t, pd0, pd1, pd2, vc, ac):  # pragma: no cover - compiled
    """Gridded field: multilinear interpolation in (t, depth, y, x) and its rate along the path."""
    nx = int(ep[o])
    ny = int(ep[o + 1])
    nz = int(ep[o + 2])
    nt = int(ep[o + 3])
    ox = o + 4
    oy = ox + nx
    oz = oy + ny
    ot = oz + nz
    ov = ot + nt
    size = nx * ny * nz * nt
    ix, wx, dx, outx = _locate(ep, ox, nx, x)
    iy, wy, dy, outy = _locate(ep, oy, ny, y)
    iz, wz, dz, outz = _locate(ep, oz, nz, depth)
    it, wt, dtt, outt = _locate(ep, ot, nt, t)
    for a in range(3):
        va = ov + a * size
        val = 0.0
        gx = 0.0
        gy = 0.0
        gz = 0.0
        gt = 0.0
        for ct in range(2 if nt > 1 else 1):
            ft = wt if ct == 1 else 1.0 - wt
            st = 1.0 if ct == 1 else -1.0
            for cz in range(2 if nz > 1 else 1):
                fz = wz if cz == 1 else 1.0 - wz
                sz = 1.0 if cz == 1 else -1.0
                for cy in range(2 if ny > 1 else 1):
                    fy = wy if cy == 1 else 1.0 - wy
                    sy = 1.0 if cy == 1 else -1.0
                    for cx in range(2 if nx > 1 else 1):
                        fx = wx if cx == 1 else 1.0 - wx
                        sx = 1.0 if cx == 1 else -1.0
                        k = (((it + ct) * nz + (iz + cz)) * ny + (iy + cy)) * nx + (ix + cx)
                        f = ep[va + k]
                        val += ft * fz * fy * fx * f
                        gx += ft * fz * fy * sx * dx * f
                        gy += ft * fz * sy * dy * fx * f
                        gz += ft * sz * dz * fy * fx * f
                        gt += st * dtt * fz * fy * fx * f
        vc[a] = val
        ac[a] = gt + gx * pd0 + gy * pd1 + gz * pd2
    return outx or outy or outz or outt


@njit(cache=True, nogil=True)
def _series(ep, o, t, vc, ac):  # pragma: no cover - compiled
    """Tabulated uniform current: the node nearest to ``t``; True when t is off the table."""
    n = int(ep[o])
    t0 = ep[o + 1]
    h = ep[o + 2]
    f = (t - t0) / h
    k = int(math.floor(f + 0.5))
    out = f < -0.5 or f > n - 0.5
    k = min(max(k, 0), n - 1)
    ov = o + 3 + 3 * k
    orate = o + 3 + 3 * n + 3 * k
    for a in range(3):
        vc[a] = ep[ov + a]
        ac[a] = ep[orate + a]
    return out


@njit(cache=True, nogil=True)
def gm_draw(ep, key, step, out):  # pragma: no cover - compiled
    """Three standard normal numbers of step ``step`` of the ocean's stream."""
    a, b = normal_pair(key, stream_counter(STREAM_OCEAN, step, 0))
    c, _ = normal_pair(key, stream_counter(STREAM_OCEAN, step, 2))
    out[0] = a
    out[1] = b
    out[2] = c


@njit(cache=True, nogil=True)
def ocean_sample(ep, od, key, step, t, dt):  # pragma: no cover - compiled
    """The sampled part at grid point ``step`` (time ``t``): b_k (initialised at step 0) and b_{k+1}."""
    od[O_TK] = t
    if ep[E_GM] == 0.0:
        return
    g = int(ep[E_OGM])
    tc = ep[g]
    n0 = 0.0
    n1 = 0.0
    n2 = 0.0
    if step == 0:
        a, b = normal_pair(key, stream_counter(STREAM_OCEAN, 0, 0))
        c, _ = normal_pair(key, stream_counter(STREAM_OCEAN, 0, 2))
        od[O_B] = ep[g + 1] * a
        od[O_B + 1] = ep[g + 2] * b
        od[O_B + 2] = ep[g + 3] * c
    n0, n1 = normal_pair(key, stream_counter(STREAM_OCEAN, step + 1, 0))
    n2, _ = normal_pair(key, stream_counter(STREAM_OCEAN, step + 1, 2))
    phi = math.exp(-dt / tc)
    s = math.sqrt(1.0 - phi * phi)
    od[O_BN] = phi * od[O_B] + ep[g + 1] * s * n0
    od[O_BN + 1] = phi * od[O_B + 1] + ep[g + 2] * s * n1
    od[O_BN + 2] = phi * od[O_B + 2] + ep[g + 3] * s * n2


@njit(cache=True, nogil=True)
def ocean_advance(ep, od):  # pragma: no cover - compiled
    """End of a step: b_{k+1} becomes b_k."""
    for j in range(3):
        od[O_B + j] = od[O_BN + j]


@njit(cache=True, nogil=True)
def ocean_at(ep, od, t, dt, z, vc, ac):  # pragma: no cover - compiled
    """Current ``vc`` (NED, m/s) at the vehicle (state ``z``, time ``t``) and its rate ``ac`` (m/s^2)."""
    # the vehicle's NED velocity p' = R(q) v_1 (q normalised, as the plant's rotation)
    e0 = z[3]
    e1 = z[4]
    e2 = z[5]
    e3 = z[6]
    c = 2.0 / (e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
    u = z[7]
    v = z[8]
    w = z[9]
    pd0 = (1.0 - c * (e2 * e2 + e3 * e3)) * u + c * (e1 * e2 - e3 * e0) * v + c * (e1 * e3 + e2 * e0) * w
    pd1 = c * (e1 * e2 + e3 * e0) * u + (1.0 - c * (e1 * e1 + e3 * e3)) * v + c * (e2 * e3 - e1 * e0) * w
    pd2 = c * (e1 * e3 - e2 * e0) * u + c * (e2 * e3 + e1 * e0) * v + (1.0 - c * (e1 * e1 + e2 * e2)) * w
    mk = int(ep[E_MEAN])
    o = int(ep[E_OMEAN])
    if mk == M_UNIFORM:
        for j in range(3):
            vc[j] = ep[o + j]
            ac[j] = 0.0
    elif mk == M_PROFILE:
        _profile(ep, o, z[2], pd2, vc, ac)
    elif mk == M_SERIES:
        if _series(ep, o, t, vc, ac):
            od[O_OUT] = 1.0
    else:
        if _grid(ep, o, z[0], z[1], z[2], t, pd0, pd1, pd2, vc, ac):
            od[O_OUT] = 1.0
    if ep[E_GM] != 0.0:
        f = (t - od[O_TK]) / dt
        for j in range(3):
            db = od[O_BN + j] - od[O_B + j]
            vc[j] += od[O_B + j] + f * db
            ac[j] += db / dt
    nw = int(ep[E_NWAVE])
    if nw > 0:
        ow = int(ep[E_OWAVE])
        depth = z[2]
        for i in range(nw):
            b = ow + 5 * i
            a = ep[b]
            om = ep[b + 1]
            k = ep[b + 2]
            cb = math.cos(ep[b + 3])
            sb = math.sin(ep[b + 3])
            th = om * t - k * (z[0] * cb + z[1] * sb) + ep[b + 4]
            dep = a * om * math.exp(-k * max(depth, 0.0))
            ct = math.cos(th)
            st = math.sin(th)
            # d theta / dt along the path, and d(e^{-kd})/dt = -k d' e^{-kd}
            thd = om - k * (pd0 * cb + pd1 * sb)
            ed = -k * pd2 if depth > 0.0 else 0.0
            vh = dep * ct
            vd = -dep * st
            vc[0] += vh * cb
            vc[1] += vh * sb
            vc[2] += vd
            dvh = dep * (-st * thd + ed * ct)
            dvd = -dep * (ct * thd + ed * st)
            ac[0] += dvh * cb
            ac[1] += dvh * sb
            ac[2] += dvd
