"""Compiled closed loop: plant + controller (+ actuator) integrated by fixed-step RK4.

The augmented state is ``z = [x (13), xc (nc)]``. The controller is evaluated at every RK4
stage (a continuous-time controller; its states are integrated in the same step) or held
over the step (``sampled = True``: zero-order hold at the step start, as a digital
controller would). Logging stores the values at the grid points into preallocated arrays.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from auvkit.core import layout as L
from auvkit.core.actuator_kernels import actuate
from auvkit.core.control_kernels import control_derivative, control_output, control_signals
from auvkit.core.dynamics import N_SCRATCH, plant_rhs, state_is_sane
from auvkit.core.kinematics import quat_normalize


@njit(cache=True)
def closed_loop_rhs(t, z, p, kind, cp, akind, ap, zdot, tau_cmd, tau, forces, s, hold):  # pragma: no cover
    """z' of the closed loop; ``tau_cmd``/``tau``/``forces`` receive the stage's values.

    When ``hold`` is true, ``tau_cmd`` is taken as given (sampled control).
    """
    if not hold:
        control_output(kind, t, z, cp, tau_cmd, s)
    actuate(akind, t, ap, tau_cmd, tau, forces)
    plant_rhs(z[: L.N_STATE], tau, p, zdot[: L.N_STATE], s)
    control_derivative(kind, t, z, cp, zdot[L.N_STATE :], s)


@njit(cache=True)
def run_closed_loop(
    z0, p, kind, cp, akind, ap, t0, dt, n_steps, sampled, max_speed, max_rate,
    z_out, tau_cmd_out, tau_out, f_out, sig_out,
):  # pragma: no cover - compiled
    """Integrate ``n_steps`` RK4 steps; write rows 0..n of the outputs.

    Returns the number of valid rows (``n_steps + 1`` unless the state became NaN or left
    the bounds ``max_speed`` (m/s) / ``max_rate`` (rad/s); the last row is then the bad one).
    """
    nz = z0.shape[0]
    nf = f_out.shape[1]
    k = np.empty((4, nz))
    zt = np.empty(nz)
    s = np.empty(N_SCRATCH)
    tc = np.empty(6)
    ta = np.empty(6)
    ff = np.empty(nf)
    z_out[0] = z0
    for i in range(n_steps + 1):
        t = t0 + i * dt
        z = z_out[i]
        # stage 1 at the grid point: also the logged values
        closed_loop_rhs(t, z, p, kind, cp, akind, ap, k[0], tc, ta, ff, s, False)
        for j in range(6):
            tau_cmd_out[i, j] = tc[j]
            tau_out[i, j] = ta[j]
        for j in range(nf):
            f_out[i, j] = ff[j]
        control_signals(kind, t, z, cp, sig_out[i], s)
        if not state_is_sane(z[: L.N_STATE], max_speed, max_rate):
            return i + 1
        for j in range(6):
            if not np.isfinite(tc[j]):
                return i + 1
        if i == n_steps:
            break
        for j in range(nz):
            zt[j] = z[j] + 0.5 * dt * k[0, j]
        closed_loop_rhs(t + 0.5 * dt, zt, p, kind, cp, akind, ap, k[1], tc, ta, ff, s, sampled)
        for j in range(nz):
            zt[j] = z[j] + 0.5 * dt * k[1, j]
        closed_loop_rhs(t + 0.5 * dt, zt, p, kind, cp, akind, ap, k[2], tc, ta, ff, s, sampled)
        for j in range(nz):
            zt[j] = z[j] + dt * k[2, j]
        closed_loop_rhs(t + dt, zt, p, kind, cp, akind, ap, k[3], tc, ta, ff, s, sampled)
        zn = z_out[i + 1]
        h6 = dt / 6.0
        for j in range(nz):
            zn[j] = z[j] + h6 * (k[0, j] + 2.0 * k[1, j] + 2.0 * k[2, j] + k[3, j])
        quat_normalize(zn[3:7])
    return n_steps + 1
